/* test_master_nmt.cpp -- NMT master, boot-up detection, heartbeat producer
 * and consumer, EMCY consumer, SYNC producer. */
#include "rig.h"
#include "unit.h"

#include "canopen/protocol.h"

#include <cstring>
#include <string>

using namespace jaco2::canopen;
using fake::Rig;

START_TEST(nmt_frames)
{
    Rig r({3});
    r.m().nmt(NmtCommand::start, 3);
    const can_frame &f = r.bus.sent(r.bus.sent_count() - 1);
    ck_assert_uint_eq(f.can_id, 0x000);
    ck_assert_uint_eq(f.can_dlc, 2);
    ck_assert_uint_eq(f.data[0], 0x01);
    ck_assert_uint_eq(f.data[1], 3);
    ck_assert(r.node(3).nmt == NmtState::operational);
    r.m().nmt(NmtCommand::stop, 3);
    ck_assert(r.node(3).nmt == NmtState::stopped);
    r.m().nmt(NmtCommand::enter_preop, 0);
    ck_assert_uint_eq(r.bus.sent(r.bus.sent_count() - 1).data[0], 0x80);
    ck_assert_uint_eq(r.bus.sent(r.bus.sent_count() - 1).data[1], 0);
    ck_assert(r.node(3).nmt == NmtState::preop);
    r.m().nmt(NmtCommand::reset_node, 3);
    ck_assert_uint_eq(r.bus.sent(r.bus.sent_count() - 1).data[0], 0x81);
    r.m().nmt(NmtCommand::reset_comm, 0);
    ck_assert_uint_eq(r.bus.sent(r.bus.sent_count() - 1).data[0], 0x82);
}
END_TEST

START_TEST(bootup_is_detected)
{
    Rig r({1, 5, 9});
    r.m().pump(50000);
    std::vector<Event> ev;
    r.drain_events(&ev);
    ck_assert_uint_eq(ev.size(), 3);
    for (auto &e : ev) ck_assert(e.type == EventType::bootup);
    ck_assert(r.m().find(5)->booted);
    ck_assert(r.m().find(5)->nmt == NmtState::preop);
    /* a reset communication brings a new boot-up */
    r.m().nmt(NmtCommand::reset_comm, 5);
    ck_assert(!r.m().find(5)->booted);
    r.m().pump(10000);
    ck_assert(r.m().find(5)->booted);
    const std::string ev5 = r.drain_events();
    ck_assert_str_eq(ev5.c_str(), "bootup: node 5 boot-up\n");
}
END_TEST

START_TEST(heartbeat_producer_every_100_ms)
{
    Rig r({1});
    r.m().pump(1000000);
    std::vector<int64_t> t;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        const can_frame &f = r.bus.sent(i);
        if (f.can_id != 0x77F) continue;
        ck_assert_uint_eq(f.can_dlc, 1);
        ck_assert_uint_eq(f.data[0], 0x05);
        t.push_back(r.bus.sent_time_us(i));
    }
    ck_assert_uint_ge(t.size(), 10);
    ck_assert_uint_le(t.size(), 11);
    for (size_t i = 1; i < t.size(); i++) ck_assert_int_eq(t[i] - t[i - 1], 100000);
}
END_TEST

START_TEST(heartbeat_loss_names_the_node)
{
    Rig r({2, 4});
    r.m().pump(500000);
    ck_assert(!r.m().find(4)->lost);
    r.drain_events();
    const int64_t t_kill = r.bus.now_us();
    const int64_t last_hb = r.m().find(4)->last_heartbeat_us;
    r.node(4).alive = false;
    std::vector<Event> ev;
    int64_t t_lost = 0;
    for (int i = 0; i < 100 && t_lost == 0; i++) {
        r.m().pump(10000);
        r.drain_events(&ev);
        for (auto &e : ev)
            if (e.type == EventType::node_lost && t_lost == 0) t_lost = e.time_us;
    }
    ck_assert_int_gt(t_lost, 0);
    ck_assert(r.m().find(4)->lost);
    ck_assert(!r.m().find(2)->lost);
    bool named = false;
    for (auto &e : ev)
        if (e.type == EventType::node_lost) {
            ck_assert_uint_eq(e.node, 4);
            named = std::strncmp(e.text, "node 4 lost: no heartbeat or PDO for", 36) == 0;
        }
    ck_assert(named);
    /* detected after the consumer time, within one heartbeat period more */
    ck_assert_int_gt(t_lost - last_hb, 350000);
    ck_assert_int_le(t_lost - last_hb, 350000 + 10);
    ck_assert_int_le(t_lost - t_kill, 350000);
    /* and back */
    r.node(4).alive = true;
    r.bus.advance(1);
    r.m().pump(300000);
    ck_assert(!r.m().find(4)->lost);
    ck_assert(r.drain_events().find("node_back: node 4 back") != std::string::npos);
}
END_TEST

START_TEST(emcy_is_decoded)
{
    Rig r({6});
    can_frame f{};
    f.can_id = 0x086;
    f.can_dlc = 8;
    f.data[0] = 0x10;
    f.data[1] = 0x43;
    f.data[2] = 0x09;
    f.data[3] = 0xAA;
    r.bus.inject(f);
    r.m().pump(1000);
    std::vector<Event> ev;
    r.drain_events(&ev);
    const Event *em = nullptr;
    for (auto &e : ev)
        if (e.type == EventType::emcy) em = &e;
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->node, 6);
    ck_assert_uint_eq(em->code, 0x4310);
    ck_assert_uint_eq(em->error_register, 0x09);
    ck_assert_str_eq(em->text, "node 6 EMCY 0x4310 Excess temperature drive (error register "
                               "0x09: generic temperature)");
    ck_assert_uint_eq(r.m().find(6)->last_emcy.vendor[0], 0xAA);
    ck_assert_uint_eq(r.m().find(6)->emcy_count, 1);

    Emcy e{};
    f.can_dlc = 7;
    ck_assert(!emcy_decode(f, e));
    f.can_dlc = 8;
    f.can_id = 0x080;   /* that is SYNC */
    ck_assert(!emcy_decode(f, e));
    ck_assert(emcy_is_fault(0x2310));
    ck_assert(!emcy_is_fault(0x8130));   /* comm: the drive stops and holds */
    ck_assert(!emcy_is_fault(0x8612));
    ck_assert(!emcy_is_fault(0x0000));
    ck_assert_str_eq(emcy_code_text(0x8612), "Reference limit (software position limit)");
    ck_assert_str_eq(emcy_code_text(0x3210), "unknown EMCY code");
    char reg[64];
    error_register_text(0x00, reg, sizeof reg);
    ck_assert_str_eq(reg, "none");
    error_register_text(0x92, reg, sizeof reg);
    ck_assert_str_eq(reg, "current communication manufacturer");
}
END_TEST

START_TEST(sync_at_100_hz)
{
    Rig r({1});
    r.m().start_cycle();
    r.m().pump(1000000);
    std::vector<int64_t> t;
    /* the default map's counter (0x1019 = 10: TPDOs of types 1 and 10): each
     * SYNC carries it, 1, 2, .. 10, 1, .. */
    ck_assert_uint_eq(jaco2::od::kPdoMapDefault.sync_overflow, 10);
    for (size_t i = 0; i < r.bus.sent_count(); i++)
        if (r.bus.sent(i).can_id == 0x080) {
            ck_assert_uint_eq(r.bus.sent(i).can_dlc, 1);
            ck_assert_uint_eq(r.bus.sent(i).data[0], t.size() % 10 + 1);
            t.push_back(r.bus.sent_time_us(i));
        }
    ck_assert_uint_ge(t.size(), 100);
    ck_assert_uint_le(t.size(), 101);
    for (size_t i = 1; i < t.size(); i++) ck_assert_int_eq(t[i] - t[i - 1], 10000);
    ck_assert_uint_eq(r.m().stats().cycles_late, 0);
}
END_TEST

START_TEST(sync_rate_is_a_setting)
{
    MasterConfig cfg;
    cfg.sync_period_us = 4000;   /* 250 Hz */
    Rig r({1}, true, cfg);
    r.m().start_cycle();
    r.m().pump(1000000);
    ck_assert_uint_ge(r.count_sent(0x080), 250);
    ck_assert_uint_le(r.count_sent(0x080), 251);
    r.m().stop_cycle();
    size_t n = r.count_sent(0x080);
    r.m().pump(100000);
    ck_assert_uint_eq(r.count_sent(0x080), n);
}
END_TEST

START_TEST(unknown_and_bad_frames_are_counted)
{
    Rig r({1});
    r.m().pump(1000);
    uint32_t before = r.m().stats().unknown_frames;
    can_frame f{};
    f.can_id = 0x123;   /* not ours */
    r.bus.inject(f);
    f.can_id = 0x701;   /* heartbeat without data */
    f.can_dlc = 0;
    r.bus.inject(f);
    f.can_id = 0x081;   /* EMCY of the wrong length */
    f.can_dlc = 3;
    r.bus.inject(f);
    f.can_id = 0x181 | CAN_RTR_FLAG;
    r.bus.inject(f);
    r.m().pump(1000);
    ck_assert_uint_eq(r.m().stats().unknown_frames - before, 4);
    ck_assert_uint_eq(r.m().find(1)->emcy_count, 0);
}
END_TEST

static Suite *master_nmt_suite(void)
{
    Suite *s = suite_create("master_nmt");
    TCase *tc = tcase_create("nmt");
    tcase_add_test(tc, nmt_frames);
    tcase_add_test(tc, bootup_is_detected);
    tcase_add_test(tc, heartbeat_producer_every_100_ms);
    tcase_add_test(tc, heartbeat_loss_names_the_node);
    tcase_add_test(tc, emcy_is_decoded);
    tcase_add_test(tc, sync_at_100_hz);
    tcase_add_test(tc, sync_rate_is_a_setting);
    tcase_add_test(tc, unknown_and_bad_frames_are_counted);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_nmt_suite)
