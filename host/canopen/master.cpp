/* master.cpp -- the CANopen master of the JACO2 arm. */
#include "master.h"

#include "canbits.h"

#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <thread>

namespace jaco2::canopen {

namespace {

namespace emcy = ::jaco2::od::emcy;

constexpr PdoEntry E(uint16_t index, uint8_t sub, uint8_t bits) { return PdoEntry{index, sub, bits}; }

/* The master's mapping (docs/host.md). Both directions synchronous. */
const PdoSet kPdoSet = {
    {{
        /* RPDO1: controlword + target position, applied at the next SYNC */
        PdoDef{true, 1, 2, {{E(0x6040, 0, 16), E(0x607A, 0, 32)}}},
        PdoDef{false, 1, 0, {}},
        PdoDef{false, 1, 0, {}},
        PdoDef{false, 1, 0, {}},
    }},
    {{
        /* TPDO1: statusword, mode display, position actual -- every SYNC */
        PdoDef{true, 1, 3, {{E(0x6041, 0, 16), E(0x6061, 0, 8), E(0x6064, 0, 32)}}},
        /* TPDO2: velocity actual, current actual, torque actual -- every SYNC */
        PdoDef{true, 1, 3, {{E(0x606C, 0, 32), E(0x6078, 0, 16), E(0x6077, 0, 16)}}},
        /* TPDO3: temperature, derated cap, error code, error register -- every 10th */
        PdoDef{true, 10, 4,
               {{E(0x2010, 0, 16), E(0x2011, 0, 16), E(0x603F, 0, 16), E(0x1001, 0, 8)}}},
        /* TPDO4: accelerometer X, Y, Z -- every 10th SYNC */
        PdoDef{true, 10, 3, {{E(0x2020, 1, 16), E(0x2020, 2, 16), E(0x2020, 3, 16)}}},
    }},
};

/* A TPDO position farther from the last one taken than the node's speed cap
 * (0x6080, read at bring-up) covers in the time between, times this, plus
 * kReachSlackMdeg, is a corrupted frame: the factor covers the jitter of the
 * TPDO's timing (a position sampled early, one taken late), the slack a
 * drive at rest nudged by its controller or a push. */
constexpr int64_t kReachFactor = 2;
constexpr int64_t kReachSlackMdeg = 1000;
/* The time the reach covers at most (no overflow below). */
constexpr int64_t kReachMaxUs = 10000000;

size_t pdo_bytes(const PdoDef &d)
{
    size_t bytes = 0;
    for (size_t k = 0; k < d.count; k++) bytes += d.e[k].bits / 8u;
    return bytes;
}

/* Its PDOs at every SYNC show a node alive whose heartbeats were lost on the
 * wire (a few lost frames in a row): a node is lost only when both stop. */
int64_t last_sign_of_life(const NodeState &n)
{
    return n.last_tpdo_us > n.last_heartbeat_us ? n.last_tpdo_us : n.last_heartbeat_us;
}

bool valid_heartbeat_state(uint8_t s)
{
    return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F;
}

uint32_t sign_extend(uint32_t raw, unsigned bits)
{
    if (bits >= 32) return raw;
    uint32_t m = 1u << (bits - 1);
    return (raw ^ m) - m;
}

}  // namespace

NodeKind node_kind(uint8_t id)
{
    if (id >= 7) return NodeKind::finger;
    if (id >= 4) return NodeKind::small_joint;
    return NodeKind::big_joint;
}

const char *node_kind_text(NodeKind k)
{
    switch (k) {
    case NodeKind::big_joint: return "big joint";
    case NodeKind::small_joint: return "small joint";
    case NodeKind::finger: return "finger";
    }
    return "?";
}

const PdoSet &master_pdo_set() { return kPdoSet; }

uint32_t frame_wire_bits(const can_frame &f)
{
    canfd_frame cf{};
    cf.can_id = f.can_id;
    cf.len = f.can_dlc <= 8 ? f.can_dlc : 8;
    std::memcpy(cf.data, f.data, cf.len);
    canbits b{};
    if (canbits_frame(&cf, 0, &b) != 0) return canbits_worst_bits(cf.len, 0);
    return b.total_bits;
}

uint16_t master_cmd_timeout_ms(const MasterConfig &cfg)
{
    if (cfg.cmd_timeout_ms >= 0) return static_cast<uint16_t>(std::min(cfg.cmd_timeout_ms, 60000));
    const int64_t five = 5 * cfg.sync_period_us / 1000;
    return static_cast<uint16_t>(std::clamp<int64_t>(five, 50, 60000));
}

FrameBudget frame_budget(const MasterConfig &cfg)
{
    FrameBudget b;
    const size_t count = cfg.count < kMaxNodes ? cfg.count : kMaxNodes;
    /* per cycle, independent of the rate: PDOs (averaged over their
     * transmission types) and the SYNC */
    double pdo = 0;
    for (unsigned dir = 0; dir < 2; dir++)
        for (const PdoDef &d : dir ? kPdoSet.tpdo : kPdoSet.rpdo)
            if (d.enabled && d.ttype >= 1 && d.ttype <= 240)
                pdo += static_cast<double>(
                           canbits_worst_bits(static_cast<uint8_t>(pdo_bytes(d)), 0)) /
                       d.ttype;
    const double fixed = static_cast<double>(count) * pdo + frame_wire_bits(sync_frame());
    /* per second: the heartbeats, every frame exact (operational) */
    double hb = 0;
    if (cfg.node_heartbeat_ms > 0)
        for (size_t i = 0; i < count; i++)
            hb += frame_wire_bits(heartbeat_frame(cfg.ids[i], NmtState::operational)) * 1000.0 /
                  cfg.node_heartbeat_ms;
    if (cfg.host_heartbeat_ms > 0)
        hb += frame_wire_bits(heartbeat_frame(kHostNodeId, NmtState::operational)) * 1000.0 /
              cfg.host_heartbeat_ms;
    const double bps = cfg.bitrate_bps > 0 ? cfg.bitrate_bps : 1.0;
    b.rate_hz = cfg.sync_period_us > 0 ? 1e6 / static_cast<double>(cfg.sync_period_us) : 0;
    b.bits_per_cycle = fixed + (b.rate_hz > 0 ? hb / b.rate_hz : 0);
    b.load_percent = 100.0 * b.bits_per_cycle * b.rate_hz / bps;
    const double room = kMaxLoadPercent / 100.0 * bps - hb;
    b.max_rate_hz = room > 0 && fixed > 0 ? static_cast<uint32_t>(room / fixed) : 0;
    return b;
}

bool frame_budget_ok(const MasterConfig &cfg, char *err, size_t cap)
{
    const FrameBudget b = frame_budget(cfg);
    if (b.load_percent <= kMaxLoadPercent) return true;
    char rate[32];
    if (cfg.bitrate_bps % 1000000 == 0)
        std::snprintf(rate, sizeof rate, "%u Mbit/s", cfg.bitrate_bps / 1000000);
    else
        std::snprintf(rate, sizeof rate, "%g kbit/s", cfg.bitrate_bps / 1000.0);
    std::snprintf(err, cap,
                  "the cycle needs %.0f bits = %.1f %% of %s at %g Hz; the highest rate within "
                  "%.0f %% is %u Hz",
                  b.bits_per_cycle, b.load_percent, rate, b.rate_hz, kMaxLoadPercent,
                  b.max_rate_hz);
    return false;
}

const char *event_type_text(EventType t)
{
    switch (t) {
    case EventType::bootup: return "bootup";
    case EventType::node_lost: return "node_lost";
    case EventType::node_back: return "node_back";
    case EventType::emcy: return "emcy";
    case EventType::fault: return "fault";
    case EventType::quick_stop: return "quick_stop";
    case EventType::drive_enabled: return "drive_enabled";
    case EventType::bringup_ok: return "bringup_ok";
    case EventType::bringup_failed: return "bringup_failed";
    case EventType::refused: return "refused";
    case EventType::info: return "info";
    case EventType::hold: return "hold";
    }
    return "?";
}

Master::Master(Bus &bus, Clock &clock, const MasterConfig &cfg)
    : bus_(bus), clock_(clock), cfg_(cfg), sdo_(*this, cfg.sdo_timeout_us)
{
    if (cfg_.count > kMaxNodes) cfg_.count = kMaxNodes;
    for (size_t i = 0; i < cfg_.count; i++) {
        nodes_[i].id = cfg_.ids[i];
        nodes_[i].kind = node_kind(cfg_.ids[i]);
    }
    next_hb_us_ = clock_.now_us();
    load_t_[0] = next_hb_us_;
    load_len_ = 1;
}

NodeState *Master::find(uint8_t id)
{
    int i = index_of(id);
    return i < 0 ? nullptr : &nodes_[static_cast<size_t>(i)];
}

int Master::index_of(uint8_t id) const
{
    for (size_t i = 0; i < cfg_.count; i++)
        if (nodes_[i].id == id) return static_cast<int>(i);
    return -1;
}

BusStatus Master::send(const can_frame &f)
{
    BusStatus s = bus_.send(f);
    if (s == BusStatus::ok) {
        stats_.frames_tx++;
        stats_.bits_tx += frame_wire_bits(f);
        note_wire(f, clock_.now_us());
    } else {
        stats_.tx_errors++;
    }
    return s;
}

BusStatus Master::nmt(NmtCommand cmd, uint8_t node)
{
    if (cmd == NmtCommand::reset_node || cmd == NmtCommand::reset_comm) {
        for (size_t i = 0; i < cfg_.count; i++) {
            NodeState &n = nodes_[i];
            if (node != 0 && n.id != node) continue;
            n.booted = false;
            n.pdo_configured = false;
            n.have_state = false;
            n.last_heartbeat_us = 0; /* not watched until its boot-up: a reset node is silent */
        }
    }
    /* The node's next heartbeat answers the command: believe it at once. */
    const NmtState expect = cmd == NmtCommand::stop          ? NmtState::stopped
                            : cmd == NmtCommand::enter_preop ? NmtState::preop
                                                             : NmtState::unknown;
    if (expect != NmtState::unknown)
        for (size_t i = 0; i < cfg_.count; i++)
            if (node == 0 || nodes_[i].id == node) nodes_[i].nmt_candidate = expect;
    return send(nmt_frame(cmd, node));
}

void Master::post(EventType t, uint8_t node, uint16_t code, uint8_t reg, const char *fmt, ...)
{
    Event e{};
    e.time_us = clock_.now_us();
    e.type = t;
    e.node = node;
    e.code = code;
    e.error_register = reg;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(e.text, sizeof e.text, fmt, ap);
    va_end(ap);
    if (sink_) sink_(e, sink_user_);
    if (ev_len_ == kEventQueue) {   /* keep the newest: drop the oldest */
        ev_head_ = (ev_head_ + 1) % kEventQueue;
        ev_len_--;
        stats_.events_dropped++;
    }
    ev_[(ev_head_ + ev_len_) % kEventQueue] = e;
    ev_len_++;
}

bool Master::pop_event(Event &e)
{
    if (ev_len_ == 0) return false;
    e = ev_[ev_head_];
    ev_head_ = (ev_head_ + 1) % kEventQueue;
    ev_len_--;
    return true;
}

/* ---- dispatch ------------------------------------------------------------------ */

void Master::dispatch(const can_frame &f, int64_t now)
{
    stats_.frames_rx++;
    if ((f.can_id & CAN_ERR_FLAG) == 0) {
        stats_.bits_rx += frame_wire_bits(f);
        note_wire(f, now);
    }
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
        stats_.unknown_frames++;
        return;
    }
    const uint32_t id = f.can_id & CAN_SFF_MASK;
    /* The bus delivers other stations' frames only (no echo of our own):
     * an NMT command, a SYNC or a host heartbeat is another master's. */
    if (id == kCobNmt || id == kCobSync || id == kCobHeartbeat + kHostNodeId) {
        on_foreign(id, f);
        return;
    }
    const uint8_t node_id = static_cast<uint8_t>(id & 0x7F);
    const uint32_t fn = id & 0x780;
    NodeState *n = node_id ? find(node_id) : nullptr;

    if (fn == kCobSdoTx && node_id != 0) {
        if (n) n->present = true;
        if (n && f.can_dlc == 8) {
            const size_t i = static_cast<size_t>(n - nodes_.data());
            const uint8_t scs = static_cast<uint8_t>(f.data[0] >> 5);
            const uint32_t mux = 0x80000000u | (get_le(&f.data[1], 2) << 8) | f.data[3];
            /* A late answer to a request that timed out, while another request
             * is awaited; an answer naming the awaited object is taken (a
             * retry of the same request accepts either copy). */
            if (sdo_stale_mux_[i] != 0 && mux == sdo_stale_mux_[i] && mux != sdo_last_mux_[i] &&
                (scs == kSdoScsUploadInitiate || scs == kSdoScsDownloadInitiate)) {
                sdo_stale_mux_[i] = 0;
                stats_.sdo_stale++;
                return;
            }
        }
        if (node_id == sdo_node_ && !sdo_got_) {
            sdo_frame_ = f;
            sdo_got_ = true;
        } else if (n) {
            const size_t i = static_cast<size_t>(n - nodes_.data());
            if (par_wait_[i] && !par_have_[i]) {
                par_rx_[i] = f;
                par_have_[i] = true;
                if (--par_pending_ == 0) par_done_ = true;
            }
        }
        return;
    }
    if (!n) {
        stats_.unknown_frames++;
        return;
    }
    if (fn == kCobHeartbeat) {
        if (f.can_dlc < 1) {
            stats_.unknown_frames++;
            return;
        }
        on_heartbeat(*n, f.data[0], now);
        return;
    }
    if (fn == kCobEmcy) {
        Emcy e{};
        if (emcy_decode(f, e))
            on_emcy(*n, e);
        else
            stats_.unknown_frames++;
        return;
    }
    if (fn >= kCobTpdo1 && fn <= kCobTpdo1 + 0x300 && ((fn - kCobTpdo1) % 0x100) == 0) {
        on_tpdo(*n, (fn - kCobTpdo1) / 0x100 + 1, f, now);
        return;
    }
    stats_.unknown_frames++;
}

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

void Master::store(NodeState &n, uint16_t index, uint8_t sub, uint32_t raw)
{
    switch (index) {
    case 0x6041: n.statusword = static_cast<uint16_t>(raw); break;
    case 0x6061: n.mode_display = static_cast<int8_t>(raw); break;
    case 0x6064: n.position_mdeg = static_cast<int32_t>(raw); break;
    case 0x606C: n.velocity_mdeg_s = static_cast<int32_t>(raw); break;
    case 0x6078: n.current_permille = static_cast<int16_t>(raw); break;
    case 0x6077: n.torque_permille = static_cast<int16_t>(raw); break;
    case 0x2010: n.temperature_dC = static_cast<int16_t>(raw); break;
    case 0x2011: n.derated_cap_permille = static_cast<uint16_t>(raw); break;
    case 0x603F: n.error_code = static_cast<uint16_t>(raw); break;
    case 0x1001: n.error_register = static_cast<uint8_t>(raw); break;
    case 0x2020:
        if (sub >= 1 && sub <= 3) n.accel_mm_s2[sub - 1u] = static_cast<int16_t>(raw);
        break;
    default: break;
    }
}

void Master::on_tpdo(NodeState &n, unsigned num, const can_frame &f, int64_t now)
{
    if (!n.pdo_configured) {
        stats_.pdo_unconfigured++;
        return;
    }
    const PdoDef &d = kPdoSet.tpdo[num - 1];
    if (!d.enabled) {
        stats_.pdo_unconfigured++;
        return;
    }
    const size_t bytes = pdo_bytes(d);
    if (f.can_dlc < bytes) {
        stats_.pdo_short++;
        return;
    }
    /* Plausibility, before anything is stored: a statusword that changes the
     * drive's state is believed when the next TPDO agrees, and a position
     * farther from the last one than the node can move in the time between is
     * dropped (a frame corrupted on the wire, which the CRC missed, must not
     * stop the arm nor set a target). A real change costs one TPDO period. */
    size_t off = 0;
    bool has_sw = false;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        const size_t nb = e.bits / 8u;
        const uint32_t raw = sign_extend(get_le(&f.data[off], nb), e.bits);
        off += nb;
        if (!n.have_state) continue;
        if (e.index == 0x6041) {
            const DriveState seen = drive_state(static_cast<uint16_t>(raw));
            if (seen != n.drive && (!n.tpdo_pending || n.pending_drive != seen)) {
                n.tpdo_pending = true;
                n.pending_drive = seen;
                stats_.tpdo_unconfirmed++;
                return;
            }
        } else if (e.index == 0x6064 && n.limits_read && n.last_position_us != 0) {
            /* from the last position taken (not the last TPDO of any number), so
             * that a real jump is taken once the time since covers it */
            int64_t dt_us = now > n.last_position_us ? now - n.last_position_us : 0;
            if (dt_us > kReachMaxUs) dt_us = kReachMaxUs;
            const int64_t cap_mdeg_s = kMdegPerSecPerRpm * static_cast<int64_t>(n.max_speed_rpm);
            const int64_t reach = kReachFactor * cap_mdeg_s * dt_us / 1000000 + kReachSlackMdeg;
            const int64_t jump = static_cast<int64_t>(static_cast<int32_t>(raw)) - n.position_mdeg;
            if (jump > reach || jump < -reach) {
                stats_.tpdo_implausible++;
                return;
            }
        }
    }
    off = 0;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        const size_t nb = e.bits / 8u;
        store(n, e.index, e.sub, sign_extend(get_le(&f.data[off], nb), e.bits));
        if (e.index == 0x6041) has_sw = true;
        if (e.index == 0x6064) n.last_position_us = now;
        off += nb;
    }
    n.tpdo_count++;
    n.last_tpdo_us = now;
    if (!has_sw) return;
    n.have_state = true;
    n.tpdo_pending = false;
    const DriveState before = n.drive;
    n.drive = drive_state(n.statusword);
    if (n.drive == before) return;
    if (n.drive == DriveState::operation_enabled) {
        post(EventType::drive_enabled, n.id, 0, 0, "node %u operation enabled (mode %d)", n.id,
             n.mode_display);
    } else if (n.drive == DriveState::quick_stop_active && before == DriveState::operation_enabled &&
               n.want_enabled && !n.quick_stopped) {
        /* stopped on its own, and its EMCY (if any) not heard: the same reaction */
        on_self_stop(n, n.error_code, now);
    } else if (n.drive == DriveState::fault || n.drive == DriveState::fault_reaction_active) {
        if (before == DriveState::fault || before == DriveState::fault_reaction_active) return;
        const uint16_t code = n.last_emcy.code ? n.last_emcy.code : n.error_code;
        char what[96];
        if (code)
            std::snprintf(what, sizeof what, "error 0x%04X %s", code, emcy_code_text(code));
        else
            std::snprintf(what, sizeof what, "no error code received yet");
        post(EventType::fault, n.id, code, n.last_emcy.error_register,
             "node %u drive fault (statusword 0x%04X, %s)", n.id, n.statusword, what);
        if (armed_ && !halted_) {
            char why[kTextLen];
            std::snprintf(why, sizeof why, "node %u fault: %s", n.id, what);
            hold_all(n.id, why);
        }
    }
}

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

void Master::note_wire(const can_frame &f, int64_t now)
{
    /* Each frame occupies the wire for its exact length, ending when it was
     * seen or, when frames were seen together (read in a burst), right after
     * the one before: the timeline never overlaps, so the load is <= 100 %.
     * (The *_us_ members of the wire timeline hold nanoseconds.) */
    const uint32_t bps = cfg_.bitrate_bps ? cfg_.bitrate_bps : 1000000;
    const int64_t d = static_cast<int64_t>(canbits_ns(frame_wire_bits(f), 0, bps, bps));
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

bool Master::encode_rpdo(size_t i, unsigned num, can_frame &f) const
{
    if (num < 1 || num > 4 || i >= cfg_.count) return false;
    const PdoDef &d = kPdoSet.rpdo[num - 1];
    if (!d.enabled) return false;
    const NodeState &n = nodes_[i];
    f = can_frame{};
    f.can_id = kCobRpdo1 + 0x100u * (num - 1) + n.id;
    size_t off = 0;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        uint32_t v = 0;
        if (e.index == 0x6040) v = n.controlword;
        else if (e.index == 0x607A) v = static_cast<uint32_t>(n.target_mdeg);
        put_le(&f.data[off], v, e.bits / 8u);
        off += e.bits / 8u;
    }
    f.can_dlc = static_cast<uint8_t>(off);
    return true;
}

void Master::do_cycle(int64_t now)
{
    if (hook_) hook_->on_cycle(*this, now);
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        step_drive(n);
        if (n.lost || n.nmt != NmtState::operational || !n.pdo_configured || !n.have_state)
            continue;
        can_frame f{};
        if (encode_rpdo(i, 1, f)) (void)send(f);
    }
    (void)send(sync_frame());
    stats_.sync_sent++;
}

void Master::start_cycle()
{
    if (cycling_) return;
    cycling_ = true;
    next_sync_us_ = clock_.now_us();
}

/* ---- pumping -------------------------------------------------------------------- */

void Master::pump_core(int64_t deadline, const bool *stop)
{
    for (;;) {
        /* Every frame already waiting is read before the timers run: a master
         * that was late must not judge the nodes on stale silence. */
        can_frame f{};
        while (!(stop && *stop) && bus_.receive(f, 0) == BusStatus::ok)
            dispatch(f, clock_.now_us());
        int64_t now = clock_.now_us();
        check_stall(now);
        run_timers(now);
        due_us_ = next_due();
        if ((stop && *stop) || now >= deadline) return;
        const int64_t wake = std::min(deadline, due_us_);
        int64_t timeout = wake - now;
        if (timeout < 0) timeout = 0;
        BusStatus s = bus_.receive(f, timeout);
        if (s == BusStatus::ok) {
            dispatch(f, clock_.now_us());
        } else if (s != BusStatus::timeout) {
            /* a broken bus: do not spin; the timers will report lost nodes */
            stats_.rx_errors++;
            std::this_thread::sleep_for(std::chrono::microseconds(timeout < 1000 ? timeout : 1000));
        }
    }
}

void Master::pump(int64_t duration_us) { pump_core(clock_.now_us() + duration_us, nullptr); }
void Master::pump_until(int64_t deadline_us) { pump_core(deadline_us, nullptr); }

void Master::note_sdo_request(const can_frame &f)
{
    const uint32_t id = f.can_id & CAN_SFF_MASK;
    if ((id & 0x780) != kCobSdoRx || f.can_dlc != 8) return;
    const int i = index_of(static_cast<uint8_t>(id & 0x7F));
    if (i < 0) return;
    const uint8_t ccs = static_cast<uint8_t>(f.data[0] >> 5);
    if (ccs == kSdoCcsUploadInitiate || ccs == kSdoCcsDownloadInitiate)
        sdo_last_mux_[static_cast<size_t>(i)] =
            0x80000000u | (get_le(&f.data[1], 2) << 8) | f.data[3];
}

void Master::note_sdo_timeout(uint8_t node)
{
    const int i = index_of(node);
    if (i >= 0) sdo_stale_mux_[static_cast<size_t>(i)] = sdo_last_mux_[static_cast<size_t>(i)];
}

BusStatus Master::sdo_send(const can_frame &f)
{
    note_sdo_request(f);
    return send(f);
}

bool Master::sdo_wait(uint8_t node, can_frame &out, int64_t timeout_us)
{
    sdo_node_ = node;
    sdo_got_ = false;
    pump_core(clock_.now_us() + timeout_us, &sdo_got_);
    sdo_node_ = 0;
    if (!sdo_got_) {
        note_sdo_timeout(node);
        return false;
    }
    out = sdo_frame_;
    sdo_got_ = false;
    return true;
}

/* ---- PDO configuration ---------------------------------------------------------- */

bool Master::sdo_check(const SdoResult &r, uint8_t node, uint16_t index, uint8_t sub, bool upload,
                       char *err, size_t cap)
{
    if (r.ok()) return true;
    sdo_result_text(r, node, index, sub, upload, err, cap);
    return false;
}

size_t Master::pdo_config_ops(uint8_t node, SdoOp *out, size_t cap)
{
    size_t k = 0;
    auto add = [&](uint16_t index, uint8_t sub, uint8_t size, uint32_t value) {
        if (k < cap) {
            out[k].index = index;
            out[k].sub = sub;
            out[k].upload = false;
            out[k].size = size;
            out[k].value = value;
        }
        k++;
    };
    for (unsigned dir = 0; dir < 2; dir++) {
        const bool tx = dir == 1;
        for (unsigned p = 0; p < 4; p++) {
            const PdoDef &d = tx ? kPdoSet.tpdo[p] : kPdoSet.rpdo[p];
            const uint16_t comm = static_cast<uint16_t>((tx ? 0x1800 : 0x1400) + p);
            const uint16_t map = static_cast<uint16_t>((tx ? 0x1A00 : 0x1600) + p);
            uint32_t cob = (tx ? kCobTpdo1 : kCobRpdo1) + 0x100u * p + node;
            if (tx) cob |= 0x40000000u;   /* no RTR */
            add(comm, 1, 4, cob | 0x80000000u);   /* disabled while changed */
            if (!d.enabled) continue;
            add(comm, 2, 1, d.ttype);
            add(map, 0, 1, 0);
            for (uint8_t m = 0; m < d.count; m++)
                add(map, static_cast<uint8_t>(m + 1), 4,
                    pdo_map_entry(d.e[m].index, d.e[m].sub, d.e[m].bits));
            add(map, 0, 1, d.count);
            add(comm, 1, 4, cob);
        }
    }
    return k;
}

bool Master::configure_pdos(uint8_t node, char *err, size_t cap)
{
    NodeState *n = find(node);
    if (!n) {
        std::snprintf(err, cap, "node %u is not one of the master's nodes", node);
        return false;
    }
    n->pdo_configured = false;
    std::array<SdoOp, 64> ops{};
    const size_t count = pdo_config_ops(node, ops.data(), ops.size());
    for (size_t k = 0; k < count && k < ops.size(); k++) {
        uint8_t b[4];
        put_le(b, ops[k].value, ops[k].size);
        SdoResult r = sdo_.download(node, ops[k].index, ops[k].sub, b, ops[k].size);
        if (!sdo_check(r, node, ops[k].index, ops[k].sub, false, err, cap)) return false;
    }
    n->pdo_configured = true;
    return true;
}

void Master::sdo_parallel(const uint8_t *ids, SdoOp *ops, SdoResult *results, size_t count)
{
    par_pending_ = 0;
    par_done_ = false;
    par_wait_.fill(false);
    par_have_.fill(false);
    std::array<int, kMaxNodes> slot{};
    for (size_t k = 0; k < count; k++) {
        results[k] = SdoResult{};
        slot[k] = index_of(ids[k]);
        if (slot[k] < 0 || par_wait_[static_cast<size_t>(slot[k])]) {
            results[k].error = SdoError::bad_argument;
            slot[k] = -1;
            continue;
        }
        if (sdo_send(sdo_expedited_request(ids[k], ops[k])) != BusStatus::ok) {
            results[k].error = SdoError::bus;
            slot[k] = -1;
            continue;
        }
        par_wait_[static_cast<size_t>(slot[k])] = true;
        par_pending_++;
    }
    if (par_pending_ > 0) pump_core(clock_.now_us() + sdo_.timeout_us(), &par_done_);
    for (size_t k = 0; k < count; k++) {
        if (slot[k] < 0) continue;
        const size_t i = static_cast<size_t>(slot[k]);
        if (!par_have_[i]) {
            note_sdo_timeout(ids[k]);
            results[k].error = SdoError::timeout;
            results[k].abort_code = abort::timeout;
            (void)send(sdo_abort_frame(ids[k], ops[k].index, ops[k].sub, abort::timeout));
            continue;
        }
        results[k] = sdo_expedited_answer(par_rx_[i], ops[k]);
        if (!results[k].ok() && results[k].error != SdoError::aborted && results[k].abort_code)
            (void)send(sdo_abort_frame(ids[k], ops[k].index, ops[k].sub, results[k].abort_code));
    }
    par_wait_.fill(false);
    par_pending_ = 0;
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
    /* Send the quick stop now rather than at the next SYNC. */
    if (cycling_) {
        for (size_t i = 0; i < cfg_.count; i++) {
            NodeState &n = nodes_[i];
            if (!n.quick_stopped || n.lost || n.nmt != NmtState::operational || !n.pdo_configured)
                continue;
            can_frame f{};
            if (encode_rpdo(i, 1, f)) (void)send(f);
        }
        (void)send(sync_frame());
        stats_.sync_sent++;
    }
}

/* ---- bring-up ------------------------------------------------------------------- */

bool Master::probe_nodes(char *err, size_t cap)
{
    const int64_t t0 = clock_.now_us();
    if (cfg_.probe_with_reset_comm) (void)nmt(NmtCommand::reset_comm, 0);
    const int64_t deadline = t0 + cfg_.bootup_timeout_us;
    for (;;) {
        bool all = true;
        for (size_t i = 0; i < cfg_.count; i++)
            if (!nodes_[i].booted) all = false;
        if (all || clock_.now_us() >= deadline) break;
        pump(10000);
    }
    /* A node that did not send its boot-up may still be running: ask it. */
    char missing[64] = {};
    size_t len = 0;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        if (n.booted) continue;
        uint32_t dt = 0;
        SdoResult r{};
        for (unsigned k = 0; k <= cfg_.sdo_retries; k++) {
            if (k) stats_.sdo_retries++;
            r = sdo_.read_u32(n.id, 0x1000, 0, dt);
            if (r.error != SdoError::timeout && r.error != SdoError::malformed) break;
        }
        if (r.ok() || r.error == SdoError::aborted) {
            n.present = true;
            continue;
        }
        int w = std::snprintf(missing + len, sizeof missing - len, "%s%u", len ? " " : "", n.id);
        if (w > 0 && static_cast<size_t>(w) < sizeof missing - len) len += static_cast<size_t>(w);
    }
    if (len) {
        std::snprintf(err, cap, "node(s) %s: no boot-up within %lld ms and no answer to an SDO "
                                "read of 0x1000",
                      missing, static_cast<long long>(cfg_.bootup_timeout_us / 1000));
        return false;
    }
    return true;
}

bool Master::parallel_step(std::array<SdoOp, kMaxNodes> &ops, char *err, size_t cap)
{
    std::array<uint8_t, kMaxNodes> ids{};
    std::array<SdoResult, kMaxNodes> res{};
    for (size_t i = 0; i < cfg_.count; i++) ids[i] = nodes_[i].id;
    sdo_parallel(ids.data(), ops.data(), res.data(), cfg_.count);
    /* A timeout or a malformed answer is tried again, up to cfg_.sdo_retries
     * times (a lost, late or garbled frame on a busy bus is no reason to give
     * up a bring-up); an abort from the node and every other failure are
     * final. */
    for (unsigned attempt = 0; attempt < cfg_.sdo_retries; attempt++) {
        std::array<uint8_t, kMaxNodes> rid{};
        std::array<SdoOp, kMaxNodes> rop{};
        std::array<SdoResult, kMaxNodes> rres{};
        std::array<size_t, kMaxNodes> at{};
        size_t nr = 0;
        for (size_t i = 0; i < cfg_.count; i++) {
            if (res[i].error != SdoError::timeout && res[i].error != SdoError::malformed) continue;
            rid[nr] = ids[i];
            rop[nr] = ops[i];
            at[nr++] = i;
        }
        if (nr == 0) break;
        stats_.sdo_retries += static_cast<uint32_t>(nr);
        sdo_parallel(rid.data(), rop.data(), rres.data(), nr);
        for (size_t k = 0; k < nr; k++) {
            ops[at[k]] = rop[k];
            res[at[k]] = rres[k];
        }
    }
    for (size_t i = 0; i < cfg_.count; i++)
        if (!sdo_check(res[i], ids[i], ops[i].index, ops[i].sub, ops[i].upload, err, cap))
            return false;
    return true;
}

bool Master::check_nodes(char *err, size_t cap)
{
    std::array<SdoOp, kMaxNodes> ops{};
    for (size_t i = 0; i < cfg_.count; i++) ops[i] = SdoOp{0x1000, 0, true, 4, 0};
    if (!parallel_step(ops, err, cap)) return false;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.device_type = ops[i].value;
        if (n.device_type != cfg_.expected_device_type) {
            std::snprintf(err, cap,
                          "node %u refused: device type 0x1000 = 0x%08X, expected 0x%08X (CiA 402 "
                          "servo drive)",
                          n.id, static_cast<unsigned>(n.device_type),
                          static_cast<unsigned>(cfg_.expected_device_type));
            return false;
        }
    }
    for (uint8_t s = 1; s <= 4; s++) {
        for (size_t i = 0; i < cfg_.count; i++) ops[i] = SdoOp{0x1018, s, true, 4, 0};
        if (!parallel_step(ops, err, cap)) return false;
        for (size_t i = 0; i < cfg_.count; i++) {
            NodeState &n = nodes_[i];
            uint32_t *idv[4] = {&n.vendor_id, &n.product_code, &n.revision, &n.serial};
            *idv[s - 1] = ops[i].value;
        }
    }
    if (!cfg_.check_identity) return true;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        const uint32_t want = cfg_.expected_product[static_cast<size_t>(n.kind)];
        if (n.vendor_id != cfg_.expected_vendor_id || n.product_code != want) {
            std::snprintf(err, cap,
                          "node %u refused: identity 0x1018 vendor 0x%08X product 0x%08X, "
                          "expected vendor 0x%08X product 0x%08X (%s)",
                          n.id, static_cast<unsigned>(n.vendor_id),
                          static_cast<unsigned>(n.product_code),
                          static_cast<unsigned>(cfg_.expected_vendor_id),
                          static_cast<unsigned>(want), node_kind_text(n.kind));
            return false;
        }
    }
    return true;
}

bool Master::configure_nodes(char *err, size_t cap)
{
    /* Every node gets the same list (values differ by node ID), so step k of
     * every list runs on all nodes at once. */
    constexpr size_t kOps = 64;
    std::array<std::array<SdoOp, kOps>, kMaxNodes> list{};
    size_t count = 0;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.pdo_configured = false;
        std::array<SdoOp, kOps> &l = list[i];
        size_t k = 0;
        l[k++] = SdoOp{0x1016, 1, false, 4,
                       (static_cast<uint32_t>(kHostNodeId) << 16) | cfg_.node_watch_host_ms};
        l[k++] = SdoOp{0x1017, 0, false, 2, cfg_.node_heartbeat_ms};
        /* command timeout: no new command for this long = controlled stop, hold */
        l[k++] = SdoOp{0x2040, 0, false, 2, master_cmd_timeout_ms(cfg_)};
        k += pdo_config_ops(n.id, l.data() + k, kOps - k - 1);
        l[k++] = SdoOp{0x6060, 0, false, 1, static_cast<uint8_t>(kModeCsp)};
        count = k;
    }
    std::array<SdoOp, kMaxNodes> ops{};
    for (size_t k = 0; k < count; k++) {
        for (size_t i = 0; i < cfg_.count; i++) ops[i] = list[i][k];
        if (!parallel_step(ops, err, cap)) return false;
    }
    for (size_t i = 0; i < cfg_.count; i++) nodes_[i].pdo_configured = true;
    /* limits, then the actual position */
    const SdoOp reads[4] = {{0x607D, 1, true, 4, 0}, {0x607D, 2, true, 4, 0},
                            {0x6080, 0, true, 4, 0}, {0x6064, 0, true, 4, 0}};
    for (const SdoOp &rd : reads) {
        for (size_t i = 0; i < cfg_.count; i++) ops[i] = rd;
        if (!parallel_step(ops, err, cap)) return false;
        for (size_t i = 0; i < cfg_.count; i++) {
            NodeState &n = nodes_[i];
            const uint32_t v = ops[i].value;
            if (rd.index == 0x607D && rd.sub == 1) n.limit_min_mdeg = static_cast<int32_t>(v);
            if (rd.index == 0x607D && rd.sub == 2) n.limit_max_mdeg = static_cast<int32_t>(v);
            if (rd.index == 0x6080) n.max_speed_rpm = v;
            if (rd.index == 0x6064) n.position_mdeg = static_cast<int32_t>(v);
        }
    }
    /* No jump on a (re)start: the target becomes the actual position before
     * anything can enable the drive. */
    for (size_t i = 0; i < cfg_.count; i++)
        ops[i] = SdoOp{0x607A, 0, false, 4, static_cast<uint32_t>(nodes_[i].position_mdeg)};
    if (!parallel_step(ops, err, cap)) return false;
    /* A defined controlword before the first SYNC: quick stop, which holds a
     * drive found powered (QUICK STOP ACTIVE stays, operation enabled stops
     * and holds) and leaves a disabled one as it is. Never a stale enable. */
    for (size_t i = 0; i < cfg_.count; i++) ops[i] = SdoOp{0x6040, 0, false, 2, cw::quick_stop};
    if (!parallel_step(ops, err, cap)) return false;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.limits_read = true;
        n.target_mdeg = n.position_mdeg;
        n.controlword = cw::quick_stop;
    }
    return true;
}

bool Master::enable_drives(int64_t timeout_us, char *err, size_t cap)
{
    const int64_t deadline = clock_.now_us() + timeout_us;
    for (size_t i = 0; i < cfg_.count; i++) {
        nodes_[i].want_enabled = true;
        nodes_[i].quick_stopped = false;
        nodes_[i].fault_resets = 0;
    }
    while (!all_enabled() && clock_.now_us() < deadline) {
        pump(cfg_.sync_period_us);
        for (size_t i = 0; i < cfg_.count; i++) {
            const NodeState &n = nodes_[i];
            if (n.lost) {
                std::snprintf(err, cap, "node %u lost while enabling the drives", n.id);
                return false;
            }
        }
    }
    if (all_enabled()) return true;
    for (size_t i = 0; i < cfg_.count; i++) {
        const NodeState &n = nodes_[i];
        if (!n.have_state) {
            std::snprintf(err, cap, "node %u: no TPDO with its statusword within %lld ms", n.id,
                          static_cast<long long>(timeout_us / 1000));
            return false;
        }
        if (n.drive == DriveState::fault || n.drive == DriveState::fault_reaction_active) {
            const uint16_t code = n.last_emcy.code ? n.last_emcy.code : n.error_code;
            std::snprintf(err, cap,
                          "node %u stays in fault after %u fault reset(s) (error 0x%04X %s)",
                          n.id, n.fault_resets, code, emcy_code_text(code));
            return false;
        }
        if (n.drive != DriveState::operation_enabled) {
            std::snprintf(err, cap, "node %u did not reach operation enabled within %lld ms "
                                    "(state %s, statusword 0x%04X)",
                          n.id, static_cast<long long>(timeout_us / 1000),
                          drive_state_text(n.drive), n.statusword);
            return false;
        }
        if (n.mode_display != kModeCsp) {
            std::snprintf(err, cap, "node %u runs mode %d, not cyclic synchronous position (8)",
                          n.id, n.mode_display);
            return false;
        }
    }
    std::snprintf(err, cap, "drives not enabled within %lld ms",
                  static_cast<long long>(timeout_us / 1000));
    return false;
}

bool Master::listen_for_master(char *err, size_t cap)
{
    /* Silent (no heartbeat of ours) so that a running master is not
     * disturbed by a newcomer that will go away again. */
    foreign_seen_ = false;
    if (cfg_.listen_tenths == 0 || cfg_.host_heartbeat_ms == 0) return true;
    const bool producer = hb_producer_on_;
    hb_producer_on_ = false;
    pump(static_cast<int64_t>(cfg_.host_heartbeat_ms) * 100 * cfg_.listen_tenths);
    hb_producer_on_ = producer;
    next_hb_us_ = clock_.now_us();
    if (!foreign_seen_) return true;
    std::snprintf(err, cap,
                  "another CANopen master is on the bus: %.80s seen; send the command through the "
                  "running daemon: see `jaco2 --help`",
                  foreign_what_);
    return false;
}

/* Sends cmd to every node whose NMT state is not want yet, again every
 * cfg_.nmt_repeat_us (NMT is unconfirmed: the heartbeat is the answer), until
 * all are there or the deadline passes. which: the nodes concerned (null: all). */
static bool all_in(const std::array<NodeState, kMaxNodes> &nodes, size_t count, NmtState want,
                   const bool *which)
{
    for (size_t i = 0; i < count; i++)
        if ((!which || which[i]) && nodes[i].nmt != want) return false;
    return true;
}

bool Master::nmt_confirmed(NmtCommand cmd, NmtState want, char *err, size_t cap)
{
    return nmt_confirmed_some(cmd, want, nullptr, err, cap);
}

bool Master::nmt_confirmed_some(NmtCommand cmd, NmtState want, const bool *which, char *err,
                                size_t cap)
{
    const int64_t deadline = clock_.now_us() + cfg_.enable_timeout_us;
    bool first = true;
    while (!all_in(nodes_, cfg_.count, want, which)) {
        if (clock_.now_us() >= deadline) {
            for (size_t i = 0; i < cfg_.count; i++)
                if ((!which || which[i]) && nodes_[i].nmt != want) {
                    std::snprintf(err, cap, "node %u did not report %s after NMT %s (%lld ms)",
                                  nodes_[i].id, nmt_state_text(want),
                                  cmd == NmtCommand::start ? "start" : "enter pre-operational",
                                  static_cast<long long>(cfg_.enable_timeout_us / 1000));
                    return false;
                }
        }
        for (size_t i = 0; i < cfg_.count; i++) {
            if ((which && !which[i]) || nodes_[i].nmt == want) continue;
            if (!first) stats_.nmt_repeats++;
            (void)nmt(cmd, nodes_[i].id);
        }
        first = false;
        const int64_t until = std::min(deadline, clock_.now_us() + cfg_.nmt_repeat_us);
        while (clock_.now_us() < until && !all_in(nodes_, cfg_.count, want, which))
            pump(std::min<int64_t>(cfg_.sync_period_us, until - clock_.now_us()));
    }
    return true;
}

bool Master::bring_up(char *err, size_t cap)
{
    armed_ = false;
    halted_ = false;
    halt_reason_[0] = '\0';
    cycling_ = false;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.want_enabled = false;
        n.quick_stopped = false;
        n.lost = false;
    }
    char why[kTextLen] = {};
    bool ok = frame_budget_ok(cfg_, why, sizeof why);
    if (ok) ok = listen_for_master(why, sizeof why);
    if (ok) ok = probe_nodes(why, sizeof why);
    if (ok) ok = check_nodes(why, sizeof why);
    if (ok) {
        /* a node that missed the reset communication: to pre-operational */
        std::array<bool, kMaxNodes> which{};
        bool any = false;
        for (size_t i = 0; i < cfg_.count; i++) {
            which[i] = !nodes_[i].booted && nodes_[i].nmt != NmtState::preop;
            any = any || which[i];
        }
        if (any)
            ok = nmt_confirmed_some(NmtCommand::enter_preop, NmtState::preop, which.data(), why,
                                    sizeof why);
    }
    if (ok) ok = configure_nodes(why, sizeof why);
    if (ok) {
        start_cycle();
        /* The NMT state comes back with the next heartbeat; the TPDOs with the
         * first SYNCs. Drives found powered (QUICK STOP ACTIVE after a host
         * that left, or still enabled) get quick stop, never disable voltage,
         * until enable_drives() takes them on with transition 16. */
        ok = nmt_confirmed(NmtCommand::start, NmtState::operational, why, sizeof why);
        if (ok) ok = enable_drives(cfg_.enable_timeout_us, why, sizeof why);
    }
    if (!ok) {
        for (size_t i = 0; i < cfg_.count; i++) nodes_[i].want_enabled = false;
        if (cycling_) {
            hold_all(0, why);
            pump(3 * cfg_.sync_period_us);
        }
        post(EventType::bringup_failed, 0, 0, 0, "bring-up failed: %s", why);
        std::snprintf(err, cap, "%s", why);
        return false;
    }
    armed_ = true;
    post(EventType::bringup_ok, 0, 0, 0, "bring-up done: %zu nodes operation enabled in CSP",
         cfg_.count);
    return true;
}

bool Master::recover(char *err, size_t cap)
{
    /* A node that rebooted, left operational or is gone needs the whole
     * bring-up (which sets targets to the actual positions again). */
    bool whole = !armed_ || !cycling_;
    for (size_t i = 0; i < cfg_.count; i++) {
        const NodeState &n = nodes_[i];
        if (n.lost || n.nmt != NmtState::operational || !n.pdo_configured || !n.have_state)
            whole = true;
    }
    if (whole) {
        post(EventType::info, 0, 0, 0, "recover: bring-up again (%s)",
             halted_ ? halt_reason_ : "the arm is not running");
        return bring_up(err, cap);
    }
    const bool was_halted = halted_;
    char before[kTextLen];
    std::snprintf(before, sizeof before, "%s", halted_ ? halt_reason_ : "not halted");
    halted_ = false;
    halt_reason_[0] = '\0';
    foreign_seen_ = false;
    for (size_t i = 0; i < cfg_.count; i++) nodes_[i].target_mdeg = nodes_[i].position_mdeg;
    char why[kTextLen] = {};
    if (!enable_drives(cfg_.enable_timeout_us, why, sizeof why)) {
        hold_all(0, why);
        std::snprintf(err, cap, "recover failed: %s", why);
        post(EventType::refused, 0, 0, 0, "%s", err);
        return false;
    }
    post(EventType::info, 0, 0, 0, "recovered%s%s: every drive operation enabled",
         was_halted ? " from " : "", was_halted ? before : "");
    return true;
}

}  // namespace jaco2::canopen
