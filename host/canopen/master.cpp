/* master.cpp -- the CANopen master of the JACO2 arm. */
#include "master.h"

#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace jaco2::canopen {

namespace {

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

/* Estimated on-wire bits of a classic frame with an 11-bit ID, without stuffing. */
uint32_t frame_bits(const can_frame &f) { return 47u + 8u * f.can_dlc; }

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
        stats_.bits_tx += frame_bits(f);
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
        }
    }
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
    stats_.bits_rx += frame_bits(f);
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
        stats_.unknown_frames++;
        return;
    }
    const uint32_t id = f.can_id & CAN_SFF_MASK;
    const uint8_t node_id = static_cast<uint8_t>(id & 0x7F);
    const uint32_t fn = id & 0x780;
    NodeState *n = node_id ? find(node_id) : nullptr;

    if (fn == kCobSdoTx && node_id != 0) {
        if (n) n->present = true;
        if (node_id == sdo_node_ && !sdo_got_) {
            sdo_frame_ = f;
            sdo_got_ = true;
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
        if (armed_ && !halted_) {
            char why[kTextLen];
            std::snprintf(why, sizeof why, "node %u rebooted while running", n.id);
            quick_stop_all(n.id, why);
        }
        return;
    }
    const NmtState before = n.nmt;
    n.nmt = s;
    if (armed_ && !halted_ && before == NmtState::operational && s != NmtState::operational) {
        char why[kTextLen];
        std::snprintf(why, sizeof why, "node %u left operational (now %s)", n.id, nmt_state_text(s));
        quick_stop_all(n.id, why);
    }
}

void Master::on_emcy(NodeState &n, const Emcy &e)
{
    n.last_emcy = e;
    n.emcy_count++;
    char reg[96];
    error_register_text(e.error_register, reg, sizeof reg);
    post(EventType::emcy, n.id, e.code, e.error_register,
         "node %u EMCY 0x%04X %s (error register 0x%02X: %s)", n.id, e.code,
         emcy_code_text(e.code), e.error_register, reg);
    if (armed_ && !halted_ && e.code != 0 && emcy_is_fault(e.code)) {
        char why[kTextLen];
        std::snprintf(why, sizeof why, "node %u fault: EMCY 0x%04X %s", n.id, e.code,
                      emcy_code_text(e.code));
        quick_stop_all(n.id, why);
    }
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
    size_t bytes = 0;
    for (size_t k = 0; k < d.count; k++) bytes += d.e[k].bits / 8u;
    if (f.can_dlc < bytes) {
        stats_.pdo_short++;
        return;
    }
    size_t off = 0;
    bool has_sw = false;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        const size_t nb = e.bits / 8u;
        uint32_t raw = sign_extend(get_le(&f.data[off], nb), e.bits);
        store(n, e.index, e.sub, raw);
        if (e.index == 0x6041) has_sw = true;
        off += nb;
    }
    n.tpdo_count++;
    n.last_tpdo_us = now;
    if (!has_sw) return;
    n.have_state = true;
    const DriveState before = n.drive;
    n.drive = drive_state(n.statusword);
    if (n.drive == before) return;
    if (n.drive == DriveState::operation_enabled) {
        post(EventType::drive_enabled, n.id, 0, 0, "node %u operation enabled (mode %d)", n.id,
             n.mode_display);
    } else if (n.drive == DriveState::fault || n.drive == DriveState::fault_reaction_active) {
        if (before == DriveState::fault || before == DriveState::fault_reaction_active) return;
        const uint16_t code = n.last_emcy.code ? n.last_emcy.code : n.error_code;
        post(EventType::fault, n.id, code, n.last_emcy.error_register,
             "node %u drive fault (statusword 0x%04X, error 0x%04X %s)", n.id, n.statusword, code,
             emcy_code_text(code));
        if (armed_ && !halted_) {
            char why[kTextLen];
            std::snprintf(why, sizeof why, "node %u fault: 0x%04X %s", n.id, code,
                          emcy_code_text(code));
            quick_stop_all(n.id, why);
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
        if (now - n.last_heartbeat_us > cfg_.heartbeat_timeout_us) {
            n.lost = true;
            n.nmt = NmtState::unknown;
            post(EventType::node_lost, n.id, 0, 0, "node %u lost: no heartbeat for %lld ms", n.id,
                 static_cast<long long>((now - n.last_heartbeat_us) / 1000));
            if (armed_ && !halted_) {
                char why[kTextLen];
                std::snprintf(why, sizeof why, "node %u lost (no heartbeat for %lld ms)", n.id,
                              static_cast<long long>((now - n.last_heartbeat_us) / 1000));
                quick_stop_all(n.id, why);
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
}

void Master::step_drive(NodeState &n)
{
    if (!n.have_state) return;
    if (n.drive != DriveState::operation_enabled) n.target_mdeg = n.position_mdeg;
    if (n.quick_stopped) {
        n.controlword = n.drive == DriveState::operation_enabled ||
                                n.drive == DriveState::quick_stop_active
                            ? cw::quick_stop
                            : cw::disable_voltage;
        return;
    }
    if (!n.want_enabled) {
        n.controlword = cw::disable_voltage;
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
    case DriveState::quick_stop_active: n.controlword = cw::disable_voltage; break;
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
        int64_t now = clock_.now_us();
        run_timers(now);
        if ((stop && *stop) || now >= deadline) return;
        int64_t wake = deadline;
        if (hb_producer_on_ && cfg_.host_heartbeat_ms > 0 && next_hb_us_ < wake) wake = next_hb_us_;
        if (cycling_ && next_sync_us_ < wake) wake = next_sync_us_;
        for (size_t i = 0; i < cfg_.count; i++) {
            const NodeState &n = nodes_[i];
            if (!n.present || n.lost || n.last_heartbeat_us == 0) continue;
            int64_t t = n.last_heartbeat_us + cfg_.heartbeat_timeout_us + 1;
            if (t < wake) wake = t;
        }
        int64_t timeout = wake - now;
        if (timeout < 0) timeout = 0;
        can_frame f{};
        BusStatus s = bus_.receive(f, timeout);
        if (s == BusStatus::ok) {
            dispatch(f, clock_.now_us());
            /* drain what is already waiting before looking at the clock again */
            while (!(stop && *stop) && bus_.receive(f, 0) == BusStatus::ok)
                dispatch(f, clock_.now_us());
        } else if (s != BusStatus::timeout) {
            /* a broken bus: do not spin; the timers will report lost nodes */
            stats_.tx_errors++;
            if (clock_.now_us() < wake && timeout > 1000) {
                (void)bus_.receive(f, 1000);
            }
        }
    }
}

void Master::pump(int64_t duration_us) { pump_core(clock_.now_us() + duration_us, nullptr); }
void Master::pump_until(int64_t deadline_us) { pump_core(deadline_us, nullptr); }

bool Master::sdo_wait(uint8_t node, can_frame &out, int64_t timeout_us)
{
    sdo_node_ = node;
    sdo_got_ = false;
    pump_core(clock_.now_us() + timeout_us, &sdo_got_);
    sdo_node_ = 0;
    if (!sdo_got_) return false;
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

bool Master::configure_pdos(uint8_t node, char *err, size_t cap)
{
    NodeState *n = find(node);
    if (!n) {
        std::snprintf(err, cap, "node %u is not one of the master's nodes", node);
        return false;
    }
    n->pdo_configured = false;
    for (unsigned dir = 0; dir < 2; dir++) {
        const bool tx = dir == 1;
        for (unsigned k = 0; k < 4; k++) {
            const PdoDef &d = tx ? kPdoSet.tpdo[k] : kPdoSet.rpdo[k];
            const uint16_t comm = static_cast<uint16_t>((tx ? 0x1800 : 0x1400) + k);
            const uint16_t map = static_cast<uint16_t>((tx ? 0x1A00 : 0x1600) + k);
            uint32_t cob = (tx ? kCobTpdo1 : kCobRpdo1) + 0x100u * k + node;
            if (tx) cob |= 0x40000000u;   /* no RTR */
            SdoResult r = sdo_.write_u32(node, comm, 1, cob | 0x80000000u);
            if (!sdo_check(r, node, comm, 1, false, err, cap)) return false;
            if (!d.enabled) continue;
            r = sdo_.write_u8(node, comm, 2, d.ttype);
            if (!sdo_check(r, node, comm, 2, false, err, cap)) return false;
            r = sdo_.write_u8(node, map, 0, 0);
            if (!sdo_check(r, node, map, 0, false, err, cap)) return false;
            for (uint8_t m = 0; m < d.count; m++) {
                const PdoEntry &e = d.e[m];
                r = sdo_.write_u32(node, map, static_cast<uint8_t>(m + 1),
                                   pdo_map_entry(e.index, e.sub, e.bits));
                if (!sdo_check(r, node, map, static_cast<uint8_t>(m + 1), false, err, cap))
                    return false;
            }
            r = sdo_.write_u8(node, map, 0, d.count);
            if (!sdo_check(r, node, map, 0, false, err, cap)) return false;
            r = sdo_.write_u32(node, comm, 1, cob);
            if (!sdo_check(r, node, comm, 1, false, err, cap)) return false;
        }
    }
    n->pdo_configured = true;
    return true;
}

/* ---- drives --------------------------------------------------------------------- */

void Master::set_target(size_t i, int32_t target_mdeg)
{
    if (i >= cfg_.count) return;
    NodeState &n = nodes_[i];
    if (halted_ || n.quick_stopped || n.drive != DriveState::operation_enabled) return;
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
    halted_ = true;
    std::snprintf(halt_reason_, sizeof halt_reason_, "%s", why);
    char list[64] = {};
    size_t len = 0;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.want_enabled = false;
        if (n.id == cause) continue;
        n.quick_stopped = true;
        n.target_mdeg = n.position_mdeg;
        step_drive(n);
        int w = std::snprintf(list + len, sizeof list - len, "%s%u", len ? " " : "", n.id);
        if (w > 0 && static_cast<size_t>(w) < sizeof list - len) len += static_cast<size_t>(w);
    }
    post(EventType::quick_stop, cause, 0, 0, "quick stop of nodes %s: %s", len ? list : "(none)",
         why);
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
        SdoResult r = sdo_.read_u32(n.id, 0x1000, 0, dt);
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

bool Master::check_node(NodeState &n, char *err, size_t cap)
{
    SdoResult r = sdo_.read_u32(n.id, 0x1000, 0, n.device_type);
    if (!sdo_check(r, n.id, 0x1000, 0, true, err, cap)) return false;
    if (n.device_type != cfg_.expected_device_type) {
        std::snprintf(err, cap,
                      "node %u refused: device type 0x1000 = 0x%08X, expected 0x%08X (CiA 402 "
                      "servo drive)",
                      n.id, static_cast<unsigned>(n.device_type),
                      static_cast<unsigned>(cfg_.expected_device_type));
        return false;
    }
    uint32_t *idv[4] = {&n.vendor_id, &n.product_code, &n.revision, &n.serial};
    for (uint8_t s = 1; s <= 4; s++) {
        r = sdo_.read_u32(n.id, 0x1018, s, *idv[s - 1]);
        if (!sdo_check(r, n.id, 0x1018, s, true, err, cap)) return false;
    }
    if (cfg_.check_identity) {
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

bool Master::configure_node(NodeState &n, char *err, size_t cap)
{
    SdoResult r;
    r = sdo_.write_u32(n.id, 0x1016, 1,
                       (static_cast<uint32_t>(kHostNodeId) << 16) | cfg_.node_watch_host_ms);
    if (!sdo_check(r, n.id, 0x1016, 1, false, err, cap)) return false;
    r = sdo_.write_u16(n.id, 0x1017, 0, cfg_.node_heartbeat_ms);
    if (!sdo_check(r, n.id, 0x1017, 0, false, err, cap)) return false;
    if (!configure_pdos(n.id, err, cap)) return false;
    r = sdo_.write_i8(n.id, 0x6060, 0, kModeCsp);
    if (!sdo_check(r, n.id, 0x6060, 0, false, err, cap)) return false;
    r = sdo_.read_i32(n.id, 0x607D, 1, n.limit_min_mdeg);
    if (!sdo_check(r, n.id, 0x607D, 1, true, err, cap)) return false;
    r = sdo_.read_i32(n.id, 0x607D, 2, n.limit_max_mdeg);
    if (!sdo_check(r, n.id, 0x607D, 2, true, err, cap)) return false;
    r = sdo_.read_u32(n.id, 0x6080, 0, n.max_speed_rpm);
    if (!sdo_check(r, n.id, 0x6080, 0, true, err, cap)) return false;
    n.limits_read = true;
    /* No jump on a (re)start: the target becomes the actual position before
     * anything can enable the drive. */
    int32_t actual = 0;
    r = sdo_.read_i32(n.id, 0x6064, 0, actual);
    if (!sdo_check(r, n.id, 0x6064, 0, true, err, cap)) return false;
    r = sdo_.write_i32(n.id, 0x607A, 0, actual);
    if (!sdo_check(r, n.id, 0x607A, 0, false, err, cap)) return false;
    n.position_mdeg = actual;
    n.target_mdeg = actual;
    n.controlword = cw::disable_voltage;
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
    bool ok = probe_nodes(why, sizeof why);
    for (size_t i = 0; ok && i < cfg_.count; i++) ok = check_node(nodes_[i], why, sizeof why);
    for (size_t i = 0; ok && i < cfg_.count; i++) {
        if (!nodes_[i].booted) (void)nmt(NmtCommand::enter_preop, nodes_[i].id);
        ok = configure_node(nodes_[i], why, sizeof why);
    }
    if (ok) {
        for (size_t i = 0; i < cfg_.count; i++) (void)nmt(NmtCommand::start, nodes_[i].id);
        start_cycle();
        /* The NMT state comes back with the next heartbeat; the TPDOs with the
         * first SYNCs. */
        const int64_t deadline = clock_.now_us() + cfg_.enable_timeout_us;
        for (;;) {
            bool all = true;
            for (size_t i = 0; i < cfg_.count; i++)
                if (nodes_[i].nmt != NmtState::operational) all = false;
            if (all || clock_.now_us() >= deadline) break;
            pump(cfg_.sync_period_us);
        }
        for (size_t i = 0; ok && i < cfg_.count; i++) {
            if (nodes_[i].nmt != NmtState::operational) {
                std::snprintf(why, sizeof why, "node %u did not report operational after NMT start",
                              nodes_[i].id);
                ok = false;
            }
        }
        if (ok) ok = enable_drives(cfg_.enable_timeout_us, why, sizeof why);
    }
    if (!ok) {
        for (size_t i = 0; i < cfg_.count; i++) nodes_[i].want_enabled = false;
        if (cycling_) {
            quick_stop_all(0, why);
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

}  // namespace jaco2::canopen
