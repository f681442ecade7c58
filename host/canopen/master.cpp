/* master.cpp -- the CANopen master of the JACO2 arm: construction, NMT
 * commands, events, the dispatch of received frames and the pump that reads
 * the bus and runs the timers. The rest of the class, by concern:
 *   master_pdo.cpp          the PDO set, its frame budget, its configuration
 *                           over SDO, TPDO decoding and RPDO encoding
 *   master_supervision.cpp  heartbeats, EMCY, a second master, drives that
 *                           stop on their own, the master's own stalls
 *   master_cycle.cpp        the timers, the SYNC cycle, the drives' state
 *                           machine, targets, hold and quick stop
 *   master_bringup.cpp      bring-up and recovery, and their SDO transfers */
#include "master.h"

#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstring>
#include <cstdio>
#include <thread>

namespace jaco2::canopen {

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

uint16_t master_cmd_timeout_ms(const MasterConfig &cfg)
{
    if (cfg.cmd_timeout_ms >= 0) return static_cast<uint16_t>(std::min(cfg.cmd_timeout_ms, 60000));
    const int64_t five = 5 * cfg.sync_period_us / 1000;
    return static_cast<uint16_t>(std::clamp<int64_t>(five, 50, 60000));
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
    : bus_(bus), clock_(clock), cfg_(cfg), pdo_(&master_pdo_set(cfg)),
      sdo_(*this, cfg.sdo_timeout_us)
{
    if (cfg_.count > kMaxNodes) cfg_.count = kMaxNodes;
    for (size_t i = 0; i < cfg_.count; i++) {
        nodes_[i].id = cfg_.ids[i];
        nodes_[i].kind = node_kind(cfg_.ids[i]);
    }
    /* the TPDOs of the map sent at every SYNC (the cycle's data) */
    for (unsigned num = 1; num <= 4; num++)
        if (pdo_->tpdo[num - 1].enabled && pdo_->tpdo[num - 1].ttype == 1)
            cycle_want_ = static_cast<uint8_t>(cycle_want_ | (1u << (num - 1)));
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
        const uint32_t bits = frame_wire_bits(f); /* once a frame: its bits cost a pass */
        stats_.bits_tx += bits;
        note_wire(bits, clock_.now_us());
    } else {
        stats_.tx_errors++;
    }
    return s;
}

BusStatus Master::send_pdo(const can_frame &f)
{
    if (!cfg_.fd) return send(f);
    canfd_frame ff{};
    ff.can_id = f.can_id;
    ff.len = f.can_dlc;
    std::memcpy(ff.data, f.data, f.can_dlc <= 8 ? f.can_dlc : 8);
    return send_pdo_fd(ff);
}

BusStatus Master::send_pdo_fd(canfd_frame ff)
{
    ff.flags = CANFD_BRS;
    BusStatus s = bus_.send_fd(ff);
    if (s == BusStatus::ok) {
        stats_.frames_tx++;
        const int64_t d = frame_wire_ns_fd(cfg_, ff);
        stats_.bits_tx += static_cast<uint64_t>(d * (cfg_.bitrate_bps ? cfg_.bitrate_bps : 1000000) /
                                                1000000000);
        note_wire_ns(d, clock_.now_us());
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
        const uint32_t bits = frame_wire_bits(f);
        stats_.bits_rx += bits;
        note_wire(bits, now);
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
        on_tpdo(*n, (fn - kCobTpdo1) / 0x100 + 1, f.data, f.can_dlc, now);
        return;
    }
    stats_.unknown_frames++;
}

void Master::dispatch_fd(const canfd_frame &f, int64_t now)
{
    stats_.frames_rx++;
    const int64_t d = frame_wire_ns_fd(cfg_, f);
    stats_.bits_rx += static_cast<uint64_t>(d * (cfg_.bitrate_bps ? cfg_.bitrate_bps : 1000000) /
                                            1000000000);
    note_wire_ns(d, now);
    const uint32_t id = f.can_id & CAN_SFF_MASK;
    const uint32_t fn = id & 0x780;
    NodeState *n = (f.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) == 0 && (id & 0x7F) != 0
                       ? find(static_cast<uint8_t>(id & 0x7F))
                       : nullptr;
    if (n && fn >= kCobTpdo1 && fn <= kCobTpdo1 + 0x300 && ((fn - kCobTpdo1) % 0x100) == 0) {
        on_tpdo(*n, (fn - kCobTpdo1) / 0x100 + 1, f.data, f.len, now);
        return;
    }
    stats_.unknown_frames++;   /* SDO, NMT, heartbeat, EMCY are classic frames */
}

void Master::take(const canfd_frame &f, bool is_fd, int64_t now)
{
    if (is_fd) {
        dispatch_fd(f, now);
        return;
    }
    can_frame c{};
    std::memcpy(&c, &f, sizeof c);
    dispatch(c, now);
}

/* ---- pumping -------------------------------------------------------------------- */

void Master::pump_core(int64_t deadline, const bool *stop)
{
    for (;;) {
        /* Every frame already waiting is read before the timers run: a master
         * that was late must not judge the nodes on stale silence. */
        canfd_frame f{};
        bool is_fd = false;
        while (!(stop && *stop) && bus_.receive_any(f, is_fd, 0) == BusStatus::ok)
            take(f, is_fd, clock_.now_us());
        int64_t now = clock_.now_us();
        check_stall(now);
        run_timers(now);
        due_us_ = next_due();
        if ((stop && *stop) || now >= deadline) return;
        const int64_t wake = std::min(deadline, due_us_);
        int64_t timeout = wake - now;
        if (timeout < 0) timeout = 0;
        BusStatus s = bus_.receive_any(f, is_fd, timeout);
        if (s == BusStatus::ok) {
            take(f, is_fd, clock_.now_us());
        } else if (s != BusStatus::timeout) {
            /* a broken bus: do not spin; the timers will report lost nodes */
            stats_.rx_errors++;
            std::this_thread::sleep_for(std::chrono::microseconds(timeout < 1000 ? timeout : 1000));
        }
    }
}

void Master::pump(int64_t duration_us) { pump_core(clock_.now_us() + duration_us, nullptr); }
void Master::pump_until(int64_t deadline_us) { pump_core(deadline_us, nullptr); }

}  // namespace jaco2::canopen
