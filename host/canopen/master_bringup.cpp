/* master_bringup.cpp -- bring-up and recovery of the arm (docs/host.md,
 * "Bring-up"), and the SDO transfers they use: one node at a time, or one
 * request to every node at once (sdo_parallel). */
#include "master.h"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace jaco2::canopen {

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

bool Master::sdo_check(const SdoResult &r, uint8_t node, uint16_t index, uint8_t sub, bool upload,
                       char *err, size_t cap)
{
    if (r.ok()) return true;
    sdo_result_text(r, node, index, sub, upload, err, cap);
    return false;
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
    std::array<std::vector<SdoOp>, kMaxNodes> list{};
    size_t count = 0;
    for (size_t i = 0; i < cfg_.count; i++) {
        NodeState &n = nodes_[i];
        n.pdo_configured = false;
        std::vector<SdoOp> &l = list[i];
        l.push_back(SdoOp{0x1016, 1, false, 4,
                          (static_cast<uint32_t>(kHostNodeId) << 16) | cfg_.node_watch_host_ms});
        l.push_back(SdoOp{0x1017, 0, false, 2, cfg_.node_heartbeat_ms});
        /* command timeout: no new command for this long = controlled stop, hold */
        l.push_back(SdoOp{0x2040, 0, false, 2, master_cmd_timeout_ms(cfg_)});
        const size_t k = l.size();
        l.resize(k + pdo_config_ops(n.id, nullptr, 0, *pdo_, i, cfg_.count));
        pdo_config_ops(n.id, l.data() + k, l.size() - k, *pdo_, i, cfg_.count);
        l.push_back(SdoOp{0x6060, 0, false, 1, static_cast<uint8_t>(kModeCsp)});
        if (i > 0 && l.size() != count) {
            std::snprintf(err, cap, "PDO map: node %u needs %zu SDO writes, node %u %zu (the "
                          "master writes them in lockstep, so the lists must be as long)",
                          n.id, l.size(), nodes_[0].id, count);
            return false;
        }
        count = l.size();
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
    post(EventType::bringup_ok, 0, 0, 0,
         "bring-up done: %zu nodes operation enabled in CSP (PDO map %s)", cfg_.count,
         pdo_->name);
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
