/* test_master_pdo.cpp -- PDO configuration over SDO (the exact writes, in
 * order), RPDO encoding and TPDO decoding per the master's own mapping. */
#include "rig.h"
#include "unit.h"

#include "canopen/protocol.h"

#include <cstring>
#include <string>
#include <vector>

using namespace jaco2::canopen;
using fake::Rig;
using fake::SdoWrite;

namespace {

struct W {
    uint16_t index;
    uint8_t sub;
    uint32_t value;
};

/* The sequence docs/host.md promises for node n, built here from the
 * generated map (build/gen/jaco2_pdo_map.hpp, from firmware/od/jaco2_pdo.py),
 * not from the master's code. */
std::vector<W> expected_writes(uint8_t n, const jaco2::od::PdoMap &m)
{
    std::vector<W> w;
    w.push_back({0x1019, 0, 0});   /* the SYNC's counter off while the start values change */
    for (unsigned dir = 0; dir < 2; dir++) {
        const bool tx = dir == 1;
        for (unsigned p = 0; p < 4; p++) {
            const jaco2::od::PdoMapDef &d = tx ? m.tpdo[p] : m.rpdo[p];
            const auto comm = static_cast<uint16_t>((tx ? 0x1800 : 0x1400) + p);
            const auto map = static_cast<uint16_t>((tx ? 0x1A00 : 0x1600) + p);
            const uint32_t cob = (tx ? 0x40000180u : 0x200u) + 0x100u * p + n;
            w.push_back({comm, 1, cob | 0x80000000u});
            if (!d.enabled) continue;
            w.push_back({comm, 2, d.ttype});
            if (tx) w.push_back({comm, 6, m.sync_overflow ? d.phase[n] + 1u : 0u});
            w.push_back({map, 0, 0});
            for (uint8_t k = 0; k < d.count; k++)
                w.push_back({map, static_cast<uint8_t>(k + 1),
                             static_cast<uint32_t>(d.e[k].index) << 16 |
                                 static_cast<uint32_t>(d.e[k].sub) << 8 | d.e[k].bits});
            w.push_back({map, 0, d.count});
            w.push_back({comm, 1, cob});
        }
    }
    if (m.sync_overflow) w.push_back({0x1019, 0, m.sync_overflow});   /* and on, last */
    return w;
}

}  // namespace

START_TEST(configuration_writes_in_order)
{
    Rig r({5});
    char err[256] = {};
    ck_assert_msg(r.m().configure_pdos(5, err, sizeof err), "%s", err);
    const auto want = expected_writes(5, jaco2::od::kPdoMapDefault);
    /* the master's map is the generated one, and the generated one is the
     * source's (tests/od/check_generated.sh): TPDO1 carries 0x6064 at byte 3 */
    ck_assert_ptr_eq(&master_pdo_set(), &jaco2::od::kPdoMapDefault);
    ck_assert_uint_eq(jaco2::od::kPdoMapDefault.tpdo[0].e[2].index, 0x6064);
    ck_assert_uint_eq(jaco2::od::kPdoMapDefault.tpdo[0].e[2].offset, 3);
    const auto &got = r.node(5).writes;
    ck_assert_uint_eq(got.size(), want.size());
    for (size_t i = 0; i < want.size(); i++) {
        ck_assert_msg(got[i].index == want[i].index && got[i].sub == want[i].sub &&
                          got[i].value == want[i].value,
                      "write %zu: got 0x%04X:%02X = 0x%08X, want 0x%04X:%02X = 0x%08X", i,
                      got[i].index, got[i].sub, got[i].value, want[i].index, want[i].sub,
                      want[i].value);
    }
    ck_assert(r.m().find(5)->pdo_configured);
}
END_TEST

START_TEST(configuration_failure_names_the_object)
{
    Rig r({4});
    /* the node lacks mapping sub-index 3 of TPDO1 */
    r.node(4).obj(0x1A00, 3)->writable = false;
    char err[256] = {};
    ck_assert(!r.m().configure_pdos(4, err, sizeof err));
    ck_assert_str_eq(err, "node 4 0x1A00:03 download: aborted by the node: 0x06010002 "
                          "Attempt to write a read only object");
    ck_assert(!r.m().find(4)->pdo_configured);
    ck_assert(!r.m().configure_pdos(42, err, sizeof err));
    ck_assert_str_eq(err, "node 42 is not one of the master's nodes");
}
END_TEST

START_TEST(tpdos_are_decoded_per_the_mapping)
{
    Rig r({1});
    char err[256] = {};
    r.m().pump(10000);
    ck_assert(r.m().configure_pdos(1, err, sizeof err));
    fake::FakeNode &n = r.node(1);
    n.position_mdeg = -123456;
    n.set(0x606C, 0, static_cast<uint32_t>(-7000));
    n.set(0x6078, 0, static_cast<uint32_t>(-250) & 0xFFFF);
    n.set(0x6077, 0, 42);
    n.set(0x2010, 0, static_cast<uint32_t>(-55) & 0xFFFF);
    n.set(0x2011, 0, 800);
    n.set(0x2020, 3, static_cast<uint32_t>(-9810) & 0xFFFF);
    n.set(0x1001, 0, 0x08);
    n.drive = DriveState::switched_on;
    r.m().nmt(NmtCommand::start, 1);
    /* the fake node recomputes velocity from motion at each SYNC: keep still */
    r.m().start_cycle();
    r.m().pump(100000);   /* 10 SYNCs: TPDO3/4 once */
    const NodeState *s = r.m().find(1);
    ck_assert(s->have_state);
    ck_assert_int_eq(s->position_mdeg, -123456);
    /* the master does not want this drive enabled: disable voltage took it
     * from switched on to switch on disabled, and the TPDO said so */
    ck_assert_int_eq(s->statusword & 0x4F, 0x40);
    ck_assert(s->drive == DriveState::switch_on_disabled);
    ck_assert_int_eq(s->mode_display, 8);
    ck_assert_int_eq(s->current_permille, -250);
    ck_assert_int_eq(s->torque_permille, 42);
    ck_assert_int_eq(s->temperature_dC, -55);
    ck_assert_uint_eq(s->derated_cap_permille, 800);
    ck_assert_int_eq(s->accel_mm_s2[0], 10);
    ck_assert_int_eq(s->accel_mm_s2[1], -20);
    ck_assert_int_eq(s->accel_mm_s2[2], -9810);
    ck_assert_uint_eq(s->error_register, 0x08);
    /* TPDO1+2 every SYNC, 3+4 every 10th */
    ck_assert_uint_ge(s->tpdo_count, 2 * 9 + 2);
    ck_assert_uint_eq(r.m().stats().pdo_short, 0);
}
END_TEST

/* Nine nodes at 400 Hz: the master picks the fast map (its budget, and the
 * standard map's overrun, are test_master_safety's), writes exactly it, sends
 * RPDO1 at every 2nd SYNC, and decodes the TPDOs that come at every 4th and
 * 40th SYNC by the generated offsets; between two, a field keeps its value. */
START_TEST(fast_map_at_400_hz)
{
    MasterConfig cfg;
    cfg.sync_period_us = 2500;
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, true, cfg);
    const jaco2::od::PdoMap &fast = jaco2::od::kPdoMap_fast;
    ck_assert_ptr_eq(&r.m().pdo_map(), &fast);
    char err[256] = {};
    r.m().pump(10000);
    for (uint8_t id = 1; id <= 9; id++) ck_assert_msg(r.m().configure_pdos(id, err, sizeof err), "%s", err);
    const auto want = expected_writes(5, fast);
    const auto &got = r.node(5).writes;
    ck_assert_uint_eq(got.size(), want.size());
    for (size_t i = 0; i < want.size(); i++)
        ck_assert_msg(got[i].index == want[i].index && got[i].sub == want[i].sub &&
                          got[i].value == want[i].value,
                      "write %zu: got 0x%04X:%02X = 0x%08X", i, got[i].index, got[i].sub,
                      got[i].value);
    fake::FakeNode &n = r.node(5);
    n.position_mdeg = 4321;
    n.set(0x6078, 0, 77);
    n.set(0x6077, 0, static_cast<uint32_t>(-31) & 0xFFFF);
    n.set(0x2010, 0, 456);
    n.set(0x2020, 2, static_cast<uint32_t>(-1234) & 0xFFFF);
    n.set(0x603F, 0, 0x8611);
    r.m().nmt(NmtCommand::start, 0);
    r.m().start_cycle();
    r.m().pump(100000);   /* 40 SYNCs: TPDO3/4 once */
    const NodeState *s = r.m().find(5);
    ck_assert(s->have_state);
    ck_assert_int_eq(s->position_mdeg, 4321);
    ck_assert_int_eq(s->current_permille, 77);
    ck_assert_int_eq(s->torque_permille, -31);
    ck_assert_int_eq(s->temperature_dC, 456);
    ck_assert_int_eq(s->accel_mm_s2[1], -1234);
    ck_assert_uint_eq(s->error_code, 0x8611);
    ck_assert_int_eq(s->mode_display, 8);
    /* a lower-rate field keeps its value between its TPDOs, which come at
     * the node's phase of the SYNC counter's run (1..40, 0x1019 = 40): node
     * 5's TPDO3 (temperature) at the SYNC whose counter is its phase + 1.
     * The first 40 SYNCs were one run; the next starts at counter 1. */
    ck_assert_uint_eq(fast.sync_overflow, 40);
    const unsigned ph = fast.tpdo[2].phase[5];
    ck_assert_uint_ge(ph, 2);   /* spread: not every node's at the first SYNC */
    ck_assert_uint_le(ph, 30);
    n.set(0x2010, 0, 999);
    r.bus.clear_log();
    r.m().pump(2500 * (ph - 1));
    ck_assert_int_eq(s->temperature_dC, 456);
    r.m().pump(2500 * 3);
    ck_assert_int_eq(s->temperature_dC, 999);
    /* RPDO1 of node 5 at every 2nd SYNC */
    size_t syncs = 0, rpdos = 0;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        if (r.bus.sent(i).can_id == 0x080) syncs++;
        if (r.bus.sent(i).can_id == 0x205) rpdos++;
    }
    ck_assert_uint_ge(syncs, ph + 1);
    ck_assert_msg(rpdos * 2 >= syncs - 1 && rpdos * 2 <= syncs + 1, "%zu RPDOs, %zu SYNCs", rpdos,
                  syncs);
    ck_assert_uint_eq(r.m().stats().pdo_short, 0);
}
END_TEST

/* A CAN FD bus: the master takes the fd map (a classic bus never does),
 * counts its budget with FD frames, writes the map, sends RPDO1 at every
 * SYNC as an FD frame and takes the one FD TPDO of each node with every field
 * at every SYNC. */
START_TEST(fd_map_on_an_fd_bus)
{
    MasterConfig cfg;
    cfg.sync_period_us = 2000;   /* 500 Hz */
    const jaco2::od::PdoMap &fdm = jaco2::od::kPdoMap_fd;
    ck_assert(fdm.fd);
    ck_assert_ptr_ne(&master_pdo_set(cfg), &fdm);   /* classic bus: never */
    cfg.fd = true;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &fdm);
    const FrameBudget b = frame_budget(cfg);
    /* per node: TPDO1 32 bytes worst 33 + 359/5 bit times, RPDO1 6 bytes 33 + 94/5 */
    ck_assert_msg(b.bits_per_cycle > 9 * (33 + 359 / 5.0 + 33 + 94 / 5.0) &&
                      b.bits_per_cycle < 9 * (33 + 359 / 5.0 + 33 + 94 / 5.0) + 100,
                  "%.1f bits per cycle", b.bits_per_cycle);
    ck_assert_double_le(b.load_percent, kMaxLoadPercent);
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, true, cfg);
    r.bus.set_fd(true);
    ck_assert_ptr_eq(&r.m().pdo_map(), &fdm);
    char err[256] = {};
    r.m().pump(10000);
    for (uint8_t id = 1; id <= 9; id++) ck_assert_msg(r.m().configure_pdos(id, err, sizeof err), "%s", err);
    const auto want = expected_writes(5, fdm);
    const auto &got = r.node(5).writes;
    ck_assert_uint_eq(got.size(), want.size());
    for (size_t i = 0; i < want.size(); i++)
        ck_assert(got[i].index == want[i].index && got[i].sub == want[i].sub &&
                  got[i].value == want[i].value);
    fake::FakeNode &n = r.node(5);
    n.position_mdeg = -4321;
    n.set(0x6078, 0, 77);
    n.set(0x2010, 0, 456);
    n.set(0x2011, 0, 800);
    n.set(0x2020, 3, static_cast<uint32_t>(-1234) & 0xFFFF);
    n.set(0x603F, 0, 0x8611);
    r.m().nmt(NmtCommand::start, 0);
    r.m().start_cycle();
    r.m().pump(200000);   /* 100 SYNCs, heartbeats in operational */
    const NodeState *s = r.m().find(5);
    ck_assert(s->have_state);
    ck_assert_int_eq(s->position_mdeg, -4321);
    ck_assert_int_eq(s->current_permille, 77);
    ck_assert_int_eq(s->temperature_dC, 456);
    ck_assert_uint_eq(s->derated_cap_permille, 800);
    ck_assert_int_eq(s->accel_mm_s2[2], -1234);
    ck_assert_uint_eq(s->error_code, 0x8611);
    ck_assert_int_eq(s->mode_display, 8);
    /* every field every SYNC: a change is in at the next one */
    n.set(0x2010, 0, 999);
    const uint32_t before = s->tpdo_count;
    r.bus.clear_log();
    const size_t fd_before = r.bus.sent_fd_total();
    r.m().pump(10000);   /* 5 SYNCs */
    ck_assert_int_eq(s->temperature_dC, 999);
    ck_assert_uint_ge(s->tpdo_count - before, 4);
    ck_assert_uint_ge(n.tpdo_fd_sent, 10);
    size_t syncs = 0, rpdos = 0;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        if (r.bus.sent(i).can_id == 0x080) syncs++;
        if (r.bus.sent(i).can_id == 0x205) rpdos++;
    }
    ck_assert_uint_ge(syncs, 4);
    ck_assert_msg(rpdos >= syncs - 1 && rpdos <= syncs + 1, "%zu RPDOs, %zu SYNCs", rpdos, syncs);
    /* the RPDOs are the FD frames the master sent (9 nodes each SYNC); SYNC stays classic */
    ck_assert_uint_ge(r.bus.sent_fd_total() - fd_before, 9 * (syncs - 1));
    ck_assert_uint_eq(r.m().stats().pdo_short, 0);
    ck_assert(r.m().stats().cycles_complete >= 10);
}
END_TEST

/* 1 kHz on CAN FD with every field of every node every SYNC: the map
 * fd_shared (one FD TPDO per node, one shared RPDO from the master) fits 90 %
 * with an 8 Mbit/s data phase, not with 5 Mbit/s; each node maps its slot of
 * the shared frame between CiA 301 dummy entries (the writes are the DCFs':
 * firmware/od/dcf/fd_shared/), every node the same number of writes; the
 * master sends one RPDO for all nodes per SYNC and each applies its slot. */
START_TEST(fd_shared_map_at_1khz)
{
    MasterConfig cfg;
    cfg.sync_period_us = 1000;
    cfg.fd = true;
    const jaco2::od::PdoMap &sh = jaco2::od::kPdoMap_fd_shared;
    ck_assert_uint_eq(sh.rpdo[0].shared_cob, 0x200);
    /* 1/5 Mbit/s: nothing fits 1 kHz; the shared map's highest rate is under 800 Hz */
    cfg.data_bitrate_bps = 5000000;
    ck_assert(!frame_budget_ok(cfg, nullptr, 0));
    FrameBudget b5 = frame_budget(cfg, sh);
    /* 9 TPDOs of 32 bytes 33 + 359/5, one RPDO of 54 -> 64 bytes 33 + 679/5, SYNC 51 */
    const double want5 = 9 * (33 + 359 / 5.0) + 33 + 679 / 5.0 + 51;
    ck_assert_msg(b5.bits_per_cycle > want5 && b5.bits_per_cycle < want5 + 10, "%.1f", b5.bits_per_cycle);
    ck_assert_uint_lt(b5.max_rate_hz, 800);
    ck_assert_uint_gt(b5.max_rate_hz, frame_budget(cfg, jaco2::od::kPdoMap_fd).max_rate_hz);
    /* 1/8 Mbit/s: fd_shared is taken and fits 1 kHz */
    cfg.data_bitrate_bps = 8000000;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &sh);
    const FrameBudget b = frame_budget(cfg);
    const double want8 = 9 * (33 + 359 / 8.0) + 33 + 679 / 8.0 + 51;
    ck_assert_msg(b.bits_per_cycle > want8 && b.bits_per_cycle < want8 + 10, "%.1f", b.bits_per_cycle);
    ck_assert_double_le(b.load_percent, kMaxLoadPercent);
    ck_assert_uint_ge(b.max_rate_hz, 1000);
    /* the mapping of three slots, as the DCFs hold it */
    std::array<SdoOp, 64> ops{};
    const size_t n1 = Master::pdo_config_ops(1, ops.data(), ops.size(), sh, 0, 9);
    auto map_of = [&](size_t n) {
        std::vector<uint32_t> m;
        for (size_t k = 0; k < n; k++)
            if (ops[k].index == 0x1600 && ops[k].sub > 0) m.push_back(ops[k].value);
        return m;
    };
    const uint32_t d32 = 0x00070020, d16 = 0x00060010, cwm = 0x60400010, tgt = 0x607A0020;
    std::vector<uint32_t> want1 = {cwm, tgt};
    for (int k = 0; k < 12; k++) want1.push_back(d32);
    want1.push_back(0);   /* every node 15 writes: node 1 needs 14 entries */
    ck_assert(map_of(n1) == want1);
    const size_t n2 = Master::pdo_config_ops(2, ops.data(), ops.size(), sh, 1, 9);
    ck_assert_uint_eq(n2, n1);
    std::vector<uint32_t> want2 = {d32, d16, cwm, tgt};
    for (int k = 0; k < 10; k++) want2.push_back(d32);
    want2.push_back(d16);
    ck_assert(map_of(n2) == want2);
    ck_assert_uint_eq(ops[0].index, 0x1019);
    ck_assert_uint_eq(ops[0].value, 0);   /* every PDO at every SYNC: no counter */
    ck_assert_uint_eq(ops[1].index, 0x1400);
    ck_assert_uint_eq(ops[1].value, 0x80000200u);   /* the shared COB-ID, for every node */
    const size_t n9 = Master::pdo_config_ops(9, ops.data(), ops.size(), sh, 8, 9);
    ck_assert_uint_eq(n9, n1);
    std::vector<uint32_t> want9(12, d32);
    want9.push_back(cwm);
    want9.push_back(tgt);
    want9.push_back(0);
    ck_assert(map_of(n9) == want9);
    uint32_t count9 = 99;
    for (size_t k = 0; k < n9; k++)
        if (ops[k].index == 0x1600 && ops[k].sub == 0 && ops[k].value) count9 = ops[k].value;
    ck_assert_uint_eq(count9, 14);
    /* on the (fake) bus: one shared RPDO a SYNC, each node its own slot */
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, true, cfg);
    r.bus.set_fd(true);
    ck_assert_ptr_eq(&r.m().pdo_map(), &sh);
    char err[256] = {};
    r.m().pump(10000);
    for (uint8_t id = 1; id <= 9; id++)
        ck_assert_msg(r.m().configure_pdos(id, err, sizeof err), "%s", err);
    ck_assert_uint_eq(r.node(9).get(0x1600, 0), 14);
    ck_assert_uint_eq(r.node(9).get(0x1400, 1), 0x200);
    r.node(5).position_mdeg = -4321;
    r.node(5).set(0x2011, 0, 800);
    r.m().nmt(NmtCommand::start, 0);
    r.m().start_cycle();
    r.m().pump(100000);   /* 100 SYNCs */
    const NodeState *s5 = r.m().find(5);
    ck_assert(s5->have_state);
    ck_assert_int_eq(s5->position_mdeg, -4321);
    ck_assert_uint_eq(s5->derated_cap_permille, 800);
    r.bus.clear_log();
    const size_t rx5 = r.node(5).rpdos_fd;
    r.m().pump(10000);   /* 10 SYNCs */
    size_t syncs = 0, shared = 0, own = 0;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        const uint32_t id = r.bus.sent(i).can_id;
        if (id == 0x080) syncs++;
        if (id == 0x200) shared++;
        if (id > 0x200 && id <= 0x209) own++;
    }
    ck_assert_uint_ge(syncs, 9);
    ck_assert_msg(shared + 1 >= syncs && shared <= syncs + 1, "%zu shared RPDOs, %zu SYNCs", shared, syncs);
    ck_assert_uint_eq(own, 0);
    ck_assert_uint_ge(r.node(5).rpdos_fd - rx5, syncs - 1);
    /* each node took its own slot: the controlword of its state machine and
     * the target the master holds for it */
    for (uint8_t id = 1; id <= 9; id++) {
        const NodeState *s = r.m().find(id);
        ck_assert_uint_eq(r.node(id).get(0x6040, 0), s->controlword);
        ck_assert_uint_eq(r.node(id).get(0x607A, 0), static_cast<uint32_t>(s->target_mdeg));
    }
    /* the encoded frame: 9 slots of 6 bytes in a 64-byte FD frame */
    canfd_frame f{};
    ck_assert(r.m().encode_shared_rpdo(1, f));
    ck_assert_uint_eq(f.can_id, 0x200);
    ck_assert_uint_eq(f.len, 64);
    r.m().node_at(6).target_mdeg = 123456;
    ck_assert(r.m().encode_shared_rpdo(1, f));
    ck_assert_uint_eq(get_le(&f.data[6 * 6 + 2], 4), 123456u);
    ck_assert(!r.m().encode_shared_rpdo(2, f));   /* RPDO2 unused */
    can_frame c{};
    ck_assert(!r.m().encode_rpdo(0, 1, c));       /* no per-node RPDO1 */
    /* a node the master lost gets quick stop and its last position in its slot */
    r.m().node_at(3).lost = true;
    ck_assert(r.m().encode_shared_rpdo(1, f));
    ck_assert_uint_eq(get_le(&f.data[6 * 3], 2), 0x0002);
    ck_assert_uint_eq(get_le(&f.data[6 * 3 + 2], 4), static_cast<uint32_t>(r.m().node_at(3).position_mdeg));
    ck_assert_uint_eq(r.m().stats().pdo_short, 0);
}
END_TEST

START_TEST(short_tpdo_is_counted_not_used)
{
    Rig r({2});
    char err[256] = {};
    ck_assert(r.m().configure_pdos(2, err, sizeof err));
    can_frame f{};
    f.can_id = 0x182;
    f.can_dlc = static_cast<uint8_t>(master_pdo_set().tpdo[0].bytes - 2);   /* 7 needed */
    f.data[0] = 0x27;
    r.bus.inject(f);
    r.m().pump(1000);
    ck_assert_uint_eq(r.m().stats().pdo_short, 1);
    ck_assert(!r.m().find(2)->have_state);
    /* a TPDO before the master mapped the node is not trusted either */
    Rig r2({2});
    f.can_dlc = master_pdo_set().tpdo[0].bytes;
    r2.bus.inject(f);
    r2.m().pump(1000);
    ck_assert_uint_eq(r2.m().stats().pdo_unconfigured, 1);
    ck_assert(!r2.m().find(2)->have_state);
}
END_TEST

START_TEST(rpdo_encoding)
{
    Rig r({3});
    NodeState &n = *r.m().find(3);
    n.controlword = 0x000F;
    n.target_mdeg = -2;
    can_frame f{};
    ck_assert(r.m().encode_rpdo(0, 1, f));
    ck_assert_uint_eq(f.can_id, 0x203);
    ck_assert_uint_eq(f.can_dlc, 6);
    const uint8_t want[6] = {0x0F, 0x00, 0xFE, 0xFF, 0xFF, 0xFF};
    ck_assert_mem_eq(f.data, want, 6);
    ck_assert(!r.m().encode_rpdo(0, 2, f));   /* RPDO2 unused */
    ck_assert(!r.m().encode_rpdo(0, 5, f));
}
END_TEST

START_TEST(cycle_sends_rpdos_then_sync)
{
    Rig r({1, 2});
    char err[256] = {};
    r.m().pump(10000);
    ck_assert(r.m().configure_pdos(1, err, sizeof err));
    ck_assert(r.m().configure_pdos(2, err, sizeof err));
    r.m().nmt(NmtCommand::start, 0);
    r.m().start_cycle();
    r.m().pump(300000);
    r.bus.clear_log();
    r.m().pump(50000);
    /* per cycle: RPDO 0x201, RPDO 0x202, SYNC (state known, so RPDOs flow) */
    std::vector<uint32_t> ids;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        uint32_t id = r.bus.sent(i).can_id;
        if (id == 0x201 || id == 0x202 || id == 0x080) ids.push_back(id);
    }
    ck_assert_uint_ge(ids.size(), 12);
    for (size_t i = 0; i + 2 < ids.size(); i += 3) {
        ck_assert_uint_eq(ids[i], 0x201);
        ck_assert_uint_eq(ids[i + 1], 0x202);
        ck_assert_uint_eq(ids[i + 2], 0x080);
    }
    /* nothing enabled yet: the controlword says disable voltage, the target
     * follows the actual position */
    ck_assert_uint_eq(r.m().find(1)->controlword, 0x0000);
    ck_assert_int_eq(r.m().find(1)->target_mdeg, r.node(1).position_mdeg);
}
END_TEST

namespace {
/* Counts the hook's calls and the cycle each on_cycle_data belongs to. */
struct CountingHook final : CycleHook {
    unsigned cycles = 0, data = 0, data_twice = 0;
    uint32_t last_data_sync = UINT32_MAX;
    void on_cycle(Master &, int64_t) override { cycles++; }
    void on_cycle_data(Master &m, int64_t) override
    {
        data++;
        if (m.stats().sync_sent == last_data_sync) data_twice++;
        last_data_sync = m.stats().sync_sent;
    }
};

/* Nodes 1 and 2 configured and operational, hook h set, the cycle running
 * for run_us. */
void cycle_two_nodes(Rig &r, CycleHook &h, int64_t run_us)
{
    char err[256] = {};
    r.m().pump(10000);
    ck_assert(r.m().configure_pdos(1, err, sizeof err));
    ck_assert(r.m().configure_pdos(2, err, sizeof err));
    r.m().nmt(NmtCommand::start, 0);
    r.m().set_cycle_hook(&h);
    r.m().start_cycle();
    r.m().pump(run_us);
}
}  // namespace

START_TEST(cycle_data_once_per_sync_when_every_tpdo_is_in)
{
    Rig r({1, 2});
    CountingHook h;
    cycle_two_nodes(r, h, 200000);
    const MasterStats &st = r.m().stats();
    /* both nodes answer every SYNC at once: every cycle complete, its data
     * hook called once, its latency recorded */
    ck_assert_uint_ge(st.sync_sent, 10);
    ck_assert_uint_eq(h.data_twice, 0);
    ck_assert_msg(st.cycles_complete + 1 >= st.sync_sent, "%u complete of %u SYNCs",
                  st.cycles_complete, st.sync_sent);
    ck_assert_uint_eq(h.data, st.cycles_complete);
    ck_assert_uint_eq(r.m().cycle_latency().count(), st.cycles_complete);
    ck_assert_uint_eq(st.cycles_incomplete, 0);
    /* node 2 falls silent: its cycles stay open until the next SYNC overtakes
     * them (no data hook), until the master has declared it lost; then the
     * cycles of node 1 alone complete again */
    r.node(2).alive = false;
    const unsigned data_before = h.data;
    const uint32_t syncs_before = st.sync_sent;
    r.m().pump(100000);
    ck_assert_uint_gt(st.cycles_incomplete, 0);
    ck_assert_uint_lt(h.data - data_before, st.sync_sent - syncs_before);
    r.m().pump(1000000);
    ck_assert(r.m().find(2)->lost);
    const uint32_t incomplete = st.cycles_incomplete;
    const unsigned data_lost = h.data;
    r.m().pump(100000);
    ck_assert_uint_eq(st.cycles_incomplete, incomplete);
    ck_assert_uint_gt(h.data, data_lost);
    ck_assert_uint_eq(h.data_twice, 0);
    r.m().set_cycle_hook(nullptr);
}
END_TEST

namespace {
/* The SYNCs sent at each on_cycle: the cycle each call closes. */
struct SyncLog final : CycleHook {
    std::vector<uint32_t> at;
    void on_cycle(Master &m, int64_t) override { at.push_back(m.stats().sync_sent); }
};
}  // namespace

START_TEST(quick_stop_sync_closes_the_cycle_it_overtakes)
{
    Rig r({1, 2});
    SyncLog h;
    cycle_two_nodes(r, h, 100000);
    /* node 2 silent: every cycle stays open until a SYNC overtakes it, here
     * the quick stop's, sent between two of the cycle's */
    r.node(2).alive = false;
    r.m().pump(35000);
    const uint32_t before = r.m().stats().sync_sent;
    const uint32_t incomplete = r.m().stats().cycles_incomplete;
    r.m().quick_stop_all(0, "test");
    ck_assert_uint_eq(r.m().stats().sync_sent, before + 1);
    ck_assert_uint_eq(r.m().stats().cycles_incomplete, incomplete + 1);
    r.m().pump(35000);
    /* on_cycle once for every SYNC but the last, in order (the first before
     * SYNC 1): none skipped by the quick stop's */
    ck_assert_uint_gt(r.m().stats().sync_sent, before + 2);
    ck_assert_uint_eq(h.at.size(), r.m().stats().sync_sent);
    for (size_t i = 0; i < h.at.size(); i++)
        ck_assert_msg(h.at[i] == i, "on_cycle %zu at SYNC %u", i, h.at[i]);
    r.m().set_cycle_hook(nullptr);
}
END_TEST

START_TEST(latency_histogram_percentiles)
{
    LatencyHistogram h;
    ck_assert_int_eq(h.percentile(50), 0);
    for (int i = 1; i <= 100; i++) h.add(i * 10);   /* 10 .. 1000 us */
    ck_assert_uint_eq(h.count(), 100);
    ck_assert_int_eq(h.percentile(50), 500);
    ck_assert_int_eq(h.percentile(99), 990);
    ck_assert_int_eq(h.percentile(100), 1000);
    ck_assert_int_eq(h.max(), 1000);
    h.add(-3);                 /* a clock step backwards counts as 0 */
    h.add(10'000'000);         /* past the last bin: the top edge */
    ck_assert_int_eq(h.percentile(100), LatencyHistogram::kMaxUs);
    ck_assert_int_eq(h.max(), 10'000'000);
}
END_TEST

static Suite *master_pdo_suite(void)
{
    Suite *s = suite_create("master_pdo");
    TCase *tc = tcase_create("pdo");
    tcase_add_test(tc, configuration_writes_in_order);
    tcase_add_test(tc, configuration_failure_names_the_object);
    tcase_add_test(tc, tpdos_are_decoded_per_the_mapping);
    tcase_add_test(tc, fast_map_at_400_hz);
    tcase_add_test(tc, fd_map_on_an_fd_bus);
    tcase_add_test(tc, fd_shared_map_at_1khz);
    tcase_add_test(tc, short_tpdo_is_counted_not_used);
    tcase_add_test(tc, rpdo_encoding);
    tcase_add_test(tc, cycle_sends_rpdos_then_sync);
    tcase_add_test(tc, cycle_data_once_per_sync_when_every_tpdo_is_in);
    tcase_add_test(tc, quick_stop_sync_closes_the_cycle_it_overtakes);
    tcase_add_test(tc, latency_histogram_percentiles);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_pdo_suite)
