/* master_pdo.cpp -- the master's PDO set (docs/host.md), its frame budget,
 * its configuration over SDO, TPDO decoding (with its plausibility checks)
 * and RPDO encoding. */
#include "master.h"

#include "canbits.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <vector>

namespace jaco2::canopen {

namespace {

/* A TPDO position farther from the last one taken than the node's speed cap
 * (0x6080, read at bring-up) covers in the time between, times this, plus
 * kReachSlackMdeg, is a corrupted frame: the factor covers the jitter of the
 * TPDO's timing (a position sampled early, one taken late), the slack a
 * drive at rest nudged by its controller or a push. */
constexpr int64_t kReachFactor = 2;
constexpr int64_t kReachSlackMdeg = 1000;
/* The time the reach covers at most (no overflow below). */
constexpr int64_t kReachMaxUs = 10000000;

uint32_t sign_extend(uint32_t raw, unsigned bits)
{
    if (bits >= 32) return raw;
    uint32_t m = 1u << (bits - 1);
    return (raw ^ m) - m;
}

}  // namespace

/* The master's maps: generated from firmware/od/jaco2_pdo.py (docs/protocol.md,
 * "PDO map the master configures"). Both directions synchronous. */
const PdoSet &master_pdo_set() { return od::kPdoMapDefault; }

const PdoSet &master_pdo_set(const MasterConfig &cfg)
{
    if (cfg.pdo_map) return *cfg.pdo_map;
    const PdoSet *best = &od::kPdoMapDefault;
    uint32_t best_rate = 0;
    /* on a CAN FD bus the FD maps first, then the classic ones (the default
     * first); on a classic bus the classic ones only */
    for (int pass = cfg.fd ? 0 : 1; pass < 2; pass++)
        for (const PdoSet *m : od::kPdoMaps) {
            if (m->fd != (pass == 0)) continue;
            const FrameBudget b = frame_budget(cfg, *m);
            if (b.load_percent <= kMaxLoadPercent) return *m;
            if (b.max_rate_hz > best_rate) {
                best = m;
                best_rate = b.max_rate_hz;
            }
        }
    return *best;
}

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

int64_t frame_wire_ns_fd(const MasterConfig &cfg, const canfd_frame &f)
{
    const uint32_t bps = cfg.bitrate_bps ? cfg.bitrate_bps : 1000000;
    const uint32_t dbps = cfg.data_bitrate_bps ? cfg.data_bitrate_bps : bps;
    canbits b{};
    if (canbits_frame(&f, 1, &b) != 0) {
        uint32_t nb = 0, db = 0;
        if (canbits_fd_worst_bits(64, &nb, &db) == 0) b.nominal_bits = nb, b.data_bits = db;
    }
    return static_cast<int64_t>(canbits_ns(b.nominal_bits, b.data_bits, bps, dbps));
}

namespace {
/* Every shared RPDO holds a slot for each of kMaxNodes nodes in one CAN FD frame. */
constexpr bool shared_rpdos_fit()
{
    for (const PdoSet *m : od::kPdoMaps)
        for (const PdoDef &d : m->rpdo)
            if (d.enabled && d.shared_cob && d.bytes * kMaxNodes > 64) return false;
    return true;
}
static_assert(shared_rpdos_fit(), "a shared RPDO of jaco2_pdo.py exceeds 64 bytes for kMaxNodes");
}  // namespace

uint8_t fd_frame_len(size_t n)
{
    static constexpr uint8_t kLens[] = {12, 16, 20, 24, 32, 48, 64};
    if (n <= 8) return static_cast<uint8_t>(n);
    for (uint8_t l : kLens)
        if (n <= l) return l;
    return 64;
}

size_t shared_rpdo_mapping(const PdoDef &d, size_t slot, size_t slots, uint32_t *out, size_t cap)
{
    size_t k = 0;
    auto put = [&](uint32_t v) {
        if (k < cap) out[k] = v;
        k++;
    };
    auto dummies = [&](size_t bytes) {
        for (; bytes >= 4; bytes -= 4) put(pdo_map_entry(0x0007, 0, 32));
        for (; bytes >= 2; bytes -= 2) put(pdo_map_entry(0x0006, 0, 16));
        if (bytes) put(pdo_map_entry(0x0005, 0, 8));
    };
    dummies(d.bytes * slot);
    for (size_t m = 0; m < d.count; m++) put(pdo_map_entry(d.e[m].index, d.e[m].sub, d.e[m].bits));
    dummies(slot + 1 < slots ? d.bytes * (slots - 1 - slot) : 0);
    return k;
}

namespace {

/* The worst-case length of one PDO of `bytes` in nominal bit times: a
 * classic frame (canbits_worst_bits()), or on a CAN FD bus an FD frame with
 * BRS of the FD length fd_len (canbits_fd_worst_bits(): the data phase's
 * bits count bitrate / data bitrate each). */
double pdo_worst_bits(const MasterConfig &cfg, uint8_t bytes, uint8_t fd_len)
{
    if (!cfg.fd) return canbits_worst_bits(bytes, 0);
    uint32_t nb = 0, db = 0;
    if (canbits_fd_worst_bits(fd_len, &nb, &db) != 0) return canbits_worst_bits(bytes, 0);
    const double bps = cfg.bitrate_bps ? cfg.bitrate_bps : 1000000.0;
    const double dbps = cfg.data_bitrate_bps ? cfg.data_bitrate_bps : bps;
    return nb + db * bps / dbps;
}

/* The SYNC's exact bits, averaged over its counter's run when it has one. */
double sync_bits(const PdoSet &map)
{
    if (map.sync_overflow == 0) return frame_wire_bits(sync_frame());
    double sum = 0;
    for (unsigned c = 1; c <= map.sync_overflow; c++)
        sum += frame_wire_bits(sync_frame(static_cast<uint8_t>(c)));
    return sum / map.sync_overflow;
}

/* The PDOs and SYNC of the heaviest cycle: the PDOs of transmission type n
 * at their nodes' phases (at every n-th SYNC from the first when the map has
 * no SYNC counter), over the counter's run (or the types' common period). */
double heaviest_cycle_bits(const MasterConfig &cfg, const PdoSet &map, size_t count)
{
    size_t run = map.sync_overflow;
    if (run == 0) {
        run = 1;
        for (unsigned dir = 0; dir < 2; dir++)
            for (const PdoDef &d : dir ? map.tpdo : map.rpdo)
                if (d.enabled && d.ttype >= 1 && d.ttype <= 240) run = std::lcm(run, size_t{d.ttype});
    }
    double worst = 0;
    for (size_t slot = 0; slot < run; slot++) {
        double bits = map.sync_overflow
                          ? frame_wire_bits(sync_frame(static_cast<uint8_t>(slot + 1)))
                          : frame_wire_bits(sync_frame());
        for (unsigned dir = 0; dir < 2; dir++)
            for (const PdoDef &d : dir ? map.tpdo : map.rpdo) {
                if (!d.enabled || d.ttype < 1 || d.ttype > 240) continue;
                if (d.shared_cob) {
                    const size_t all = d.bytes * (count ? count : 1);
                    if (slot % d.ttype == 0)
                        bits += pdo_worst_bits(cfg, static_cast<uint8_t>(all), fd_frame_len(all));
                    continue;
                }
                for (size_t i = 0; i < count; i++) {
                    const uint8_t id = cfg.ids[i];
                    const size_t ph = map.sync_overflow && id < d.phase.size() ? d.phase[id] : 0;
                    if (slot % d.ttype == ph % d.ttype) bits += pdo_worst_bits(cfg, d.bytes, d.fd_len);
                }
            }
        worst = std::max(worst, bits);
    }
    return worst;
}

}  // namespace

FrameBudget frame_budget(const MasterConfig &cfg) { return frame_budget(cfg, master_pdo_set(cfg)); }

FrameBudget frame_budget(const MasterConfig &cfg, const PdoSet &map)
{
    FrameBudget b;
    b.map = &map;
    const size_t count = cfg.count < kMaxNodes ? cfg.count : kMaxNodes;
    /* per cycle, independent of the rate: PDOs (averaged over their
     * transmission types) and the SYNC */
    double pdo = 0, shared = 0;   /* a node's PDOs; the shared RPDOs, one frame each */
    for (unsigned dir = 0; dir < 2; dir++)
        for (const PdoDef &d : dir ? map.tpdo : map.rpdo) {
            if (!d.enabled || d.ttype < 1 || d.ttype > 240) continue;
            if (d.shared_cob) {
                const size_t all = d.bytes * (count ? count : 1);
                shared += pdo_worst_bits(cfg, static_cast<uint8_t>(all), fd_frame_len(all)) /
                          d.ttype;
            } else {
                pdo += pdo_worst_bits(cfg, d.bytes, d.fd_len) / d.ttype;
            }
        }
    const double fixed = static_cast<double>(count) * pdo + shared + sync_bits(map);
    b.heaviest_cycle_bits = heaviest_cycle_bits(cfg, map, count);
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
    if (err == nullptr || cap == 0) return false;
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

bool frame_budget_ok_either(const MasterConfig &cfg, char *err, size_t cap)
{
    MasterConfig fd = cfg;
    fd.fd = true;
    MasterConfig fast = fd;
    fast.data_bitrate_bps = std::max(cfg.data_bitrate_bps, kFdFastDataBitrate);
    if (frame_budget_ok(cfg, err, cap) || frame_budget_ok(fd, nullptr, 0) ||
        frame_budget_ok(fast, nullptr, 0))
        return true;
    for (const MasterConfig *c : {&fd, &fast}) {
        if (c == &fast && fast.data_bitrate_bps == fd.data_bitrate_bps) break;
        const FrameBudget b = frame_budget(*c);
        const size_t n = std::strlen(err);
        std::snprintf(err + n, cap - n,
                      c == &fd ? "; on a CAN FD bus (%u Mbit/s data phase) %.1f %%, at most %u Hz"
                               : "; with its data phase at %u Mbit/s %.1f %%, at most %u Hz",
                      c->data_bitrate_bps / 1000000, b.load_percent, b.max_rate_hz);
    }
    return false;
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

/* Plausibility, before anything is stored: a statusword that changes the
 * drive's state is believed when the next TPDO agrees, and a position farther
 * from the last one than the node can move in the time between is dropped (a
 * frame corrupted on the wire, which the CRC missed, must not stop the arm nor
 * set a target). A real change costs one TPDO period. */
bool Master::tpdo_plausible(NodeState &n, const PdoDef &d, const uint8_t *data, int64_t now)
{
    if (!n.have_state) return true;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        const uint32_t raw = sign_extend(get_le(&data[e.offset], e.bits / 8u), e.bits);
        if (e.index == 0x6041) {
            const DriveState seen = drive_state(static_cast<uint16_t>(raw));
            if (seen != n.drive && (!n.tpdo_pending || n.pending_drive != seen)) {
                n.tpdo_pending = true;
                n.pending_drive = seen;
                stats_.tpdo_unconfirmed++;
                return false;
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
                return false;
            }
        }
    }
    return true;
}

void Master::on_tpdo(NodeState &n, unsigned num, const uint8_t *data, uint8_t len, int64_t now)
{
    if (!n.pdo_configured) {
        stats_.pdo_unconfigured++;
        return;
    }
    const PdoDef &d = pdo_->tpdo[num - 1];
    if (!d.enabled) {
        stats_.pdo_unconfigured++;
        return;
    }
    if (len < d.bytes) {
        stats_.pdo_short++;
        return;
    }
    if (!tpdo_plausible(n, d, data, now)) return;
    bool has_sw = false;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        store(n, e.index, e.sub, sign_extend(get_le(&data[e.offset], e.bits / 8u), e.bits));
        if (e.index == 0x6041) has_sw = true;
        if (e.index == 0x6064) n.last_position_us = now;
    }
    n.tpdo_count++;
    n.last_tpdo_us = now;
    if (has_sw) {
        n.have_state = true;
        n.tpdo_pending = false;
        const DriveState before = n.drive;
        n.drive = drive_state(n.statusword);
        if (n.drive != before) on_drive_change(n, before, now);
    }
    note_cycle_tpdo(static_cast<size_t>(&n - nodes_.data()), num, now);
}

/* TPDO num of node index i is in: when every node expected to answer the
 * SYNC (present, not lost, operational, its PDOs configured) has sent each
 * TPDO of transmission type 1 since it, the cycle's data is complete. (A TPDO
 * that answers the SYNC before, come after the next one, counts for the new
 * cycle: the data then is one period old, as it would be without this.) */
void Master::note_cycle_tpdo(size_t i, unsigned num, int64_t now)
{
    if (!cycle_open_ || i >= cfg_.count) return;
    cycle_seen_[i] = static_cast<uint8_t>(cycle_seen_[i] | (1u << (num - 1)));
    if ((cycle_seen_[i] & cycle_want_) != cycle_want_) return;
    for (size_t k = 0; k < cfg_.count; k++) {
        const NodeState &o = nodes_[k];
        const bool expected =
            o.present && !o.lost && o.nmt == NmtState::operational && o.pdo_configured;
        if (expected && (cycle_seen_[k] & cycle_want_) != cycle_want_) return;
    }
    cycle_open_ = false;
    stats_.cycles_complete++;
    cycle_latency_.add(now - cycle_sync_us_);
    if (hook_) hook_->on_cycle_data(*this, now);
    send_cycle_rpdos(now);
}

/* A drive's state changed (its statusword, believed): report it, and react
 * to a drive that stopped on its own or faulted. */
void Master::on_drive_change(NodeState &n, DriveState before, int64_t now)
{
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

bool Master::encode_rpdo(size_t i, unsigned num, can_frame &f) const
{
    if (num < 1 || num > 4 || i >= cfg_.count) return false;
    const PdoDef &d = pdo_->rpdo[num - 1];
    if (!d.enabled || d.shared_cob) return false;
    const NodeState &n = nodes_[i];
    f = can_frame{};
    f.can_id = kCobRpdo1 + 0x100u * (num - 1) + n.id;
    for (size_t k = 0; k < d.count; k++) {
        const PdoEntry &e = d.e[k];
        uint32_t v = 0;
        if (e.index == 0x6040) v = n.controlword;
        else if (e.index == 0x607A) v = static_cast<uint32_t>(n.target_mdeg);
        put_le(&f.data[e.offset], v, e.bits / 8u);
    }
    f.can_dlc = d.bytes;
    return true;
}

bool Master::encode_shared_rpdo(unsigned num, canfd_frame &f) const
{
    if (num < 1 || num > 4) return false;
    const PdoDef &d = pdo_->rpdo[num - 1];
    if (!d.enabled || !d.shared_cob || d.bytes * cfg_.count > sizeof f.data) return false;
    f = canfd_frame{};
    f.can_id = d.shared_cob;
    bool taken = false;
    for (size_t i = 0; i < cfg_.count; i++) {
        const NodeState &n = nodes_[i];
        const bool listens = !n.lost && n.nmt == NmtState::operational && n.pdo_configured;
        const bool commanded = listens && n.have_state;
        taken = taken || listens;
        for (size_t k = 0; k < d.count; k++) {
            const PdoEntry &e = d.e[k];
            uint32_t v = 0;
            if (e.index == 0x6040) v = commanded ? n.controlword : cw::quick_stop;
            else if (e.index == 0x607A)
                v = static_cast<uint32_t>(commanded ? n.target_mdeg : n.position_mdeg);
            put_le(&f.data[d.bytes * i + e.offset], v, e.bits / 8u);
        }
    }
    f.len = fd_frame_len(d.bytes * cfg_.count);
    return taken;
}

size_t Master::pdo_config_ops(uint8_t node, SdoOp *out, size_t cap, const PdoSet &set,
                              size_t slot, size_t slots)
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
    /* the SYNC's counter off while the TPDOs' start values change (a node
     * refuses a counter below a start value it holds, and a start value past
     * the counter), on again once they are written */
    add(0x1019, 0, 1, 0);
    for (unsigned dir = 0; dir < 2; dir++) {
        const bool tx = dir == 1;
        for (unsigned p = 0; p < 4; p++) {
            const PdoDef &d = tx ? set.tpdo[p] : set.rpdo[p];
            const uint16_t comm = static_cast<uint16_t>((tx ? 0x1800 : 0x1400) + p);
            const uint16_t map = static_cast<uint16_t>((tx ? 0x1A00 : 0x1600) + p);
            uint32_t cob = (tx ? kCobTpdo1 : kCobRpdo1) + 0x100u * p + node;
            if (tx) cob |= 0x40000000u;   /* no RTR */
            if (!tx && d.enabled && d.shared_cob) cob = d.shared_cob;
            add(comm, 1, 4, cob | 0x80000000u);   /* disabled while changed */
            if (!d.enabled) continue;
            add(comm, 2, 1, d.ttype);
            if (tx) {
                /* first sent at the SYNC whose counter is its phase + 1 (0: no counter) */
                const uint8_t ph = node < d.phase.size() ? d.phase[node] : 0;
                add(comm, 6, 1, set.sync_overflow ? ph + 1u : 0u);
            }
            add(map, 0, 1, 0);
            std::array<uint32_t, od::kPdoMaxEntries> ents{};
            size_t n = d.count, writes = d.count;
            if (d.shared_cob) {
                n = shared_rpdo_mapping(d, slot, slots, ents.data(), ents.size());
                for (size_t s = 0; s < slots; s++)
                    writes = std::max(writes, shared_rpdo_mapping(d, s, slots, nullptr, 0));
            } else {
                for (size_t m = 0; m < d.count; m++)
                    ents[m] = pdo_map_entry(d.e[m].index, d.e[m].sub, d.e[m].bits);
            }
            n = std::min(n, ents.size());
            writes = std::min(writes, ents.size());
            for (size_t m = 0; m < writes; m++)
                add(map, static_cast<uint8_t>(m + 1), 4, m < n ? ents[m] : 0);
            add(map, 0, 1, static_cast<uint32_t>(n));
            add(comm, 1, 4, cob);
        }
    }
    /* the counter the TPDOs' start values count on (0: none) */
    if (set.sync_overflow) add(0x1019, 0, 1, set.sync_overflow);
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
    const size_t slot = static_cast<size_t>(n - nodes_.data());
    std::vector<SdoOp> ops(pdo_config_ops(node, nullptr, 0, *pdo_, slot, cfg_.count));
    const size_t count = pdo_config_ops(node, ops.data(), ops.size(), *pdo_, slot, cfg_.count);
    for (size_t k = 0; k < count; k++) {
        uint8_t b[4];
        put_le(b, ops[k].value, ops[k].size);
        SdoResult r = sdo_.download(node, ops[k].index, ops[k].sub, b, ops[k].size);
        if (!sdo_check(r, node, ops[k].index, ops[k].sub, false, err, cap)) return false;
    }
    n->pdo_configured = true;
    return true;
}

}  // namespace jaco2::canopen
