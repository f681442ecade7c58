/* test_master_safety.cpp -- the master's side of the reaction table (issue
 * 9): hold instead of letting go, reports without a stop, recover(), a host
 * that exits, bring-up from holding drives, frame loss, corrupt heartbeats, a
 * stalled host, a second master, the command timeout and the frame budget. */
#include "rig.h"
#include "unit.h"

#include "canopen/arm.h"
#include "canopen/master_cli.h"
#include "canopen/protocol.h"

#include <climits>
#include <cmath>
#include <cstring>
#include <string>

using namespace jaco2::canopen;
using fake::FakeNode;
using fake::Rig;

namespace {

/* After its last enable operation the drive got quick stop and nothing else. */
bool held_since_quick_stop(const FakeNode &n)
{
    const auto &c = n.controlwords;
    size_t k = c.size();
    while (k > 0 && c[k - 1] != 0x000F) k--;
    return k > 0 && k + 1 == c.size() && c.back() == 0x0002;
}

bool up(Rig &r)
{
    /* joints 2 and 3 inside their limits, so that moves are possible */
    r.node(2).position_mdeg = 180000;
    r.node(3).position_mdeg = 180000;
    char err[256] = {};
    const bool ok = r.m().bring_up(err, sizeof err);
    ck_assert_msg(ok, "%s", err);
    r.m().pump(100000);
    r.drain_events();
    return ok;
}

void emcy(Rig &r, uint8_t node, uint16_t code, uint8_t reg)
{
    can_frame f{};
    f.can_id = 0x080u + node;
    f.can_dlc = 8;
    put_le(f.data, code, 2);
    f.data[2] = reg;
    r.bus.inject(f);
}

/* Another master on the bus: its heartbeat 0x77F every 100 ms. */
class OtherMaster final : public FakePeer {
public:
    void on_frame(FakeBus &, const can_frame &) override {}
    void on_time(FakeBus &bus, int64_t now) override
    {
        if (now < next_) return;
        bus.inject(heartbeat_frame(kHostNodeId, NmtState::operational));
        next_ = now + 100000;
    }
    int64_t next_wake_us() const override { return next_; }
    int64_t next_ = 1000;
};

}  // namespace

/* ---- reactions ---------------------------------------------------------------- */

START_TEST(limit_emcys_never_stop_the_arm)
{
    Rig r;
    up(r);
    const uint16_t codes[] = {0x2312, 0x2311, 0x4210, 0x8400, 0x8612, 0x8613, 0x8210};
    for (uint16_t c : codes) {
        emcy(r, 7, c, 0x01);
        r.m().pump(30000);
        ck_assert_msg(!r.m().halted(), "0x%04X stopped the arm: %s", c, r.m().halt_reason());
    }
    std::vector<Event> ev;
    r.drain_events(&ev);
    size_t n = 0;
    for (auto &e : ev) {
        ck_assert(e.type != EventType::hold && e.type != EventType::quick_stop);
        n += e.type == EventType::emcy;
    }
    ck_assert_uint_eq(n, 7);
    ck_assert(r.m().all_enabled());
    /* the next move is accepted */
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert_msg(arm.move_axis_deg(7, 10.0, err, sizeof err), "%s", err);
}
END_TEST

/* ---- drives that stop and hold on their own (EMCY class comm) ------------------ */

/* Node 4 sends code mid-move: the move is cancelled, every other drive gets
 * quick stop and holds, the hold event names node 4 and the code; recover()
 * and the next move go on. */
static void self_stop_mid_move(uint16_t code, const char *text)
{
    Rig r;
    up(r);
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    jaco2::motion::Targets g = arm.commanded();
    g[0] = 60000;
    g[3] = 60000;
    ck_assert_msg(arm.move_to(g, err, sizeof err), "%s", err);
    r.m().pump(500000);
    ck_assert(arm.moving());
    r.drain_events();
    emcy(r, 4, code, 0x20);
    r.m().pump(30000);
    ck_assert_msg(r.m().halted(), "0x%04X", code);
    char want[200];
    std::snprintf(want, sizeof want, "node 4 stopped on its own during a move: EMCY 0x%04X %s",
                  code, text);
    ck_assert_str_eq(r.m().halt_reason(), want);
    ck_assert(!arm.moving());
    std::vector<Event> ev;
    r.drain_events(&ev);
    bool held = false;
    for (auto &e : ev)
        if (e.type == EventType::hold) {
            held = true;
            ck_assert_uint_eq(e.node, 4);
            ck_assert_uint_eq(e.code, code);
            ck_assert_msg(std::strstr(e.text, "nodes 1 2 3 5 6 7 8 9 hold (quick stop active, "
                                              "powered): node 4 stopped on its own") == e.text,
                          "%s", e.text);
        }
    ck_assert(held);
    r.m().pump(200000);
    for (auto &n : r.nodes) {
        if (n->id == 4) continue;
        ck_assert_msg(n->drive == DriveState::quick_stop_active, "node %u", n->id);
        ck_assert_msg(held_since_quick_stop(*n), "node %u", n->id);
    }
    /* the move does not go on: joint 1 stays where it stopped */
    const int32_t at = r.node(1).position_mdeg;
    ck_assert_int_gt(at, 0);
    ck_assert_int_lt(at, 60000);
    r.m().pump(1000000);
    ck_assert_int_eq(r.node(1).position_mdeg, at);
    /* moves are refused until recover(), which takes every drive back */
    ck_assert(!arm.move_axis_deg(1, 10.0, err, sizeof err));
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
    ck_assert_msg(arm.move_axis_deg(1, 10.0, err, sizeof err), "%s", err);
}

START_TEST(a_following_error_mid_move_holds_the_arm)
{
    self_stop_mid_move(0x8611, "Following error: controlled stop, holding");
}
END_TEST

START_TEST(a_heartbeat_loss_mid_move_holds_the_arm)
{
    self_stop_mid_move(0x8130, "Heartbeat error: quick stop, holding (0x6007)");
}
END_TEST

START_TEST(command_and_rpdo_timeouts_are_reported_the_move_goes_on)
{
    /* the node resumes on the next target within its caps, at rest or in a
     * move; a longer gap is the master's stall (its own test) */
    Rig r;
    up(r);
    emcy(r, 3, 0x8A00, 0x20);
    emcy(r, 5, 0x8250, 0x10);
    r.m().pump(100000);
    ck_assert_msg(!r.m().halted(), "%s", r.m().halt_reason());
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert_msg(arm.move_axis_deg(1, 30.0, err, sizeof err), "%s", err);
    r.m().pump(300000);
    ck_assert(arm.moving());
    emcy(r, 1, 0x8A00, 0x20);
    emcy(r, 4, 0x8250, 0x10);
    r.m().pump(30000);
    ck_assert_msg(!r.m().halted(), "%s", r.m().halt_reason());
    ck_assert(arm.moving());
    ck_assert_msg(arm.wait_done(10000000, err, sizeof err), "%s", err);
    ck_assert_int_eq(r.node(1).position_mdeg, 30000);
    const std::string ev = r.drain_events();
    ck_assert_msg(ev.find("emcy: node 3 EMCY 0x8A00 Command timeout") != std::string::npos, "%s",
                  ev.c_str());
    ck_assert(ev.find("emcy: node 5 EMCY 0x8250 RPDO timeout") != std::string::npos);
    ck_assert(ev.find("emcy: node 1 EMCY 0x8A00 Command timeout") != std::string::npos);
    ck_assert(ev.find("hold:") == std::string::npos);
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(a_following_error_at_rest_holds_the_arm)
{
    /* carried away from where it held (a push, a collision): wait for recover() */
    Rig r;
    up(r);
    emcy(r, 2, 0x8611, 0x20);
    r.m().pump(100000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(),
                     "node 2 stopped on its own: EMCY 0x8611 Following error: controlled stop, "
                     "holding");
    for (auto &n : r.nodes)
        if (n->id != 2) ck_assert(n->drive == DriveState::quick_stop_active);
}
END_TEST

/* One node's error passive (EMCY 0x8120) is that node's: reported by name,
 * per node, never a stop (issue 14 item 3); its end (0x0000) likewise. */
START_TEST(one_nodes_error_passive_is_reported_never_a_stop)
{
    Rig r;
    up(r);
    emcy(r, 5, 0x8120, 0x11);
    r.m().pump(30000);
    emcy(r, 5, 0x0000, 0x00);
    r.m().pump(30000);
    ck_assert_msg(!r.m().halted(), "%s", r.m().halt_reason());
    ck_assert(r.m().all_enabled());
    const std::string ev = r.drain_events();
    ck_assert_msg(ev.find("emcy: node 5 EMCY 0x8120 CAN in error passive mode") != std::string::npos,
                  "%s", ev.c_str());
    ck_assert(ev.find("hold:") == std::string::npos);
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert_msg(arm.move_axis_deg(1, 10.0, err, sizeof err), "%s", err);
}
END_TEST

/* A node back from bus-off (EMCY 0x8140) stopped and holds on its own (it
 * lost communication): the others hold, named, until recover(). */
START_TEST(a_node_back_from_bus_off_holds_the_others)
{
    Rig r;
    up(r);
    emcy(r, 4, 0x8140, 0x11);
    r.m().pump(100000);
    ck_assert(r.m().halted());
    ck_assert_msg(std::string(r.m().halt_reason()).find("node 4 stopped on its own: EMCY 0x8140 "
                                                        "Recovered from bus-off") == 0,
                  "%s", r.m().halt_reason());
    for (auto &n : r.nodes)
        if (n->id != 4) ck_assert(n->drive == DriveState::quick_stop_active);
    char err[256] = {};
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(a_heartbeat_loss_heard_while_the_master_beats_holds_the_arm)
{
    /* the master was there: node 7 did not hear it, a bus problem */
    Rig r;
    up(r);
    emcy(r, 7, 0x8130, 0x10);
    r.m().pump(100000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(), "node 7 stopped on its own: EMCY 0x8130 Heartbeat "
                                          "error: quick stop, holding (0x6007)");
    char err[256] = {};
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(a_heartbeat_loss_after_the_masters_own_stall_is_taken_back)
{
    /* the master did not run for 1 s at rest: every node lost its heartbeat
     * and holds in quick stop active; on waking the master takes them back
     * at their actual positions */
    Rig r;
    up(r);
    r.bus.advance(1000000);
    for (auto &n : r.nodes) {
        n->drive = DriveState::quick_stop_active;
        emcy(r, n->id, 0x8130, 0x10);
    }
    for (auto &n : r.nodes) n->targets.clear();
    r.m().pump(300000);
    ck_assert_msg(!r.m().halted(), "%s", r.m().halt_reason());
    const std::string ev = r.drain_events();
    ck_assert_msg(ev.find("info: node 4 holds after the master's own silence (Heartbeat error: "
                          "quick stop, holding (0x6007)): taken back at its actual position") !=
                      std::string::npos,
                  "%s", ev.c_str());
    ck_assert(r.m().all_enabled());
    for (auto &n : r.nodes) {
        ck_assert(n->drive == DriveState::operation_enabled);
        for (int32_t t : n->targets) ck_assert_int_eq(t, n->position_mdeg);   /* no jump */
    }
}
END_TEST

START_TEST(quick_stop_active_on_its_own_without_an_emcy_holds_the_arm)
{
    /* its EMCY lost on the wire: two TPDOs saying quick stop active, which
     * the master did not ask for, hold the arm the same way */
    Rig r;
    up(r);
    can_frame f{};
    f.can_id = 0x180u + 5;
    f.can_dlc = 7;
    put_le(f.data, 0x0207, 2);   /* quick stop active, remote */
    f.data[2] = 8;
    put_le(&f.data[3], static_cast<uint32_t>(r.node(5).position_mdeg), 4);
    r.bus.inject(f);
    r.bus.inject(f);
    r.m().pump(30000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(),
                     "node 5 stopped on its own: quick stop active, no EMCY received");
}
END_TEST

START_TEST(an_unknown_emcy_code_is_reported_never_a_stop)
{
    Rig r;
    up(r);
    emcy(r, 3, 0x5A5A, 0x80);
    r.m().pump(50000);
    const std::string ev = r.drain_events();
    ck_assert_msg(ev.find("emcy: node 3 EMCY 0x5A5A: unknown EMCY code 0x5A5A") != std::string::npos,
                  "%s", ev.c_str());
    ck_assert(!r.m().halted());
    ck_assert(r.m().all_enabled());
}
END_TEST

START_TEST(a_statusword_fault_holds_the_others)
{
    Rig r;
    up(r);
    r.node(5).drive = DriveState::fault;   /* no EMCY: the TPDO tells */
    r.m().pump(500000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(), "node 5 fault: no error code received yet");
    for (auto &n : r.nodes)
        if (n->id != 5) {
            ck_assert(n->drive == DriveState::quick_stop_active);
            ck_assert_msg(held_since_quick_stop(*n), "node %u", n->id);
        }
    /* moves are refused with the reason until recover() */
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert(!arm.move_axis_deg(1, 10.0, err, sizeof err));
    ck_assert_str_eq(err, "refused: the arm is not running (node 5 fault: no error code received "
                          "yet)");
}
END_TEST

START_TEST(left_operational_needs_two_heartbeats)
{
    Rig r;
    up(r);
    r.bus.inject(heartbeat_frame(4, NmtState::preop));   /* one odd heartbeat */
    r.m().pump(50000);
    ck_assert(!r.m().halted());
    ck_assert_uint_eq(r.m().stats().hb_unconfirmed, 1);
    r.m().pump(300000);                                   /* node 4 says operational again */
    ck_assert(!r.m().halted());
    r.node(4).nmt = NmtState::preop;                      /* now it really left */
    r.m().pump(300000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(), "node 4 left operational (now pre-operational)");
    const std::string ev = r.drain_events();
    ck_assert(ev.find("hold: nodes 1 2 3 5 6 7 8 9 hold (quick stop active, powered): node 4 left "
                      "operational") != std::string::npos);
}
END_TEST

START_TEST(an_invalid_heartbeat_state_is_counted_and_ignored)
{
    Rig r;
    up(r);
    can_frame f = heartbeat_frame(6, NmtState::operational);
    f.data[0] = 0x13;
    r.bus.inject(f);
    r.m().pump(50000);
    ck_assert_uint_eq(r.m().stats().hb_invalid, 1);
    ck_assert(!r.m().halted());
    ck_assert(r.m().find(6)->nmt == NmtState::operational);
}
END_TEST

/* ---- recover() ------------------------------------------------------------------ */

START_TEST(recover_from_quick_stop_active)
{
    Rig r;
    up(r);
    r.m().quick_stop_all(0, "stop requested");
    r.m().pump(200000);
    for (auto &n : r.nodes) ck_assert(n->drive == DriveState::quick_stop_active);
    for (auto &n : r.nodes) n->targets.clear();
    char err[256] = {};
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(!r.m().halted());
    ck_assert(r.m().all_enabled());
    r.m().pump(200000);
    for (auto &n : r.nodes) {
        ck_assert(n->drive == DriveState::operation_enabled);
        ck_assert_uint_eq(n->controlwords.back(), 0x000F);
        /* transition 16 straight from quick stop active, no power-off */
        ck_assert_uint_eq(n->controlwords[n->controlwords.size() - 2], 0x0002);
        for (int32_t t : n->targets) ck_assert_int_eq(t, n->position_mdeg);   /* no jump */
    }
    jaco2::motion::Arm arm(r.m());
    ck_assert_msg(arm.move_axis_deg(1, 5.0, err, sizeof err), "%s", err);
}
END_TEST

START_TEST(recover_from_a_resettable_fault)
{
    Rig r;
    up(r);
    r.node(2).force_fault(r.bus, 0x7300, 0x81);
    r.m().pump(200000);
    ck_assert(r.m().halted());
    char err[256] = {};
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
    ck_assert(r.node(2).drive == DriveState::operation_enabled);
}
END_TEST

START_TEST(recover_names_the_node_that_stays_in_fault)
{
    Rig r;
    up(r);
    r.node(2).sticky_fault = true;
    r.node(2).force_fault(r.bus, 0x7300, 0x81);
    r.m().pump(200000);
    char err[256] = {};
    ck_assert(!r.m().recover(err, sizeof err));
    ck_assert_str_eq(err, "recover failed: node 2 stays in fault after 3 fault reset(s) (error "
                          "0x7300 Sensor fault (byte 3: the core's fault code))");
    /* the others hold again */
    ck_assert(r.m().halted());
    r.m().pump(200000);
    for (auto &n : r.nodes)
        if (n->id != 2) ck_assert(n->drive == DriveState::quick_stop_active);
}
END_TEST

START_TEST(recover_after_a_reboot_brings_up_again)
{
    Rig r;
    up(r);
    r.m().nmt(NmtCommand::reset_comm, 8);   /* as a second master would */
    r.m().pump(200000);
    ck_assert(r.m().halted());
    char err[256] = {};
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
    ck_assert(r.m().all_enabled());
}
END_TEST

/* ---- host exit, bring-up from holding drives ------------------------------------- */

START_TEST(host_exit_leaves_every_drive_holding)
{
    Rig r;
    up(r);
    r.m().quick_stop_all(0, "host exiting");
    r.m().pump(30000);
    for (auto &n : r.nodes) {
        ck_assert_uint_eq(n->controlwords.back(), 0x0002);
        ck_assert(n->drive == DriveState::quick_stop_active);
    }
    /* the master is gone: the nodes keep holding (0x605A = 6) */
    r.m().stop_cycle();
    r.bus.advance(2000000);
    for (auto &n : r.nodes) ck_assert(n->drive == DriveState::quick_stop_active);
}
END_TEST

START_TEST(a_one_shot_command_ends_with_the_arm_holding)
{
    /* what `jaco2-master-demo joint 2 150` does after its move */
    Rig r;
    up(r);
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert_msg(arm.move_axis_deg(2, 150.0, err, sizeof err), "%s", err);
    ck_assert_msg(arm.wait_done(60000000, err, sizeof err), "%s", err);
    char buf[512] = {};
    std::FILE *out = fmemopen(buf, sizeof buf, "w");
    ck_assert_ptr_nonnull(out);
    master_exit_holding(r.m(), "demo", out);
    std::fclose(out);
    ck_assert_msg(std::strstr(buf, "demo: the arm holds at 1: 0.0, 2: 150.0, 3: 180.0,") == buf,
                  "%s", buf);
    ck_assert(std::strstr(buf, " deg: drives powered in quick stop active; the next master takes "
                               "over with no jump\n") != nullptr);
    for (auto &n : r.nodes) {
        ck_assert_uint_eq(n->controlwords.back(), 0x0002);
        ck_assert(n->drive == DriveState::quick_stop_active);
    }
    ck_assert_int_eq(r.node(2).position_mdeg, 150000);
    /* the master is gone; joint 2 stays where it was put */
    r.m().stop_cycle();
    r.bus.advance(3000000);
    ck_assert_int_eq(r.node(2).position_mdeg, 150000);
    ck_assert(r.node(2).drive == DriveState::quick_stop_active);
}
END_TEST

START_TEST(bring_up_takes_over_holding_drives_without_a_jump)
{
    /* A previous host exited: the nodes run on, operational, in quick stop
     * active, each at its own position, with a stale enable in 0x6040 and a
     * stale target far away. */
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, false);
    int32_t pos = 120000;
    for (auto &n : r.nodes) {
        n->nmt = NmtState::operational;
        n->drive = DriveState::quick_stop_active;
        n->position_mdeg = pos;
        n->set(0x6040, 0, 0x000F);
        n->set(0x607A, 0, static_cast<uint32_t>(pos - 70000));
        pos += 7000;
    }
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    r.m().pump(300000);
    pos = 120000;
    for (auto &n : r.nodes) {
        ck_assert(n->drive == DriveState::operation_enabled);
        /* quick stop (hold) until enable operation: never off on the way */
        for (uint16_t c : n->controlwords)
            ck_assert_msg(c == 0x0002 || c == 0x000F, "node %u got 0x%04X", n->id, c);
        ck_assert(!n->targets.empty());
        for (int32_t t : n->targets) ck_assert_int_eq(t, pos);
        ck_assert_int_eq(n->position_mdeg, pos);
        pos += 7000;
    }
}
END_TEST

/* ---- robustness --------------------------------------------------------------- */

START_TEST(bring_up_survives_five_percent_frame_loss)
{
    /* 5 % of the frames lost in each direction, 100 seeds: at least 99
     * bring-ups succeed (issue 9). */
    int ok = 0;
    std::string fails;
    size_t dropped = 0;
    for (uint64_t seed = 1; seed <= 100; seed++) {
        Rig r;
        r.bus.drop_frames(50, seed * 7919);
        char err[256] = {};
        if (r.m().bring_up(err, sizeof err)) ok++;
        else fails += std::to_string(seed) + ": " + err + "\n";
        dropped += r.bus.dropped();
    }
    ck_assert_uint_gt(dropped, 1000);   /* the loss really happened */
    ck_assert_msg(ok >= 99, "%d of 100 bring-ups:\n%s", ok, fails.c_str());
    std::printf("bring-up at 5 %% frame loss: %d of 100 (%zu frames lost)\n", ok, dropped);
}
END_TEST

START_TEST(a_stalled_host_declares_no_node_lost)
{
    Rig r;
    up(r);
    /* the master does not run for 1 s; the nodes' heartbeats wait on the bus */
    r.bus.advance(1000000);
    r.m().pump(100000);
    std::vector<Event> ev;
    r.drain_events(&ev);
    bool info = false;
    for (auto &e : ev) {
        ck_assert_msg(e.type != EventType::node_lost, "%s", e.text);
        info = info || (e.type == EventType::info && std::strstr(e.text, "the master stalled for "
                                                                         "99"));
    }
    ck_assert(info);
    ck_assert_uint_eq(r.m().stats().host_stalls, 1);
    ck_assert_int_ge(r.m().stats().longest_stall_us, 990000);   /* 1 s - the 10 ms it was due in */
    /* at rest nothing was lost: the arm runs on */
    ck_assert(!r.m().halted());
    ck_assert(r.m().all_enabled());
    r.m().pump(1000000);
    for (auto &n : r.nodes) ck_assert(!r.m().find(n->id)->lost);
}
END_TEST

START_TEST(a_host_stall_during_a_move_cancels_it_and_holds)
{
    Rig r;
    up(r);
    jaco2::motion::Arm arm(r.m());
    char err[256] = {};
    ck_assert_msg(arm.move_axis_deg(1, 90.0, err, sizeof err), "%s", err);
    r.m().pump(300000);
    ck_assert(arm.moving());
    r.bus.advance(1000000);   /* stalled in the middle of the move */
    r.m().pump(100000);
    ck_assert(r.m().halted());
    ck_assert_msg(std::strstr(r.m().halt_reason(), "the SYNC cycle stopped for 99") ==
                          r.m().halt_reason() &&
                      std::strstr(r.m().halt_reason(), " ms during a move (the master stalled)"),
                  "%s", r.m().halt_reason());
    ck_assert(!arm.moving());
    const int32_t at = r.node(1).position_mdeg;
    r.m().pump(1000000);
    ck_assert_int_eq(r.node(1).position_mdeg, at);   /* no jump to where the move would be */
    ck_assert(r.node(1).drive == DriveState::quick_stop_active);
    ck_assert_msg(r.m().recover(err, sizeof err), "%s", err);
}
END_TEST

START_TEST(a_second_master_is_refused_before_bring_up)
{
    Rig r;
    OtherMaster other;
    r.bus.attach(other);
    char err[256] = {};
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert_str_eq(err, "another CANopen master is on the bus: heartbeat 0x77F (node 127) seen; "
                          "send the command through the running daemon: see `jaco2 --help`");
    /* it listened silently: nothing of ours went out, no node was touched */
    ck_assert_uint_eq(r.bus.sent_total(), 0);
}
END_TEST

START_TEST(a_second_master_while_running_holds_the_arm)
{
    Rig r;
    up(r);
    r.bus.inject(sync_frame());   /* a SYNC this master did not send */
    r.m().pump(50000);
    ck_assert(r.m().halted());
    ck_assert_str_eq(r.m().halt_reason(), "another CANopen master is on the bus: SYNC 0x080 seen");
    const std::string ev = r.drain_events();
    ck_assert(ev.find("hold: nodes 1 2 3 4 5 6 7 8 9 hold (quick stop active, powered): another "
                      "CANopen master") != std::string::npos);
    ck_assert_uint_ge(r.m().stats().foreign_master, 1);
}
END_TEST

START_TEST(command_timeout_is_written_at_bring_up)
{
    {
        Rig r;
        up(r);
        for (auto &n : r.nodes) ck_assert_uint_eq(n->get(0x2040, 0), 50);   /* 5 x 10 ms */
    }
    {
        MasterConfig cfg;
        cfg.sync_period_us = 20000;   /* 50 Hz: 5 periods = 100 ms */
        Rig r({1, 2}, true, cfg);
        up(r);
        for (auto &n : r.nodes) ck_assert_uint_eq(n->get(0x2040, 0), 100);
    }
    {
        MasterConfig cfg;
        cfg.sync_period_us = 4000;    /* 250 Hz: 20 ms, raised to 50 */
        cfg.count = 1;
        ck_assert_uint_eq(master_cmd_timeout_ms(cfg), 50);
        cfg.cmd_timeout_ms = 0;       /* off */
        ck_assert_uint_eq(master_cmd_timeout_ms(cfg), 0);
        cfg.cmd_timeout_ms = 70;
        ck_assert_uint_eq(master_cmd_timeout_ms(cfg), 70);
    }
}
END_TEST

/* ---- the frame budget ------------------------------------------------------------ */

START_TEST(exact_bits_of_the_known_frames)
{
    /* Bits in sending order, [x] a stuff bit (docs/simbus.md's notation).
     * SYNC 0x080, no data: SOF 0, id 00010000000, RTR/IDE/r0 000, DLC 0000;
     * CRC-15 = 0x1C05 = 001110000000101:
     *   0000100000[1]00000[1]00000[1]011100000[1]00101
     *   34 + 4 + 13 = 51 bits.
     * Host heartbeat 0x77F, data 05: id 11101111111, CRC 0x6068:
     *   0111011111[0]1100000[1]0100000[1]1011100000[1]01101000
     *   42 + 4 + 13 = 59 bits.
     * Node 1 heartbeat 0x701, data 05, CRC 0x4D0E:
     *   011100000[1]00100000[1]0100000[1]101100110100001110
     *   42 + 3 + 13 = 58 bits. */
    ck_assert_uint_eq(frame_wire_bits(sync_frame()), 51);
    ck_assert_uint_eq(frame_wire_bits(heartbeat_frame(kHostNodeId, NmtState::operational)), 59);
    ck_assert_uint_eq(frame_wire_bits(heartbeat_frame(1, NmtState::operational)), 58);
}
END_TEST

START_TEST(budget_of_the_default_map)
{
    /* PDOs at their worst-case stuffed length 55 + 10 n (n data bytes):
     *   RPDO1 6 bytes 115, TPDO1 7 bytes 125, TPDO2 8 bytes 135 -- every SYNC;
     *   TPDO3 7 bytes 125, TPDO4 6 bytes 115 -- every 10th: 24 per cycle;
     *   per node 375 + 24 = 399, nine nodes 3591; + the SYNC with its counter
     *   1..10 (0x1019 = 10, the types' period), exact: 59 58 58 58 58 59 59 58
     *   58 57 = 582 bits over the run, 58.2 a cycle: 3649.2 per cycle.
     * Heartbeats, exact (state 05), every 100 ms: nodes 1..9 58 58 58 58 59 59
     *   58 58 57 = 523, host 59: 582 bits per 100 ms = 5820 bit/s, 58.2 per
     *   10 ms cycle.
     * At 100 Hz: 3649.2 + 58.2 = 3707.4 bits per cycle = 37.074 % of 1 Mbit/s.
     * Highest rate within 90 %: (900000 - 5820) / 3649.2 = 245.0 -> 245 Hz. */
    MasterConfig cfg;
    FrameBudget b = frame_budget(cfg);
    ck_assert_double_eq_tol(b.bits_per_cycle, 3707.4, 1e-6);
    ck_assert_double_eq_tol(b.load_percent, 37.074, 1e-6);
    /* its heaviest cycle: 3615 bits of PDOs (TPDO3 and TPDO4 of type 10 spread
     * over the ten SYNCs of the counter's run) + the SYNC, 59: 3674 */
    ck_assert_double_eq_tol(b.heaviest_cycle_bits, 3674, 1e-6);
    ck_assert_uint_eq(b.max_rate_hz, 245);
    char err[256] = {};
    ck_assert(frame_budget_ok(cfg, err, sizeof err));
    /* 500 Hz with this map: 3649.2 + 5820 / 500 = 3660.84 bits -> 183.0 % */
    cfg.sync_period_us = 2000;
    cfg.pdo_map = &jaco2::od::kPdoMapDefault;
    ck_assert(!frame_budget_ok(cfg, err, sizeof err));
    ck_assert_str_eq(err, "the cycle needs 3661 bits = 183.0 % of 1 Mbit/s at 500 Hz; the highest "
                          "rate within 90 % is 245 Hz");
    /* picked by the rate, the fast map does not fit 500 Hz either (1970.175 +
     * 11.64 bits = 99.1 %, budget_of_the_fast_map) */
    cfg.pdo_map = nullptr;
    ck_assert(!frame_budget_ok(cfg, err, sizeof err));
    ck_assert_str_eq(err, "the cycle needs 1982 bits = 99.1 % of 1 Mbit/s at 500 Hz; the highest "
                          "rate within 90 % is 453 Hz");
    /* 1000 Hz: 1970.175 + 5.82 = 1975.995 bits -> 197.6 % */
    cfg.sync_period_us = 1000;
    ck_assert(!frame_budget_ok(cfg, err, sizeof err));
    ck_assert_str_eq(err, "the cycle needs 1976 bits = 197.6 % of 1 Mbit/s at 1000 Hz; the "
                          "highest rate within 90 % is 453 Hz");
    /* bring-up refuses it before touching the bus */
    Rig r({1, 2, 3, 4, 5, 6, 7, 8, 9}, true, cfg);
    ck_assert(!r.m().bring_up(err, sizeof err));
    ck_assert(std::strstr(err, "at 1000 Hz; the highest rate within 90 % is 453 Hz") != nullptr);
    ck_assert_uint_eq(r.bus.sent_total(), 0);
    /* 500 kbit/s halves the room */
    cfg.sync_period_us = 10000;
    cfg.bitrate_bps = 500000;
    b = frame_budget(cfg);
    ck_assert_double_eq_tol(b.load_percent, 74.148, 1e-6);
    ck_assert_uint_eq(b.max_rate_hz, 121);   /* (450000 - 5820) / 3649.2 = 121.7 */
}
END_TEST

START_TEST(budget_of_the_fast_map)
{
    /* The map for rates the standard one does not fit (firmware/od/jaco2_pdo.py):
     *   RPDO1 6 bytes 115, every 2nd SYNC: 57.5 per cycle;
     *   TPDO1 6 bytes 115, every SYNC; TPDO2 8 bytes 135, every 4th: 33.75;
     *   TPDO3 8 bytes 135 and TPDO4 6 bytes 115, every 40th: 3.375 + 2.875;
     *   per node 212.5, nine nodes 1912.5; + the SYNC with its counter 1..40
     *   (0x1019 = 40), exact: 2307 bits over the run, 57.675 a cycle:
     *   1970.175 per cycle.
     * At 400 Hz: + 5820 / 400 = 14.55 heartbeat bits = 1984.725 bits per
     *   cycle = 79.389 % of 1 Mbit/s; (900000 - 5820) / 1970.175 = 453.9 Hz. */
    MasterConfig cfg;
    cfg.sync_period_us = 2500;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &jaco2::od::kPdoMap_fast);
    FrameBudget b = frame_budget(cfg);
    ck_assert_ptr_eq(b.map, &jaco2::od::kPdoMap_fast);
    ck_assert_double_eq_tol(b.bits_per_cycle, 1984.725, 1e-6);
    ck_assert_double_eq_tol(b.load_percent, 79.389, 1e-6);
    ck_assert_uint_eq(b.max_rate_hz, 453);
    /* The heaviest cycle: the PDOs of types 2, 4 and 40 at the nodes' phases
     * (gen_od.py's sync_plan(), 0x180x sub 6) carry at most 2015 bits in one
     * cycle (counters 1 and 7), + the SYNC with counter 1, 59 bits: 2074 bits,
     * 83 % of a 2500 us period. All at the first SYNC of their type, the
     * first cycle would carry 9 x (115 + 115 + 135 + 135 + 115) + 51 = 5586:
     * more than two periods. */
    ck_assert_double_eq_tol(b.heaviest_cycle_bits, 2074, 1e-6);
    char err[256] = {};
    ck_assert(frame_budget_ok(cfg, err, sizeof err));
    /* the standard map up to where it fits (245 Hz: 89.8 %), the fast one above */
    cfg.sync_period_us = 4082;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &jaco2::od::kPdoMapDefault);
    cfg.sync_period_us = 4065;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &jaco2::od::kPdoMap_fast);
    /* fewer nodes: the standard map fits 400 Hz */
    cfg.sync_period_us = 2500;
    cfg.count = 4;
    ck_assert_ptr_eq(&master_pdo_set(cfg), &jaco2::od::kPdoMapDefault);
}
END_TEST

START_TEST(load_figure_is_wire_time)
{
    Rig r;
    up(r);
    r.m().pump(3000000);
    const double load = r.m().stats().bus_load_percent;
    /* what the master saw at 100 Hz: the exact lengths lie below the bound */
    ck_assert_msg(load > 25.0 && load < 37.1, "%f", load);
    /* frames read in a burst after a stall never count more than the wire */
    for (int k = 0; k < 3000; k++) {
        can_frame f{};
        f.can_id = 0x1F0;
        f.can_dlc = 8;
        r.bus.inject(f);
        if (k % 900 == 899) r.m().pump(1);
    }
    r.m().pump(2000000);
    ck_assert_double_le(r.m().stats().bus_load_percent, 100.0);
}
END_TEST

/* A position farther than the node can move since the last one is dropped (a
 * corrupted frame), but a real jump (a joint carried while it holds) is taken
 * once the time since covers it: the master must not lose a node's TPDO1 for
 * good (its statusword rides in it too). */
START_TEST(a_real_position_jump_is_taken_in_time)
{
    Rig r;
    up(r);
    r.m().quick_stop_all(0, "test");
    r.m().pump(100000);
    ck_assert_int_eq(r.m().node_at(1).position_mdeg, 180000);
    r.node(2).position_mdeg = 210000;   /* carried 30 deg */
    r.m().pump(20000);
    ck_assert_int_eq(r.m().node_at(1).position_mdeg, 180000);   /* not believed at once */
    ck_assert_uint_gt(r.m().stats().tpdo_implausible, 0);
    r.m().pump(1000000);   /* 6 rpm: 72 deg/s of reach after 1 s */
    ck_assert_int_eq(r.m().node_at(1).position_mdeg, 210000);
    r.node(2).drive = DriveState::fault;
    r.m().pump(100000);
    ck_assert(r.m().node_at(1).drive == DriveState::fault);   /* its statusword is read again */
}
END_TEST

static Suite *master_safety_suite(void)
{
    Suite *s = suite_create("master_safety");
    TCase *tc = tcase_create("safety");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, limit_emcys_never_stop_the_arm);
    tcase_add_test(tc, a_following_error_mid_move_holds_the_arm);
    tcase_add_test(tc, a_heartbeat_loss_mid_move_holds_the_arm);
    tcase_add_test(tc, command_and_rpdo_timeouts_are_reported_the_move_goes_on);
    tcase_add_test(tc, a_following_error_at_rest_holds_the_arm);
    tcase_add_test(tc, a_heartbeat_loss_heard_while_the_master_beats_holds_the_arm);
    tcase_add_test(tc, one_nodes_error_passive_is_reported_never_a_stop);
    tcase_add_test(tc, a_node_back_from_bus_off_holds_the_others);
    tcase_add_test(tc, a_heartbeat_loss_after_the_masters_own_stall_is_taken_back);
    tcase_add_test(tc, quick_stop_active_on_its_own_without_an_emcy_holds_the_arm);
    tcase_add_test(tc, an_unknown_emcy_code_is_reported_never_a_stop);
    tcase_add_test(tc, a_statusword_fault_holds_the_others);
    tcase_add_test(tc, left_operational_needs_two_heartbeats);
    tcase_add_test(tc, an_invalid_heartbeat_state_is_counted_and_ignored);
    tcase_add_test(tc, recover_from_quick_stop_active);
    tcase_add_test(tc, recover_from_a_resettable_fault);
    tcase_add_test(tc, recover_names_the_node_that_stays_in_fault);
    tcase_add_test(tc, recover_after_a_reboot_brings_up_again);
    tcase_add_test(tc, host_exit_leaves_every_drive_holding);
    tcase_add_test(tc, a_one_shot_command_ends_with_the_arm_holding);
    tcase_add_test(tc, bring_up_takes_over_holding_drives_without_a_jump);
    tcase_add_test(tc, bring_up_survives_five_percent_frame_loss);
    tcase_add_test(tc, a_stalled_host_declares_no_node_lost);
    tcase_add_test(tc, a_host_stall_during_a_move_cancels_it_and_holds);
    tcase_add_test(tc, a_second_master_is_refused_before_bring_up);
    tcase_add_test(tc, a_second_master_while_running_holds_the_arm);
    tcase_add_test(tc, command_timeout_is_written_at_bring_up);
    tcase_add_test(tc, exact_bits_of_the_known_frames);
    tcase_add_test(tc, budget_of_the_default_map);
    tcase_add_test(tc, budget_of_the_fast_map);
    tcase_add_test(tc, load_figure_is_wire_time);
    tcase_add_test(tc, a_real_position_jump_is_taken_in_time);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_safety_suite)
