/*
 * test_telemetry.cpp -- Check suite of the I/O-free pieces of the command
 * line as a daemon's client (host/telemetry/client.hpp): what each arm
 * command asks of the daemon, the bus comparison, the JSON of a status and
 * of an event. The daemon path itself runs end to end in the suite
 * telemetry_cli_daemon (tests/telemetry/test_cli_daemon.py).
 */
#include "client.hpp"
#include "command_channel.hpp"
#include "unit.h"

#include <cstdlib>
#include <fstream>
#include <sys/stat.h>
#include <string>
#include <unistd.h>
#include <vector>

namespace tel = jaco2::telemetry;
using jaco2::arm_status_t;
using jaco2::command_t;
using jaco2::event_t;

namespace {

bool req(const std::string &sub, std::vector<std::string> ops, tel::Request &out)
{
    static const jaco2::kin::Model model = jaco2::kin::make_model();
    return tel::make_request(sub, ops, 1.0, model, out);
}

/* ck_assert_str_eq keeps its pointers past the full expression: hold the
 * strings first. */
void same(const std::string &got, const std::string &want)
{
    ck_assert_str_eq(got.c_str(), want.c_str());
}

bool has(const std::string &s, const char *part) { return s.find(part) != std::string::npos; }

}  // namespace

START_TEST(joint_and_finger_requests)
{
    tel::Request r;
    ck_assert(req("joint", {"2", "150"}, r));
    ck_assert(r.type == tel::Request::Type::command);
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_MOVE_JOINTS);
    for (int j = 0; j < 6; j++) ck_assert_int_eq(r.cmd.joint_mask[j], j == 1);
    ck_assert_double_eq(r.cmd.joint_target_deg[1], 150.0);
    ck_assert_double_eq(r.cmd.speed_fraction, 1.0);
    /* finger 2 at 3400 deg of its motor: 6800 deg per 18.9 mm */
    ck_assert(req("joint", {"8", "3400"}, r));
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_MOVE_FINGERS);
    ck_assert(!r.cmd.finger_mask[0] && r.cmd.finger_mask[1] && !r.cmd.finger_mask[2]);
    ck_assert_double_eq_tol(r.cmd.finger_target_mm[1], 9.45, 1e-12);
    ck_assert(req("move", {"170", "190", "170", "10", "-10", "170"}, r));
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_MOVE_JOINTS);
    for (int j = 0; j < 6; j++) ck_assert(r.cmd.joint_mask[j]);
    ck_assert_double_eq(r.cmd.joint_target_deg[4], -10.0);
    ck_assert(req("fingers", {"close"}, r));
    for (int f = 0; f < 3; f++) {
        ck_assert(r.cmd.finger_mask[f]);
        ck_assert_double_eq_tol(r.cmd.finger_target_mm[f], 18.9, 1e-12);
    }
    ck_assert(req("fingers", {"open"}, r));
    ck_assert_double_eq(r.cmd.finger_target_mm[0], 0.0);
}
END_TEST

START_TEST(other_requests_and_bad_operands)
{
    tel::Request r;
    ck_assert(req("recover", {}, r));
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_FAULT_RESET);
    ck_assert(req("reset", {}, r));
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_RESET_POSITION);
    ck_assert(req("zero-torque", {}, r));
    ck_assert_int_eq(r.cmd.kind, command_t::KIND_ZERO_TORQUE);
    ck_assert(req("status", {}, r) && r.type == tel::Request::Type::status);
    ck_assert(req("up", {}, r) && r.type == tel::Request::Type::up);
    /* what the master's own parser refuses: left to it */
    ck_assert(!req("joint", {"10", "1"}, r));
    ck_assert(!req("joint", {"0", "1"}, r));
    ck_assert(!req("joint", {"2.5", "1"}, r));
    ck_assert(!req("joint", {"2", "abc"}, r));
    ck_assert(!req("joint", {"2", "nan"}, r));
    ck_assert(!req("joint", {"2"}, r));
    ck_assert(!req("move", {"1", "2", "3", "4", "5"}, r));
    ck_assert(!req("fingers", {"ajar"}, r));
    ck_assert(!req("reset", {"now"}, r));
    ck_assert(!req("status", {"x"}, r));
    ck_assert(!req("fly", {}, r));
}
END_TEST

START_TEST(bus_specs_compare_resolved)
{
    same(tel::canonical_bus("socketcan:vcan0"), "socketcan:vcan0");
    same(tel::canonical_bus("sim:/nonexistent/jaco2.bus"), "sim:/nonexistent/jaco2.bus");
    char cwd[4096];
    ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
    same(tel::canonical_bus("sim:."), (std::string("sim:") + cwd));
    same(tel::canonical_bus("sim:./"), tel::canonical_bus("sim:."));
}
END_TEST

START_TEST(event_and_status_json)
{
    same(tel::event_kind_name(event_t::KIND_ACCEPTED), "accepted");
    same(tel::event_kind_name(event_t::KIND_DONE), "done");
    same(tel::event_kind_name(event_t::KIND_FAILED), "failed");
    same(tel::event_kind_name(event_t::KIND_REFUSED), "refused");
    same(tel::event_kind_name(99), "kind 99");

    event_t e{};
    e.utime = 5;
    e.clock_us = 7;
    e.kind = event_t::KIND_REFUSED;
    e.command_seq = 42;
    e.run_id = -1;
    e.text = "refused: \"x\"";
    const std::string j = tel::event_json(e);
    ck_assert_msg(j == "{\"utime\": 5, \"event\": \"refused\", \"node\": 0, \"code\": 0, "
                       "\"clock_us\": 7, \"command_seq\": 42, \"run_id\": \"ffffffffffffffff\", "
                       "\"text\": \"refused: \\\"x\\\"\"}",
                  "%s", j.c_str());

    arm_status_t s{};
    s.host_pid = 77;
    s.host_bus = "sim:/tmp/b";
    s.host_accepts_commands = true;
    s.run_id = 0x2a;
    s.node_pdo_age_us[1] = 7000;
    s.node_can_state[1] = arm_status_t::CAN_STATE_ERROR_PASSIVE;
    s.node_bus_off_count[1] = 3;
    for (int i = 0; i < 6; i++) s.joint_drive_state[i] = arm_status_t::DRIVE_STATE_OPERATION_ENABLED;
    for (int i = 0; i < 3; i++) s.finger_drive_state[i] = arm_status_t::DRIVE_STATE_QUICK_STOP_ACTIVE;
    for (int i = 0; i < 9; i++) s.node_nmt_state[i] = arm_status_t::NMT_OPERATIONAL;
    s.node_nmt_state[8] = arm_status_t::NMT_LOST;
    s.finger_drive_state[2] = arm_status_t::DRIVE_STATE_UNKNOWN;
    s.joint_position_deg[1] = 150.25;
    ck_assert_int_eq(tel::drives_enabled(s), 6);
    const std::string st = tel::status_json(s);
    ck_assert_msg(has(st, "{\"daemon\": {\"pid\": 77, \"bus\": \"sim:/tmp/b\", \"accepts_commands\": true, "
                          "\"run_id\": \"000000000000002a\""),
                  "%s", st.c_str());
    ck_assert_msg(has(st, "\"pdo_age_us\": 7000, \"can\": \"error passive\", \"bus_offs\": 3"), "%s",
                  st.c_str());
    ck_assert_msg(has(st, "\"node\": 2, \"name\": \"joint 2\", \"nmt\": \"operational\", "
                          "\"drive\": \"operation enabled\", \"statusword\": 0, \"position_deg\": 150.250"),
                  "%s", st.c_str());
    ck_assert_msg(has(st, "\"name\": \"finger 1\", \"nmt\": \"operational\", \"drive\": \"quick stop active\""),
                  "%s", st.c_str());
    ck_assert_msg(has(st, "\"name\": \"finger 3\", \"nmt\": \"lost\", \"drive\": \"unknown\""), "%s", st.c_str());
    ck_assert_msg(has(st, "\"drives_enabled\": 6}"), "%s", st.c_str());
}
END_TEST

/* The daemon's own command channel (issue 14: a fault reset over LCM
 * re-enabled the arm from any local sender): a fresh random name in a file
 * of mode 0600 in a directory of mode 0700, read back as written; a file or
 * directory others can read is refused by name. */
START_TEST(command_channel_is_private)
{
    char dir[] = "/tmp/cmdch.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    ck_assert_int_eq(setenv("XDG_RUNTIME_DIR", dir, 1), 0);
    const int32_t pid = 4242;
    const std::string file = tel::command_channel_file(pid);
    const std::string want = std::string(dir) + "/jaco2/telemetry-4242.channel";
    ck_assert_str_eq(file.c_str(), want.c_str());
    std::string a, b, err;
    ck_assert_msg(tel::create_command_channel(pid, a, err), "%s", err.c_str());
    ck_assert_msg(tel::command_channel_ok(a), "%s", a.c_str());
    ck_assert(a != tel::kChannelCommand);
    struct stat st {};
    ck_assert_int_eq(stat(file.c_str(), &st), 0);
    ck_assert_uint_eq(st.st_mode & 0777u, 0600u);
    ck_assert_int_eq(stat((std::string(dir) + "/jaco2").c_str(), &st), 0);
    ck_assert_uint_eq(st.st_mode & 0777u, 0700u);
    ck_assert_msg(tel::read_command_channel(pid, b, err), "%s", err.c_str());
    ck_assert_str_eq(a.c_str(), b.c_str());
    /* a second run draws another name, replacing the file */
    ck_assert(tel::create_command_channel(pid, b, err));
    ck_assert(a != b);
    /* readable by others: refused */
    ck_assert_int_eq(chmod(file.c_str(), 0644), 0);
    ck_assert(!tel::read_command_channel(pid, b, err));
    ck_assert_msg(err.find("it must be mode 0600") != std::string::npos, "%s", err.c_str());
    ck_assert_int_eq(chmod(file.c_str(), 0600), 0);
    { std::ofstream(file) << "JACO2_COMMAND\n"; }
    ck_assert(!tel::read_command_channel(pid, b, err));
    ck_assert_msg(err.find("holds no command channel") != std::string::npos, "%s", err.c_str());
    ck_assert_int_eq(chmod((std::string(dir) + "/jaco2").c_str(), 0755), 0);
    ck_assert(!tel::create_command_channel(pid, b, err));
    ck_assert_msg(err.find("not a directory of mode 0700") != std::string::npos, "%s", err.c_str());
    ck_assert(!tel::command_channel_ok("JACO2_COMMAND_0123456789abcdef0123456789ABCDEF"));
    tel::remove_command_channel(pid);
    ck_assert_int_ne(stat(file.c_str(), &st), 0);
    ck_assert_int_eq(rmdir((std::string(dir) + "/jaco2").c_str()), 0);
    ck_assert_int_eq(rmdir(dir), 0);
    unsetenv("XDG_RUNTIME_DIR");
}
END_TEST

/* Run ids (issue 12): drawn, never 0, printed as 16 hex digits and parsed
 * back; the daemon's rule for a command's run id (issue 14: a recover from
 * any local sender re-enabled the arm). */
START_TEST(run_ids_and_the_command_rule)
{
    const int64_t a = tel::new_run_id(), b = tel::new_run_id();
    ck_assert(a != 0 && b != 0 && a != b);
    int64_t v = 0;
    ck_assert(tel::parse_run_id(tel::run_id_text(a).c_str(), v) && v == a);
    ck_assert(tel::parse_run_id("0xFEDCBA9876543210", v) && v == static_cast<int64_t>(0xFEDCBA9876543210ull));
    same(tel::run_id_text(v), "fedcba9876543210");
    ck_assert(tel::parse_run_id("1", v) && v == 1);
    for (const char *bad : {"", "0", "0x", "00000", "12345678901234567", "12g4", "-1", " 1"})
        ck_assert_msg(!tel::parse_run_id(bad, v), "%s", bad);
    ck_assert_int_eq(setenv("JACO2_RUN_ID", "beef", 1), 0);
    std::string err;
    ck_assert(tel::run_id_for_daemon(v, err) && v == 0xbeef);
    ck_assert_int_eq(setenv("JACO2_RUN_ID", "nope", 1), 0);
    ck_assert(!tel::run_id_for_daemon(v, err) && has(err, "$JACO2_RUN_ID 'nope'"));
    unsetenv("JACO2_RUN_ID");
    ck_assert(tel::run_id_for_daemon(v, err) && v != 0);

    const int64_t run = 0x1234;
    command_t c{};
    for (int8_t kind : {command_t::KIND_MOVE_JOINTS, command_t::KIND_FAULT_RESET, command_t::KIND_STOP}) {
        c.kind = kind;
        c.run_id = run;
        same(tel::check_run_id(c, run), "");
        c.run_id = run + 1;
        ck_assert_msg(has(tel::check_run_id(c, run), "it is for run 0000000000001235, and this daemon "
                                                     "is run 0000000000001234"),
                      "%s", tel::check_run_id(c, run).c_str());
        c.run_id = 0; /* none: a stop only */
        ck_assert_int_eq(tel::check_run_id(c, run).empty(), kind == command_t::KIND_STOP);
    }
    c.kind = command_t::KIND_FAULT_RESET;
    ck_assert_msg(has(tel::check_run_id(c, run), "carries no run id (0), and only a stop may come"),
                  "%s", tel::check_run_id(c, run).c_str());
}
END_TEST

/* The CAN controller state as the host sees it (issue 14 item 2, issue 12):
 * from the node's EMCYs, bus-off inferred from silence while error passive. */
START_TEST(can_state_from_emcy)
{
    namespace emcy = jaco2::od::emcy;
    tel::CanStateTracker t;
    jaco2::canopen::NodeState n;
    const uint8_t none[5] = {}, two[5] = {2, 0, 0, 0, 0};
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_ACTIVE);
    t.on_emcy(1, emcy::can_passive, 0x11, none);
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_PASSIVE);
    ck_assert_int_eq(t.update(2, n), arm_status_t::CAN_STATE_ERROR_ACTIVE); /* only that node */
    /* an error reset while another communication error stands: still passive */
    t.on_emcy(1, emcy::none, 0x11, none);
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_PASSIVE);
    n.lost = true; /* silent while passive: bus-off */
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_BUS_OFF);
    n.lost = false;
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_PASSIVE);
    t.on_emcy(1, emcy::bus_off_recovered, 0x11, two);
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_ACTIVE);
    ck_assert_int_eq(t.bus_offs(1), 2);
    t.on_emcy(1, emcy::bus_off_recovered, 0x11, none); /* no count given: one */
    ck_assert_int_eq(t.bus_offs(1), 3);
    t.on_emcy(1, emcy::can_passive, 0x11, none);
    t.on_emcy(1, emcy::none, 0x01, none); /* error active again */
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_ACTIVE);
    t.on_emcy(1, emcy::can_passive, 0x11, none);
    t.on_bootup(1);
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_ACTIVE);
    n.lost = true; /* lost while error active: no bus-off is claimed */
    ck_assert_int_eq(t.update(1, n), arm_status_t::CAN_STATE_ERROR_ACTIVE);
    same(tel::can_state_name(arm_status_t::CAN_STATE_BUS_OFF), "bus-off");
    same(tel::can_state_name(9), "unknown");
}
END_TEST

static Suite *telemetry_client_suite(void)
{
    Suite *s = suite_create("telemetry_client");
    TCase *tc = tcase_create("telemetry_client");
    tcase_add_test(tc, joint_and_finger_requests);
    tcase_add_test(tc, other_requests_and_bad_operands);
    tcase_add_test(tc, bus_specs_compare_resolved);
    tcase_add_test(tc, event_and_status_json);
    tcase_add_test(tc, command_channel_is_private);
    tcase_add_test(tc, run_ids_and_the_command_rule);
    tcase_add_test(tc, can_state_from_emcy);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(telemetry_client_suite)
