/*
 * test_cli_args.cpp -- Check suite of the I/O-free parts of `jaco2`
 * (host/cli/cli.hpp): the subcommand table, the argument parser, the limits
 * message and the JSON.
 */
#include "canopen/args.h"
#include "canopen/master_cli.h"
#include "canopen/text.h"
#include "cli.hpp"
#include "unit.h"

#include <cstring>
#include <string>
#include <vector>

namespace cli = jaco2::cli;
namespace kin = jaco2::kin;

namespace {

/* Runs the parser on a space-free word list. */
bool parse(std::vector<std::string> words, cli::JointArgs &out, std::string &error,
           bool frames = true)
{
    std::vector<char *> argv;
    for (std::string &w : words) {
        argv.push_back(w.data());
    }
    argv.push_back(nullptr);
    return cli::parse_joint_args(static_cast<int>(words.size()), argv.data(), frames, out, error);
}

} // namespace

/* ck_assert_str_eq keeps its pointers past the full expression, so a
 * temporary std::string must be held first. */
#define ASSERT_STR(expr, want)                                                 \
    do {                                                                       \
        const std::string got_ = (expr);                                       \
        ck_assert_str_eq(got_.c_str(), want);                                  \
    } while (0)

START_TEST(table_lists_and_finds)
{
    ck_assert_ptr_nonnull(cli::find_command("fk"));
    ck_assert_ptr_nonnull(cli::find_command("gravity"));
    ck_assert_ptr_nonnull(cli::find_command("accel"));
    ck_assert_ptr_null(cli::find_command("fly"));
    ck_assert_ptr_null(cli::find_command(""));
    ASSERT_STR(cli::command_names(), "fk, gravity, accel, up, status, move, joint, reset, fingers, "
                                     "zero-torque, recover, telemetry, monitor, sdo, scan, plot");
    ck_assert_ptr_nonnull(cli::find_command("telemetry"));
    ck_assert_ptr_nonnull(cli::find_command("monitor"));
    for (std::size_t i = 0; i < cli::kNumCommands; ++i) {
        ck_assert(cli::kCommands[i].run != nullptr);
        ck_assert_int_gt(static_cast<int>(std::strlen(cli::kCommands[i].summary)), 0);
    }
}
END_TEST

START_TEST(numbers_strict)
{
    double v = 0.0;
    ck_assert(cli::parse_number("180", v) && v == 180.0);
    ck_assert(cli::parse_number("-10.5", v) && v == -10.5);
    ck_assert(cli::parse_number("1e2", v) && v == 100.0);
    ck_assert(!cli::parse_number("", v));
    ck_assert(!cli::parse_number("12x", v));
    ck_assert(!cli::parse_number("abc", v));
    ck_assert(!cli::parse_number("nan", v));
    ck_assert(!cli::parse_number("inf", v));
    ck_assert(!cli::parse_number("1e999", v));
    ck_assert(!cli::parse_number(" ", v));
    ck_assert(!cli::parse_number("1e-999", v));   /* out of range too */
    ck_assert(!cli::parse_number(nullptr, v));
    ck_assert(v == 100.0);                         /* untouched by every refusal */
}
END_TEST

/* The host has one number parser and one JSON string writer (canopen/text.h;
 * issue 14: master_cli, the daemon and the client each had their own, the
 * daemon's letting control characters through into its JSON lines). The
 * master's options take their numbers from the same parser. */
START_TEST(one_parser_and_one_json_writer)
{
    double v = 0.0;
    char err[200] = {};
    ck_assert(jaco2::canopen::master_option_value('s', "0.5", v, err, sizeof err) && v == 0.5);
    for (const char *bad : {"", "0.5x", "nan", "1e-999", " "}) {
        ck_assert_msg(!jaco2::canopen::master_option_value('s', bad, v, err, sizeof err), "%s", bad);
        ck_assert_msg(std::strstr(err, "--speed '") != nullptr && std::strstr(err, "expected (0, 1]"),
                      "%s", err);
        ck_assert(cli::parse_number(bad, v) == false);
    }
    ck_assert(jaco2::text::json_string("plain") == std::string("\"plain\""));
    ck_assert(jaco2::text::json_string("a\"b\\c") == std::string("\"a\\\"b\\\\c\""));
    ck_assert(jaco2::text::json_string("line\nnext\t\x01\x1f\x7f") ==
              std::string("\"line\\u000anext\\u0009\\u0001\\u001f\\u007f\""));
    ck_assert(jaco2::text::json_string("") == std::string("\"\""));
    ck_assert(jaco2::text::json_string("\xc2\xb0" "C") == std::string("\"\xc2\xb0" "C\""));  /* UTF-8 as it is */
}
END_TEST

START_TEST(parses_degrees_and_radians)
{
    cli::JointArgs a;
    std::string e;
    ck_assert_msg(parse({"fk", "--deg", "180", "270", "90", "180", "180", "0"}, a, e), "%s", e.c_str());
    ck_assert(a.have_angles && !a.frames && !a.ignore_limits && !a.help);
    ck_assert_double_eq_tol(a.q_arm_deg(1), 270.0, 1e-12);
    ck_assert_double_eq_tol(a.q_arm_rad(1), 1.5 * kin::kPi, 1e-12);
    ck_assert_msg(parse({"fk", "--frames", "--rad", "1", "2", "3", "-4", "5", "6", "--ignore-limits"},
                        a, e), "%s", e.c_str());
    ck_assert(a.frames && a.ignore_limits);
    ck_assert_double_eq_tol(a.q_arm_rad(3), -4.0, 1e-12);
    ck_assert_double_eq_tol(a.q_arm_deg(3), -4.0 * kin::kRadToDeg, 1e-9);
    ck_assert(parse({"fk", "--help"}, a, e) && a.help);
    ck_assert(parse({"fk", "-h", "garbage"}, a, e) && a.help);
}
END_TEST

START_TEST(bad_arguments_are_named)
{
    cli::JointArgs a;
    std::string e;
    ck_assert(!parse({"fk"}, a, e));
    ASSERT_STR(e, "missing joint angles (--deg Q1 .. Q6 or --rad Q1 .. Q6)");
    ck_assert(!parse({"fk", "--deg", "1", "2", "3", "4", "5"}, a, e));
    ASSERT_STR(e, "expected 6 joint angles after --deg, got 5");
    ck_assert(!parse({"fk", "--deg", "1", "2", "--frames"}, a, e));
    ASSERT_STR(e, "expected 6 joint angles after --deg, got 2");
    ck_assert(!parse({"fk", "--deg", "1", "2", "x3", "4", "5", "6"}, a, e));
    ASSERT_STR(e, "joint 3 angle 'x3' is not a finite number");
    ck_assert(!parse({"fk", "--deg", "1", "2", "3", "4", "5", "6", "7"}, a, e));
    ASSERT_STR(e, "unexpected number '7' (six angles follow --deg or --rad, no more)");
    ck_assert(!parse({"fk", "--deg", "1", "2", "3", "4", "5", "6", "--rad", "1", "2", "3", "4", "5", "6"},
                     a, e));
    ASSERT_STR(e, "joint angles given twice (one --deg or --rad only)");
    ck_assert(!parse({"fk", "--verbose", "--deg", "1", "2", "3", "4", "5", "6"}, a, e));
    ASSERT_STR(e, "unknown option '--verbose'");
    /* CLI11's empty-list tokens, which it would drop unseen */
    ck_assert(!parse({"fk", "--deg", "1", "2", "3", "4", "5", "6", "[]"}, a, e));
    ASSERT_STR(e, "unexpected argument '[]'");
    ck_assert(!parse({"fk", "--deg", "{}", "1", "2", "3", "4", "5", "6"}, a, e));
    ASSERT_STR(e, "unexpected argument '{}'");
    /* --frames only where the subcommand takes it. */
    ck_assert(!parse({"gravity", "--frames", "--deg", "1", "2", "3", "4", "5", "6"}, a, e, false));
    ASSERT_STR(e, "unknown option '--frames'");
}
END_TEST

START_TEST(limits_message_names_joint_and_range)
{
    const kin::Model m = kin::make_model();
    kin::Vector6d q;
    q << 180, 180, 180, 180, 180, 180;
    ASSERT_STR(cli::limits_message(m, q), "");
    q(1) = 20;
    ASSERT_STR(cli::limits_message(m, q),
                     "joint 2 at 20 deg is outside its software limits [50, 310] deg");
    q(1) = 180;
    q(2) = 345.5;
    ASSERT_STR(cli::limits_message(m, q),
                     "joint 3 at 345.5 deg is outside its software limits [19, 341] deg");
}
END_TEST

START_TEST(json_has_the_documented_fields)
{
    ASSERT_STR(cli::json_number(-0.0), "0");
    ASSERT_STR(cli::json_number(6.1e-17), "0");
    ASSERT_STR(cli::json_number(-2e-12), "-2e-12");
    ASSERT_STR(cli::json_number(0.41), "0.41");
    ASSERT_STR(cli::json_number(-9.5), "-9.5");
    const kin::Model m = kin::make_model();
    kin::Data d;
    kin::Vector6d q;
    q << 180, 270, 90, 180, 180, 0;
    kin::forward_kinematics(m, d, kin::rad_from_deg(q));
    const std::string j = cli::fk_json(d, false);
    ck_assert_msg(j.rfind("{\"position_m\": [0.41, 0.259514064606, 0.0840275175796], "
                          "\"quaternion_xyzw\": [", 0) == 0, "%s", j.c_str());
    ck_assert_msg(j.find("\"rotation\": [[") != std::string::npos, "%s", j.c_str());
    ck_assert_msg(j.find("frames") == std::string::npos, "%s", j.c_str());
    const std::string jf = cli::fk_json(d, true);
    std::size_t n = 0;
    for (std::size_t p = jf.find("position_m"); p != std::string::npos; p = jf.find("position_m", p + 1)) {
        ++n;
    }
    ck_assert_int_eq(static_cast<int>(n), 7); /* the tool and frames 1..6 */
    kin::gravity_torques(m, d);
    const std::string g = cli::gravity_json(d);
    ck_assert_msg(g.find("\"tau_g_Nm\": [0, -9.609536335") != std::string::npos, "%s", g.c_str());
}
END_TEST

START_TEST(od_addresses_and_values)
{
    uint16_t index = 0;
    uint8_t sub = 0, node = 0;
    std::string err;
    ck_assert(cli::parse_od_address("0x6064:0", index, sub, err) && index == 0x6064 && sub == 0);
    ck_assert(cli::parse_od_address("1018:2", index, sub, err) && index == 0x1018 && sub == 2);
    ck_assert(cli::parse_od_address("0x1018:0x04", index, sub, err) && sub == 4);
    ck_assert(cli::parse_od_address("1017", index, sub, err) && index == 0x1017 && sub == 0);
    ck_assert(!cli::parse_od_address("0x10000:0", index, sub, err));
    ck_assert(!cli::parse_od_address("0x1018:256", index, sub, err));
    ck_assert(!cli::parse_od_address(":1", index, sub, err));
    ck_assert(!cli::parse_od_address("-1:1", index, sub, err));
    ck_assert(cli::parse_node_id("9", node, err) && node == 9);
    ck_assert(!cli::parse_node_id("0", node, err) && !cli::parse_node_id("128", node, err));
    ck_assert(!cli::parse_node_id("1.5", node, err));
    /* the table holds what firmware/od/jaco2_od.py says */
    const jaco2::od::OdEntry *e = cli::od_find(0x1017, 0);
    ck_assert_ptr_nonnull(e);
    ck_assert_str_eq(e->unit, "ms");
    ck_assert_str_eq(e->access, "rw");
    ck_assert_ptr_null(cli::od_find(0x5000, 0));
    const uint8_t v[2] = {0x64, 0x00};
    ASSERT_STR(cli::od_value_text(e, v, 2), "100 ms (0x0064)");
    ASSERT_STR(cli::od_value_text(e, v, 1), "[1 byte: 64]"); /* a size the entry does not have */
    const uint8_t neg[4] = {0xFF, 0xFF, 0xFF, 0xFF};
    ASSERT_STR(cli::od_value_text(cli::od_find(0x6064, 0), neg, 4), "-1 0.001 deg");
    ASSERT_STR(cli::od_label(0x1018, 2), "0x1018:02 Identity object: Product code");
}
END_TEST

START_TEST(od_writes_checked)
{
    uint8_t buf[8];
    std::size_t len = 0;
    std::string err;
    const jaco2::od::OdEntry &hb = *cli::od_find(0x1017, 0);
    ck_assert(cli::od_encode(hb, -1, "0x1F4", buf, sizeof buf, len, err));
    ck_assert(len == 2 && buf[0] == 0xF4 && buf[1] == 0x01);
    ck_assert(!cli::od_encode(hb, -1, "65536", buf, sizeof buf, len, err));
    ck_assert_msg(err.find("0x06090031") != std::string::npos, "%s", err.c_str());
    ck_assert(!cli::od_encode(hb, -1, "-1", buf, sizeof buf, len, err));
    ck_assert_msg(err.find("0x06090032") != std::string::npos, "%s", err.c_str());
    ck_assert(!cli::od_encode(hb, -1, "1e3", buf, sizeof buf, len, err));
    ck_assert(!cli::od_encode(*cli::od_find(0x6041, 0), -1, "1", buf, sizeof buf, len, err));
    ck_assert_msg(err.find("0x06010002") != std::string::npos, "%s", err.c_str());
    /* 0x6080's range is the kind's speed cap */
    const jaco2::od::OdEntry &speed = *cli::od_find(0x6080, 0);
    ck_assert(cli::od_range_depends_on_kind(speed));
    ck_assert(!cli::od_range_depends_on_kind(hb));
    const int finger = cli::od_kind_of_product(3);
    ck_assert_int_eq(finger, 2);
    ck_assert_int_eq(cli::od_kind_of_product(99), -1);
    ck_assert(cli::od_encode(speed, finger, "100", buf, sizeof buf, len, err));
    ck_assert(!cli::od_encode(speed, cli::od_kind_of_product(1), "100", buf, sizeof buf, len, err));
    ck_assert(cli::od_parse_raw("C8 00", buf, sizeof buf, len, err) && len == 2 && buf[0] == 0xC8);
    ck_assert(!cli::od_parse_raw("C8 0", buf, sizeof buf, len, err));
    ck_assert(!cli::od_parse_raw("zz", buf, sizeof buf, len, err));
    ck_assert(!cli::od_parse_raw("", buf, sizeof buf, len, err));
    ck_assert(cli::od_read_refusal(0x1017, 0).empty());
    ck_assert(cli::od_read_refusal(0x2030, 0).find("0x06010001") != std::string::npos);
}
END_TEST

/* Runs the one option parser (canopen/args.h) on a word list. */
static jaco2::args::Result parse_words(jaco2::args::Parser &p, std::vector<std::string> words)
{
    std::vector<char *> argv;
    for (std::string &s : words) argv.push_back(s.data());
    argv.push_back(nullptr);
    return p.parse(static_cast<int>(words.size()), argv.data());
}

START_TEST(option_parser_both_forms)
{
    namespace args = jaco2::args;
    {
        args::Parser p;
        std::string bus;
        bool raw = false;
        double ms = 0;
        p.text("-b,--bus", bus);
        p.flag("--raw", raw);
        p.number("-S,--sdo-timeout", ms, args::Range{10, 60000, "ms"});
        ck_assert(parse_words(p, {"sdo", "read", "--bus=sim:/x", "-1", "--raw", "-bsim:/y", "-S", "20",
                                  "-.5", "--", "--z"}) == args::Result::go);
        ASSERT_STR(bus, "sim:/y"); /* the last one counts */
        ck_assert(raw && ms == 20.0);
        ck_assert_int_eq(p.occurrences("--bus"), 2);
        const std::vector<std::string> &op = p.operands(); /* read, -1, -0.5, --z */
        ck_assert_int_eq(static_cast<int>(op.size()), 4);
        ASSERT_STR(op[1], "-1");
        ASSERT_STR(op[3], "--z");
    }
    const struct {
        std::vector<std::string> words;
        const char *error;
    } bad[] = {
        {{"sdo", "--bus"}, "--bus needs a value: --bus VALUE or --bus=VALUE"},
        {{"sdo", "-b"}, "-b needs a value: -b VALUE or -bVALUE"},
        {{"sdo", "--bus", "--raw"}, "--bus needs a value (got '--raw', an option): --bus VALUE or --bus=VALUE"},
        {{"sdo", "--raw=1"}, "--raw takes no value"},
        {{"sdo", "--raw=1", "--raw"}, "--raw takes no value"}, /* not only the last one */
        {{"sdo", "--raw=", "--raw", "--raw"}, "--raw takes no value"},
        {{"sdo", "--fly=3"}, "unknown option '--fly'"},
        {{"sdo", "-x"}, "unknown option '-x'"},
        {{"sdo", "-S", "5"}, "--sdo-timeout '5': expected 10..60000 ms"},
        {{"sdo", "--sdo-timeout=1e9"}, "--sdo-timeout '1e9': expected 10..60000 ms"},
        {{"sdo", "--hb-timeout", "300"}, "--hb-timeout is now --heartbeat-timeout"},
    };
    for (const auto &c : bad) {
        args::Parser p;
        std::string bus;
        bool raw = false;
        double ms = 0, hb = 0;
        p.text("-b,--bus", bus);
        p.flag("--raw", raw);
        p.number("-S,--sdo-timeout", ms, args::Range{10, 60000, "ms"});
        p.number("-T,--heartbeat-timeout", hb, args::Range{150, 60000, "ms"});
        ck_assert(parse_words(p, c.words) == args::Result::error);
        ck_assert_msg(p.error() == c.error, "%s: %s", c.words[1].c_str(), p.error().c_str());
    }
    {
        args::Parser p;
        bool raw = false;
        p.flag("--raw", raw);
        ck_assert(parse_words(p, {"sdo", "x", "-h", "--fly"}) == args::Result::help);
    }
}
END_TEST

/* One parser parses again and again, each parse from nothing: what the one
 * before found (occurrences, a refusal, operands) does not carry over. */
START_TEST(option_parser_parses_again)
{
    namespace args = jaco2::args;
    args::Parser p;
    std::string bus;
    bool raw = false;
    std::vector<std::string> deg;
    p.text("-b,--bus", bus);
    p.flag("--raw", raw);
    p.values("--deg", deg);
    ck_assert(parse_words(p, {"sdo", "--raw=1", "--raw"}) == args::Result::error);
    ASSERT_STR(p.error(), "--raw takes no value");
    ck_assert(parse_words(p, {"sdo", "--raw", "--bus", "sim:/x", "--deg", "1", "2", "op"}) == args::Result::go);
    ck_assert(raw);
    ASSERT_STR(bus, "sim:/x");
    ck_assert_int_eq(static_cast<int>(deg.size()), 3); /* 1 2 op: every value up to the next option */
    ck_assert_int_eq(p.occurrences("--raw"), 1);
    raw = false;
    bus.clear();
    deg.clear();
    ck_assert(parse_words(p, {"sdo", "read"}) == args::Result::go);
    ck_assert(!raw && bus.empty() && deg.empty());
    ck_assert_int_eq(p.occurrences("--raw"), 0);
    ck_assert_int_eq(p.occurrences("--bus"), 0);
    ck_assert_int_eq(static_cast<int>(p.operands().size()), 1);
    ASSERT_STR(p.operands()[0], "read");
    ck_assert(parse_words(p, {"sdo", "-h"}) == args::Result::help);
    ck_assert(parse_words(p, {"sdo", "--fly"}) == args::Result::error);
    ASSERT_STR(p.error(), "unknown option '--fly'");
    ck_assert(parse_words(p, {"sdo", "--deg", "5"}) == args::Result::go);
    ck_assert_int_eq(static_cast<int>(deg.size()), 1);
    ck_assert(p.error().empty());
}
END_TEST

static Suite *cli_args_suite(void)
{
    Suite *s = suite_create("cli_args");
    TCase *tc = tcase_create("cli_args");
    tcase_add_test(tc, table_lists_and_finds);
    tcase_add_test(tc, numbers_strict);
    tcase_add_test(tc, one_parser_and_one_json_writer);
    tcase_add_test(tc, parses_degrees_and_radians);
    tcase_add_test(tc, bad_arguments_are_named);
    tcase_add_test(tc, limits_message_names_joint_and_range);
    tcase_add_test(tc, json_has_the_documented_fields);
    tcase_add_test(tc, od_addresses_and_values);
    tcase_add_test(tc, od_writes_checked);
    tcase_add_test(tc, option_parser_both_forms);
    tcase_add_test(tc, option_parser_parses_again);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(cli_args_suite)
