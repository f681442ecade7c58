/* test_master_bringup.cpp -- the bring-up sequence of the nine nodes against
 * scripted nodes, and the quick stop on a lost node or a fault. */
#include "rig.h"
#include "unit.h"

#include "canopen/protocol.h"
#include "jaco2_arm.h"

#include <cstring>
#include <string>

using namespace jaco2::canopen;
using fake::Rig;

START_TEST(nine_nodes_come_up)
{
    Rig r;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
    ck_assert(r.m().armed());
    ck_assert(!r.m().halted());
    for (auto &n : r.nodes) {
        ck_assert(n->nmt == NmtState::operational);
        ck_assert(n->drive == DriveState::operation_enabled);
        ck_assert_uint_eq(n->get(0x1017, 0), 100);
        ck_assert_uint_eq(n->get(0x1016, 1), 0x007F01F4);
        ck_assert_uint_eq(n->get(0x6060, 0), 8);
        /* quick stop written before the cycle (holds nothing here: switch on
         * disabled), then shutdown -> switch on -> enable operation (the
         * RPDOs go out once each cycle's data is in, with the drive state it
         * brought) */
        const std::vector<uint16_t> want = {0x0002, 0x0006, 0x0007, 0x000F};
        ck_assert_uint_ge(n->controlwords.size(), want.size());
        for (size_t k = 0; k < want.size(); k++) ck_assert_uint_eq(n->controlwords[k], want[k]);
        /* the PDO writes of bring-up are those of configure_pdos(), in order */
        std::array<SdoOp, 64> ops{};
        const size_t nops = Master::pdo_config_ops(n->id, ops.data(), ops.size());
        size_t k = 0;
        for (auto &w : n->writes)
            if (k < nops && w.index == ops[k].index && w.sub == ops[k].sub && w.value == ops[k].value) k++;
        ck_assert_uint_eq(k, nops);
        ck_assert_uint_eq(nops, 49);   /* 0x1019 = 0 first and = 10 last */
        ck_assert_uint_eq(n->get(0x607A, 0), static_cast<uint32_t>(n->position_mdeg));
        const NodeState *s = r.m().find(n->id);
        ck_assert_uint_eq(s->device_type, 0x00020192);
        ck_assert_uint_eq(s->serial, n->id);
        ck_assert(s->limits_read);
    }
    /* what the (fake) nodes hold, read over SDO */
    ck_assert_int_eq(r.m().find(2)->limit_min_mdeg, JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_int_eq(r.m().find(3)->limit_max_mdeg, JACO2_NODE3_POS_MAX_MDEG);
    ck_assert_uint_eq(r.m().find(8)->max_speed_rpm, JACO2_FINGER_SPEED_CAP_RPM);
    const std::string ev = r.drain_events();
    ck_assert(ev.find("bringup_ok: bring-up done: 9 nodes operation enabled in CSP") !=
              std::string::npos);
    ck_assert(ev.find("drive_enabled: node 9 operation enabled (mode 8)") != std::string::npos);
    /* the cycle runs on: 100 SYNCs a second, targets out, state back */
    const uint32_t sync0 = r.m().stats().sync_sent;
    r.m().pump(1000000);
    ck_assert_uint_ge(r.m().stats().sync_sent - sync0, 100);
    ck_assert_uint_le(r.m().stats().sync_sent - sync0, 101);
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(restart_of_the_host_never_moves_an_actuator)
{
    /* Nodes already running (no boot-up of their own) at arbitrary positions,
     * with a stale target that is far away. */
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, false);
    int32_t pos = 100000;
    for (auto &n : r.nodes) {
        n->position_mdeg = pos;
        n->set(0x607A, 0, static_cast<uint32_t>(pos + 90000));   /* stale */
        pos += 11111;
    }
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.m().pump(200000);
    pos = 100000;
    for (auto &n : r.nodes) {
        ck_assert(!n->targets.empty());
        size_t other = 0;
        for (int32_t t : n->targets) other += t != pos;   /* never anything else */
        ck_assert_uint_eq(other, 0);
        ck_assert_int_eq(n->position_mdeg, pos);
        pos += 11111;
    }
}
END_TEST

START_TEST(nodes_found_by_sdo_probe_without_bootup)
{
    MasterConfig cfg;
    cfg.probe_with_reset_comm = false;
    cfg.bootup_timeout_us = 300000;
    Rig r({1, 2, 3}, false, cfg);
    for (auto &n : r.nodes) n->send_bootup_on_start = false;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(a_node_in_fault_is_reset)
{
    Rig r;
    r.node(5).drive = DriveState::fault;
    r.node(5).set(0x603F, 0, 0x8611);
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    ck_assert(r.node(5).drive == DriveState::operation_enabled);
    bool reset = false;
    for (uint16_t c : r.node(5).controlwords) reset = reset || c == 0x0080;
    ck_assert(reset);
    ck_assert_uint_eq(r.m().find(5)->fault_resets, 1);
}
END_TEST

START_TEST(a_fault_that_stays_is_refused)
{
    Rig r;
    r.node(5).drive = DriveState::fault;
    r.node(5).sticky_fault = true;
    char err[256] = {};
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "node 5 stays in fault after 3 fault reset(s) (error 0x0000 Error reset "
                          "or no error)");
    ck_assert(!r.m().armed());
    /* nobody left enabled */
    for (auto &n : r.nodes) ck_assert(n->drive != DriveState::operation_enabled);
    ck_assert(r.drain_events().find("bringup_failed: bring-up failed: node 5 stays in fault") !=
              std::string::npos);
}
END_TEST

START_TEST(wrong_device_type_is_refused)
{
    Rig r;
    r.node(4).set(0x1000, 0, 0x00020191);
    char err[256] = {};
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "node 4 refused: device type 0x1000 = 0x00020191, expected 0x00020192 "
                          "(CiA 402 servo drive)");
    for (auto &n : r.nodes) {
        ck_assert(n->nmt != NmtState::operational);
        ck_assert(n->drive != DriveState::operation_enabled);
    }
    ck_assert_uint_eq(r.count_sent(0x080), 0);   /* no SYNC ever */
}
END_TEST

START_TEST(wrong_identity_is_refused)
{
    Rig r;
    r.node(7).set(0x1018, 2, 1);   /* a big joint's product code on the finger's ID */
    char err[256] = {};
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "node 7 refused: identity 0x1018 vendor 0x00000000 product 0x00000001, "
                          "expected vendor 0x00000000 product 0x00000003 (finger)");
}
END_TEST

START_TEST(a_late_sdo_answer_is_tried_again)
{
    Rig r;
    r.node(3).ignore_sdo = 1;   /* the first request to node 3 goes unanswered */
    r.node(8).ignore_sdo = 1;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    ck_assert_uint_eq(r.m().stats().sdo_retries, 2);
    /* but a node that never answers is a failure naming the object */
    Rig r2;
    r2.node(6).ignore_sdo = 12;   /* (request, our abort) x (1 + 5 retries) */
    ck_assert(!r2.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "node 6 0x1000:00 upload: no answer (timeout): 0x05040000 SDO protocol "
                          "timed out");
}
END_TEST

START_TEST(a_late_answer_after_a_retry_is_dropped)
{
    /* Node 6 answers its first request after the timeout: the master retries,
     * and the stale answer that comes in during the next step is dropped. */
    Rig r;
    r.node(6).late_sdo = 1;
    r.node(6).late_by_us = 250000;   /* timeout 200 ms */
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    ck_assert_uint_eq(r.m().stats().sdo_retries, 1);
    ck_assert_uint_eq(r.m().stats().sdo_stale, 1);
}
END_TEST

START_TEST(missing_node_is_named)
{
    MasterConfig cfg;
    cfg.bootup_timeout_us = 500000;
    cfg.sdo_timeout_us = 50000;
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, true, cfg);
    r.node(8).alive = false;
    char err[256] = {};
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "node(s) 8: no boot-up within 500 ms and no answer to an SDO read of "
                          "0x1000");
}
END_TEST

/* After its last enable operation the drive got quick stop and nothing else:
 * no disable voltage, shutdown, switch on or enable again (the controlwords
 * are logged when they change). */
static bool held_since_quick_stop(const fake::FakeNode &n)
{
    const auto &c = n.controlwords;
    size_t k = c.size();
    while (k > 0 && c[k - 1] != 0x000F) k--;
    return k > 0 && k + 1 == c.size() && c.back() == 0x0002;
}

START_TEST(node_loss_holds_the_others)
{
    Rig r;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.m().pump(200000);
    r.drain_events();
    r.node(4).alive = false;   /* the process of node 4 is killed */
    r.m().pump(600000);
    std::vector<Event> ev;
    r.drain_events(&ev);
    const Event *lost = nullptr, *qs = nullptr;
    for (auto &e : ev) {
        if (e.type == EventType::node_lost && !lost) lost = &e;
        if (e.type == EventType::hold && !qs) qs = &e;
        ck_assert(e.type != EventType::quick_stop);
    }
    ck_assert_ptr_nonnull(lost);
    ck_assert_ptr_nonnull(qs);
    ck_assert_uint_eq(lost->node, 4);
    ck_assert_uint_eq(qs->node, 4);
    ck_assert_str_eq(qs->text, "nodes 1 2 3 5 6 7 8 9 hold (quick stop active, powered): node 4 "
                               "lost (no heartbeat or PDO for 350 ms)");
    ck_assert(r.m().halted());
    r.m().pump(1000000);
    for (auto &n : r.nodes) {
        if (n->id == 4) continue;
        /* holding, powered: quick stop active, and nothing but quick stop since */
        ck_assert(n->drive == DriveState::quick_stop_active);
        ck_assert_msg(held_since_quick_stop(*n), "node %u", n->id);
    }
    /* targets are no longer accepted */
    r.m().set_target(0, 999999);
    ck_assert_int_ne(r.m().node_at(0).target_mdeg, 999999);
}
END_TEST

START_TEST(fault_holds_the_others)
{
    Rig r;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.m().pump(100000);
    r.drain_events();
    r.node(2).force_fault(r.bus, 0x4310, 0x09);
    r.m().pump(50000);
    std::vector<Event> ev;
    r.drain_events(&ev);
    const Event *qs = nullptr, *em = nullptr;
    for (auto &e : ev) {
        if (e.type == EventType::hold) qs = &e;
        if (e.type == EventType::emcy) em = &e;
    }
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->code, 0x4310);
    ck_assert_ptr_nonnull(qs);
    ck_assert_str_eq(qs->text, "nodes 1 3 4 5 6 7 8 9 hold (quick stop active, powered): node 2 "
                               "fault: EMCY 0x4310 Excess temperature drive");
    r.m().pump(1000000);
    for (auto &n : r.nodes) {
        if (n->id == 2) {
            /* left to its own reaction: no fault reset, nothing that switches off */
            ck_assert(n->drive == DriveState::fault);
            for (uint16_t c : n->controlwords) ck_assert_uint_ne(c & 0x80, 0x80);
            continue;
        }
        ck_assert(n->drive == DriveState::quick_stop_active);
        ck_assert_msg(held_since_quick_stop(*n), "node %u", n->id);
    }
}
END_TEST

START_TEST(a_limit_emcy_is_reported_without_a_stop)
{
    Rig r;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.drain_events();
    can_frame f{};
    f.can_id = 0x083;
    f.can_dlc = 8;
    f.data[0] = 0x12;
    f.data[1] = 0x86;
    f.data[2] = 0x20;
    r.bus.inject(f);
    r.m().pump(50000);
    const std::string ev = r.drain_events();
    ck_assert(ev.find("emcy: node 3 EMCY 0x8612 Reference limit") != std::string::npos);
    ck_assert(!r.m().halted());
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(reboot_of_a_node_while_running_stops_the_arm)
{
    Rig r;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.bus.inject(heartbeat_frame(6, NmtState::bootup));
    r.m().pump(20000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(), "node 6 rebooted while running");
    r.m().pump(500000);
    for (auto &n : r.nodes)
        if (n->id != 6) ck_assert_msg(held_since_quick_stop(*n), "node %u", n->id);
}
END_TEST

static Suite *master_bringup_suite(void)
{
    Suite *s = suite_create("master_bringup");
    TCase *tc = tcase_create("bringup");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, nine_nodes_come_up);
    tcase_add_test(tc, restart_of_the_host_never_moves_an_actuator);
    tcase_add_test(tc, nodes_found_by_sdo_probe_without_bootup);
    tcase_add_test(tc, a_node_in_fault_is_reset);
    tcase_add_test(tc, a_fault_that_stays_is_refused);
    tcase_add_test(tc, wrong_device_type_is_refused);
    tcase_add_test(tc, wrong_identity_is_refused);
    tcase_add_test(tc, missing_node_is_named);
    tcase_add_test(tc, a_late_sdo_answer_is_tried_again);
    tcase_add_test(tc, a_late_answer_after_a_retry_is_dropped);
    tcase_add_test(tc, node_loss_holds_the_others);
    tcase_add_test(tc, fault_holds_the_others);
    tcase_add_test(tc, a_limit_emcy_is_reported_without_a_stop);
    tcase_add_test(tc, reboot_of_a_node_while_running_stops_the_arm);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_bringup_suite)
