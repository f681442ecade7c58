/* master_supervision.cpp -- what the master watches: the nodes' heartbeats
 * and EMCY, another master on the bus, drives that stop on their own, and its
 * own stalls (docs/safety.md, the reaction table). */
#include "master.h"

#include <cstdio>

namespace jaco2::canopen {

namespace {

namespace emcy = ::jaco2::od::emcy;

bool valid_heartbeat_state(uint8_t s)
{
    return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F;
}

}  // namespace

void Master::on_heartbeat(NodeState &n, uint8_t state, int64_t now)
{
    /* A corrupted state byte is no news of the node: counted, ignored. */
    if (!valid_heartbeat_state(state & 0x7F)) {
        stats_.hb_invalid++;
        return;
    }
    const NmtState s = static_cast<NmtState>(state & 0x7F);
    n.last_heartbeat_us = now;
    n.present = true;
    if (n.lost) {
        n.lost = false;
        post(EventType::node_back, n.id, 0, 0, "node %u back (%s)", n.id,
             nmt_state_text(s));
    }
    if (s == NmtState::bootup) {
        n.booted = true;
        n.pdo_configured = false;
        n.have_state = false;
        n.nmt = NmtState::preop;
        post(EventType::bootup, n.id, 0, 0, "node %u boot-up", n.id);
        n.nmt_candidate = NmtState::unknown;
        if (armed_ && !halted_) {
            char why[kTextLen];
            std::snprintf(why, sizeof why, "node %u rebooted while running", n.id);
            hold_all(n.id, why);
        }
        return;
    }
    const NmtState before = n.nmt;
    /* Leaving operational is believed when two heartbeats in a row say so
     * (or the master asked for it): one odd state is not a reason to stop. */
    if (before == NmtState::operational && s != NmtState::operational && n.nmt_candidate != s) {
        n.nmt_candidate = s;
        stats_.hb_unconfirmed++;
        return;
    }
    n.nmt_candidate = NmtState::unknown;
    n.nmt = s;
    if (armed_ && !halted_ && before == NmtState::operational && s != NmtState::operational) {
        char why[kTextLen];
        std::snprintf(why, sizeof why, "node %u left operational (now %s)", n.id, nmt_state_text(s));
        hold_all(n.id, why);
    }
}

void Master::on_foreign(uint32_t id, const can_frame &f)
{
    stats_.foreign_master++;
    if (foreign_seen_) return;
    foreign_seen_ = true;
    if (id == kCobHeartbeat + kHostNodeId)
        std::snprintf(foreign_what_, sizeof foreign_what_, "heartbeat 0x%03X (node %u)",
                      static_cast<unsigned>(id), kHostNodeId);
    else if (id == kCobSync)
        std::snprintf(foreign_what_, sizeof foreign_what_, "SYNC 0x080");
    else if (f.can_dlc >= 2)
        std::snprintf(foreign_what_, sizeof foreign_what_, "NMT 0x000 (command 0x%02X to node %u)",
                      f.data[0], f.data[1]);
    else
        std::snprintf(foreign_what_, sizeof foreign_what_, "NMT 0x000");
    if (!armed_) return;   /* bring-up refuses (listen_for_master) */
    char why[kTextLen];
    std::snprintf(why, sizeof why, "another CANopen master is on the bus: %.80s seen",
                  foreign_what_);
    if (!halted_) hold_all(0, why);
    else post(EventType::info, 0, 0, 0, "%s; the arm already holds (%.80s)", why, halt_reason_);
}

void Master::on_emcy(NodeState &n, const Emcy &e)
{
    n.last_emcy = e;
    n.emcy_count++;
    char reg[96];
    error_register_text(e.error_register, reg, sizeof reg);
    /* The class comes from the one source of the codes (firmware/od/jaco2_od.py). */
    const EmcyClass cls = emcy_class(e.code);
    if (cls == EmcyClass::unknown)
        post(EventType::emcy, n.id, e.code, e.error_register,
             "node %u EMCY 0x%04X: unknown EMCY code 0x%04X (error register 0x%02X: %s); no stop",
             n.id, e.code, e.code, e.error_register, reg);
    else
        post(EventType::emcy, n.id, e.code, e.error_register,
             "node %u EMCY 0x%04X %s (error register 0x%02X: %s)", n.id, e.code,
             emcy_code_text(e.code), e.error_register, reg);
    if (armed_ && !halted_ && cls == EmcyClass::fault) {
        char why[kTextLen];
        std::snprintf(why, sizeof why, "node %u fault: EMCY 0x%04X %s", n.id, e.code,
                      emcy_code_text(e.code));
        hold_all(n.id, why, e.code);
    }
    if (cls == EmcyClass::comm) on_self_stop(n, e.code, clock_.now_us());
}

bool Master::moving(int64_t now) const
{
    return last_target_change_us_ >= now - 3 * cfg_.sync_period_us;
}

bool Master::own_silence(int64_t now) const
{
    const int64_t late = due_us_ > 0 && due_us_ != INT64_MAX ? now - due_us_ : 0;
    if (late > cfg_.heartbeat_timeout_us / 2) return true;   /* check_stall() will see it */
    const int64_t watch_us =
        (static_cast<int64_t>(cfg_.node_watch_host_ms) + 2 * cfg_.host_heartbeat_ms) * 1000;
    return now - last_stall_us_ <= watch_us;
}

void Master::on_self_stop(NodeState &n, uint16_t code, int64_t now)
{
    if (!armed_ || halted_) return;
    const bool move = moving(now);
    /* A drive stopped for want of targets (5 SYNC periods without one: lost
     * frames, a host a little late) resumes on the next target within its
     * own caps, at rest or in a move: reported only. A longer gap is the
     * master's stall, which holds the arm during a move (check_stall()); a
     * hold here would stop the arm at every 50 ms hiccup of a loaded host. */
    if (code == emcy::cmd_timeout || code == emcy::rpdo_timeout) return;
    /* At rest, after the master's own silence, the nodes' heartbeat loss
     * was the master's: it takes the drive back at its actual position
     * (transition 16, no jump). Heard while the master beat on, it means the
     * node did not hear the master: a bus problem, held below. */
    if (!move && (code == emcy::hb_loss || code == 0) && own_silence(now)) {
        post(EventType::info, n.id, code, 0,
             "node %u holds after the master's own silence (%s): taken back at its actual "
             "position",
             n.id, code ? emcy_code_text(code) : "quick stop active");
        return;
    }
    char what[120];
    if (code)
        std::snprintf(what, sizeof what, "EMCY 0x%04X %s", code, emcy_code_text(code));
    else
        std::snprintf(what, sizeof what, "quick stop active, no EMCY received");
    char why[kTextLen];
    std::snprintf(why, sizeof why, "node %u stopped on its own%s: %s", n.id,
                  move ? " during a move" : "", what);
    hold_all(n.id, why, code);
}

void Master::check_stall(int64_t now)
{
    /* The timers ran this late: the master itself did not run (the process
     * was stopped, the machine overloaded). Whatever waited on the bus has
     * been read already; the heartbeat watch restarts from now instead of
     * declaring nodes lost on a silence that was ours. */
    const int64_t late = due_us_ > 0 && due_us_ != INT64_MAX ? now - due_us_ : 0;
    if (late <= cfg_.heartbeat_timeout_us / 2) return;
    stats_.host_stalls++;
    last_stall_us_ = now;
    if (late > stats_.longest_stall_us) stats_.longest_stall_us = late;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        if (n.present && !n.lost && n.last_heartbeat_us != 0 && n.last_heartbeat_us < now)
            n.last_heartbeat_us = now;
    }
    post(EventType::info, 0, 0, 0,
         "the master stalled for %lld ms (host late): heartbeat watch restarted (%u stall(s), "
         "longest %lld ms)",
         static_cast<long long>(late / 1000), stats_.host_stalls,
         static_cast<long long>(stats_.longest_stall_us / 1000));
    /* A move was under way: its timing is gone (the nodes may have stopped
     * on their command timeout, the trajectory ran on): cancel it and hold.
     * At rest the targets are the positions and nothing is lost. */
    const bool moving = last_target_change_us_ >= due_us_ - 2 * cfg_.sync_period_us;
    if (armed_ && !halted_ && cycling_ && moving) {
        char why[kTextLen];
        std::snprintf(why, sizeof why,
                      "the SYNC cycle stopped for %lld ms during a move (the master stalled)",
                      static_cast<long long>(late / 1000));
        hold_all(0, why);
    }
}

}  // namespace jaco2::canopen
