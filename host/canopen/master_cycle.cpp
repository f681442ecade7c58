/* master_cycle.cpp -- the timers (host heartbeat, node-lost watch, SYNC, the
 * bus load figure), the SYNC cycle with its RPDOs, the CiA 402 state machine
 * of every drive, targets, and the stops: hold and quick stop. */
#include "master.h"

#include "canbits.h"

#include <algorithm>
#include <cstdio>

namespace jaco2::canopen {

namespace {

/* Its PDOs at every SYNC show a node alive whose heartbeats were lost on the
 * wire (a few lost frames in a row): a node is lost only when both stop. */
int64_t last_sign_of_life(const NodeState &n)
{
    return n.last_tpdo_us > n.last_heartbeat_us ? n.last_tpdo_us : n.last_heartbeat_us;
}

}  // namespace

/* ---- timers and the cycle ---------------------------------------------------------- */

void Master::run_timers(int64_t now)
{
    if (hb_producer_on_ && cfg_.host_heartbeat_ms > 0 && now >= next_hb_us_) {
        (void)send(heartbeat_frame(kHostNodeId, NmtState::operational));
        next_hb_us_ = now + static_cast<int64_t>(cfg_.host_heartbeat_ms) * 1000;
    }
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        if (!n.present || n.lost || n.last_heartbeat_us == 0) continue;
        if (now - last_sign_of_life(n) > cfg_.heartbeat_timeout_us) {
            n.lost = true;
            n.nmt = NmtState::unknown;
            const long long silent_ms =
                static_cast<long long>((now - last_sign_of_life(n)) / 1000);
            post(EventType::node_lost, n.id, 0, 0, "node %u lost: no heartbeat or PDO for %lld ms",
                 n.id, silent_ms);
            if (armed_ && !halted_) {
                char why[kTextLen];
                std::snprintf(why, sizeof why, "node %u lost (no heartbeat or PDO for %lld ms)",
                              n.id, silent_ms);
                hold_all(n.id, why);
            }
        }
    }
    if (cycling_ && now >= next_sync_us_) {
        const int64_t late = now - next_sync_us_;
        if (late > stats_.max_sync_lateness_us) stats_.max_sync_lateness_us = late;
        if (late > cfg_.sync_period_us) {
            stats_.cycles_late++;
            next_sync_us_ = now + cfg_.sync_period_us;
        } else {
            next_sync_us_ += cfg_.sync_period_us;
        }
        do_cycle(now);
    }
    /* the load figure: wire time over the last second, sampled every 100 ms */
    if (now - load_t_[load_head_] >= 100000) {
        const int64_t busy = wire_busy_us_ - std::max<int64_t>(0, wire_free_us_ - now * 1000);
        load_head_ = (load_head_ + 1) % load_t_.size();
        load_t_[load_head_] = now;
        load_busy_[load_head_] = busy;
        if (load_len_ < load_t_.size()) load_len_++;
        const size_t oldest = (load_head_ + load_t_.size() + 1 - load_len_) % load_t_.size();
        const int64_t dt = now - load_t_[oldest];
        if (dt > 0) {
            const double pct = 100.0 * static_cast<double>(busy - load_busy_[oldest]) /
                               (1000.0 * static_cast<double>(dt));
            stats_.bus_load_percent = std::clamp(pct, 0.0, 100.0);
        }
    }
}

void Master::note_wire(uint32_t frame_bits, int64_t now)
{
    /* Each frame occupies the wire for its exact length, ending when it was
     * seen or, when frames were seen together (read in a burst), right after
     * the one before: the timeline never overlaps, so the load is <= 100 %.
     * (The *_us_ members of the wire timeline hold nanoseconds.) */
    const uint32_t bps = cfg_.bitrate_bps ? cfg_.bitrate_bps : 1000000;
    note_wire_ns(static_cast<int64_t>(canbits_ns(frame_bits, 0, bps, bps)), now);
}

void Master::note_wire_ns(int64_t d, int64_t now)
{
    const int64_t start = std::max(wire_free_us_, now * 1000 - d);
    wire_free_us_ = start + d;
    wire_busy_us_ += d;
}

int64_t Master::next_due() const
{
    int64_t due = INT64_MAX;
    if (hb_producer_on_ && cfg_.host_heartbeat_ms > 0) due = std::min(due, next_hb_us_);
    if (cycling_) due = std::min(due, next_sync_us_);
    for (size_t i = 0; i < cfg_.count; i++) {
        const NodeState &n = nodes_[i];
        if (!n.present || n.lost || n.last_heartbeat_us == 0) continue;
        due = std::min(due, last_sign_of_life(n) + cfg_.heartbeat_timeout_us + 1);
    }
    return due;
}

void Master::step_drive(NodeState &n)
{
    if (!n.have_state) return;
    if (n.drive != DriveState::operation_enabled) n.target_mdeg = n.position_mdeg;
    /* Held: quick stop in every state. From operation enabled it stops and
     * holds (QUICK STOP ACTIVE, 0x605A = 6), in QUICK STOP ACTIVE it keeps
     * holding, a fault ignores it; never disable voltage, which would let a
     * powered joint go. */
    if (n.quick_stopped) {
        n.controlword = cw::quick_stop;
        return;
    }
    if (!n.want_enabled) {
        const bool powered = n.drive == DriveState::operation_enabled ||
                             n.drive == DriveState::quick_stop_active;
        n.controlword = powered ? cw::quick_stop : cw::disable_voltage;
        return;
    }
    switch (n.drive) {
    case DriveState::fault:
        if (n.controlword & cw::fault_reset) {
            n.controlword = cw::disable_voltage;   /* falling edge, ready for the next */
        } else if (n.fault_resets < cfg_.max_fault_resets) {
            n.controlword = cw::fault_reset;       /* rising edge of bit 7 */
            n.fault_resets++;
        }
        break;
    case DriveState::fault_reaction_active:
    case DriveState::not_ready: n.controlword = cw::disable_voltage; break;
    case DriveState::switch_on_disabled: n.controlword = cw::shutdown; break;
    case DriveState::ready_to_switch_on: n.controlword = cw::switch_on; break;
    case DriveState::switched_on:
    case DriveState::operation_enabled: n.controlword = cw::enable_operation; break;
    /* transition 16, the target already the actual position */
    case DriveState::quick_stop_active: n.controlword = cw::enable_operation; break;
    }
}

/* Whether RPDO d of node id (0: a shared RPDO) goes out for the next SYNC:
 * every ttype-th, at the node's phase. The next SYNC's place in the counter's
 * run (its counter - 1), or with no counter its number. */
bool Master::rpdo_due(const PdoDef &d, uint8_t id) const
{
    if (d.ttype <= 1) return true;
    const uint32_t slot = pdo_->sync_overflow > 0
                              ? static_cast<uint32_t>(sync_counter_ % pdo_->sync_overflow)
                              : stats_.sync_sent;
    const uint8_t phase = id < d.phase.size() ? d.phase[id] : 0;
    return slot % d.ttype == phase % d.ttype;
}

/* The RPDOs for the next SYNC (which the nodes apply at it): the hook sets
 * its targets, each drive steps, and the RPDOs due at that SYNC go out. Sent
 * as soon as the cycle's data is in (note_cycle_tpdo), so that they share the
 * cycle's wire time after its TPDOs instead of holding up the next SYNC;
 * else just before the next SYNC (do_cycle). Once per SYNC. */
void Master::send_cycle_rpdos(int64_t now)
{
    if (rpdos_for_sync_ == stats_.sync_sent) return;
    rpdos_for_sync_ = stats_.sync_sent;
    if (hook_) hook_->on_cycle(*this, now);
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        step_drive(n);
        if (n.lost || n.nmt != NmtState::operational || !n.pdo_configured || !n.have_state)
            continue;
        for (unsigned num = 1; num <= 4; num++) {
            /* an RPDO of transmission type n goes out for every n-th SYNC,
             * at the node's phase (jaco2_pdo_map.hpp) */
            if (!rpdo_due(pdo_->rpdo[num - 1], n.id)) continue;
            can_frame f{};
            if (encode_rpdo(i, num, f)) (void)send_pdo(f);
        }
    }
    send_shared_rpdos(true);
}

void Master::do_cycle(int64_t now)
{
    send_cycle_rpdos(now);   /* unless the cycle's data came in and sent them */
    open_cycle(now);
}

/* A new SYNC cycle: the one it overtakes counted incomplete if its data is
 * not all in, then the SYNC. Every SYNC the master sends goes out here, so
 * that each is a cycle of its own (its data, its hook calls). */
void Master::open_cycle(int64_t now)
{
    if (cycle_open_) stats_.cycles_incomplete++;
    cycle_seen_.fill(0);
    cycle_sync_us_ = now;
    cycle_open_ = cycle_want_ != 0;
    send_sync();
}

/* A SYNC, with the map's counter when it has one: 1, 2, .. sync_overflow, 1, .. */
void Master::send_sync()
{
    uint8_t counter = 0;
    if (pdo_->sync_overflow > 0) {
        sync_counter_ = static_cast<uint8_t>(sync_counter_ % pdo_->sync_overflow + 1u);
        counter = sync_counter_;
    }
    (void)send(sync_frame(counter));
    stats_.sync_sent++;
}

/* The shared RPDOs (one frame for every node), at their transmission type
 * (by_type) or all now (a quick stop that does not wait for the next SYNC). */
void Master::send_shared_rpdos(bool by_type)
{
    for (unsigned num = 1; num <= 4; num++) {
        if (by_type && !rpdo_due(pdo_->rpdo[num - 1], 0)) continue;
        canfd_frame f{};
        if (encode_shared_rpdo(num, f)) (void)send_pdo_fd(f);
    }
}

void Master::start_cycle()
{
    if (cycling_) return;
    cycling_ = true;
    next_sync_us_ = clock_.now_us();
}

/* ---- drives --------------------------------------------------------------------- */

void Master::set_target(size_t i, int32_t target_mdeg)
{
    if (i >= cfg_.count) return;
    NodeState &n = nodes_[i];
    if (halted_ || n.quick_stopped || n.drive != DriveState::operation_enabled) return;
    if (n.target_mdeg != target_mdeg) last_target_change_us_ = clock_.now_us();
    n.target_mdeg = target_mdeg;
}

bool Master::all_enabled() const
{
    for (size_t i = 0; i < cfg_.count; i++) {
        const NodeState &n = nodes_[i];
        if (n.lost || !n.have_state || n.drive != DriveState::operation_enabled ||
            n.mode_display != kModeCsp)
            return false;
    }
    return true;
}

void Master::quick_stop_all(uint8_t cause, const char *why)
{
    stop_all(cause, why, EventType::quick_stop, 0);
}

void Master::hold_all(uint8_t cause, const char *why, uint16_t code)
{
    stop_all(cause, why, EventType::hold, code);
}

void Master::stop_all(uint8_t cause, const char *why, EventType t, uint16_t code)
{
    halted_ = true;
    std::snprintf(halt_reason_, sizeof halt_reason_, "%s", why);
    char list[64] = {};
    size_t len = 0;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.want_enabled = false;
        /* The cause gets the same quick stop, which switches nothing off: a
         * drive in fault ignores it, a healthy one holds. */
        n.quick_stopped = true;
        n.target_mdeg = n.position_mdeg;
        step_drive(n);
        if (n.id == cause) continue;
        int w = std::snprintf(list + len, sizeof list - len, "%s%u", len ? " " : "", n.id);
        if (w > 0 && static_cast<size_t>(w) < sizeof list - len) len += static_cast<size_t>(w);
    }
    if (t == EventType::hold)
        post(t, cause, code, 0, "nodes %s hold (quick stop active, powered): %s",
             len ? list : "(none)", why);
    else
        post(t, cause, code, 0, "quick stop of nodes %s: %s", len ? list : "(none)", why);
    /* Send the quick stop now rather than at the next SYNC. That SYNC is a
     * cycle like any other: the cycle it overtakes has its on_cycle first (a
     * status for that SYNC; not again when this runs inside on_cycle), and
     * these RPDOs are the ones for it. */
    if (cycling_) {
        const int64_t now = clock_.now_us();
        if (rpdos_for_sync_ != stats_.sync_sent) {
            rpdos_for_sync_ = stats_.sync_sent;
            if (hook_) hook_->on_cycle(*this, now);
        }
        for (size_t i = 0; i < cfg_.count; i++) {
            NodeState &n = nodes_[i];
            if (!n.quick_stopped || n.lost || n.nmt != NmtState::operational || !n.pdo_configured)
                continue;
            can_frame f{};
            if (encode_rpdo(i, 1, f)) (void)send_pdo(f);
        }
        send_shared_rpdos(false);
        open_cycle(now);
    }
}

}  // namespace jaco2::canopen
