/* master_cli.cpp -- bring-up, moves, status and torque zero from the command line. */
#include "master_cli.h"

#include "args.h"
#include "arm.h"
#include "canbus_bus.h"
#include "canbus.h" // CANBUS_SPEC_FORMS
#include "master.h"
#include "text.h"
#include "jaco2_units.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace jaco2::canopen {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage(const char *prog, std::FILE *out)
{
    /* under `jaco2 CMD --help` (prog "jaco2 CMD"): the options come before or
     * after the arguments, and the examples are jaco2's */
    const bool jaco2 = std::strncmp(prog, "jaco2 ", 6) == 0;
    if (jaco2)
        std::fprintf(out, "Usage: jaco2 COMMAND [ARGS] [options]   (options before or after)\n");
    else
        std::fprintf(out, "Usage: %s [options] COMMAND [ARGS] [options]\n", prog);
    std::fprintf(out,
                 "\n"
                 "The CANopen master of the JACO2 arm: brings the nine nodes up (boot-up,\n"
                 "device type and identity checks, heartbeats, PDOs, CiA 402 to operation\n"
                 "enabled in CSP), runs the SYNC cycle, then carries out COMMAND.\n"
                 "Events and results are JSON lines on stdout.\n"
                 "\n"
                 "Commands:\n"
                 "  up                    bring up and hold (until --hold runs out or Ctrl-C)\n"
                 "  status                bring up, print every node's state, stop\n"
                 "  move Q1 Q2 Q3 Q4 Q5 Q6   move the joints to these angles (deg)\n"
                 "  joint N DEG           move joint N (1-6) or finger N (7-9) to DEG\n"
                 "  reset                 joints to the reset position (180 deg)\n"
                 "  fingers open|close\n"
                 "  zero-torque           the torque-sensor zero procedure\n"
                 "\n"
                 "Options:\n"
                 "  -b, --bus SPEC        " CANBUS_SPEC_FORMS "\n"
                 "                        (default socketcan:vcan0)\n"
                 "  -r, --rate HZ         SYNC rate (default 100)\n"
                 "  -n, --nodes N         nodes 1..N (default 9)\n"
                 "  -s, --speed F         cruise at F (0..1] of every speed cap (default 0.95)\n"
                 "  -T, --heartbeat-timeout MS\n"
                 "                        a node is lost after MS without heartbeat (default 350)\n"
                 "  -S, --sdo-timeout MS  SDO answer timeout (default 200)\n"
                 "  -W, --host-watch MS   nodes stop and hold after MS without the host's\n"
                 "                        heartbeat (their 0x1016; default 500)\n"
                 "  -C, --cmd-timeout MS  nodes stop and hold after MS without a new command\n"
                 "                        (their 0x2040; 0 = off; default 5 SYNC periods,\n"
                 "                        at least 50)\n"
                 "  -H, --hold SEC        keep the cycle running SEC seconds after the command\n"
                 "                        (default 0; `up` holds until Ctrl-C when not given)\n"
                 "      --clock real|lockstep\n"
                 "                        lockstep: a participant of the simulated bus's lockstep\n"
                 "                        clock (client \"host\"), on its virtual time (sim:PATH)\n"
                 "  -h, --help            this text\n"
                 "\n"
                 "A rate whose cycle needs more than 90 %% of the bus is refused, with the\n"
                 "highest rate that fits. On exit every drive is left in quick stop active:\n"
                 "stopped, powered, holding; the next master takes over without a jump.\n"
                 "\n"
                 "Examples:\n");
    if (jaco2)
        std::fprintf(out, "  jaco2 up --bus socketcan:vcan0\n"
                          "  jaco2 move 180 180 180 0 0 180 -b sim:/tmp/jaco2-bus.sock\n"
                          "  jaco2 joint 2 120 --hold 1 --bus sim:/tmp/jaco2-bus.sock\n");
    else
        std::fprintf(out, "  %s --bus socketcan:vcan0 up\n"
                          "  %s -b sim:/tmp/jaco2-bus.sock move 180 180 180 0 0 180\n"
                          "  %s --hold 1 joint 2 120\n",
                     prog, prog, prog);
}

/* The JSON event line of every jaco2 command (docs/telemetry.md, "Events"):
 * utime on the wall clock (microseconds since the epoch, as LCM's), event,
 * node, code, then what this kind of event adds; here the master's own clock
 * (clock_us: monotonic, or the bus's time in lockstep) and the EMCY's error
 * register. */
void print_event(const Event &e, void *)
{
    const auto wall = std::chrono::duration_cast<std::chrono::microseconds>(
        std::chrono::system_clock::now().time_since_epoch());
    std::printf("{\"utime\": %lld, \"event\": \"%s\", \"node\": %u, \"code\": %u, "
                "\"clock_us\": %lld, \"error_register\": %u, \"text\": ",
                static_cast<long long>(wall.count()), event_type_text(e.type), e.node, e.code,
                static_cast<long long>(e.time_us), e.error_register);
    std::printf("%s}\n", jaco2::text::json_string(e.text).c_str());
    std::fflush(stdout);
}

void print_status(const Master &m)
{
    std::printf("{\"status\": [");
    for (size_t i = 0; i < m.node_count(); i++) {
        const NodeState &n = m.node_at(i);
        std::printf("%s{\"node\": %u, \"nmt\": \"%s\", \"drive\": \"%s\", \"statusword\": %u, "
                    "\"mode\": %d, \"target_deg\": %.3f, \"position_deg\": %.3f, \"velocity_deg_s\": %.3f, "
                    "\"current_permille\": %d, \"torque_permille\": %d, \"temperature_C\": %.1f, "
                    "\"derated_cap_permille\": %u, \"error_code\": %u, \"lost\": %s}",
                    i ? ", " : "", n.id, nmt_state_text(n.nmt), drive_state_text(n.drive),
                    n.statusword, n.mode_display, n.target_mdeg * units::deg.factor,
                    n.position_mdeg * units::deg.factor, n.velocity_mdeg_s * units::deg_s.factor,
                    n.current_permille, n.torque_permille, n.temperature_dC * units::degC.factor,
                    n.derated_cap_permille, n.error_code,
                    n.lost ? "true" : "false");
    }
    const MasterStats &s = m.stats();
    std::printf("], \"sync_sent\": %u, \"frames_rx\": %u, \"frames_tx\": %u, \"cycles_late\": %u, "
                "\"max_sync_lateness_us\": %lld, \"sdo_retries\": %u, \"host_stalls\": %u, "
                "\"bus_load_percent\": %.1f, \"halted\": %s}\n",
                s.sync_sent, s.frames_rx, s.frames_tx, s.cycles_late,
                static_cast<long long>(s.max_sync_lateness_us), s.sdo_retries, s.host_stalls,
                s.bus_load_percent, m.halted() ? "true" : "false");
    std::fflush(stdout);
}

/* Keeps the cycle running for sec seconds (sec < 0: until a signal). */
void hold(Master &m, double sec)
{
    const int64_t end = sec < 0 ? INT64_MAX : m.clock().now_us() + static_cast<int64_t>(sec * 1e6);
    while (!g_stop && m.clock().now_us() < end) m.pump(100000);
}

/* The numeric options' ranges, by letter; every value is checked here,
 * before it becomes a time or a count. */
struct NumericOption {
    int letter;
    const char *name;
    args::Range range;
};
const NumericOption kNumeric[] = {
    {'r', "--rate", {1, 1000, "Hz"}},
    {'n', "--nodes", {1, 9, "nodes", false, false, true}},
    {'H', "--hold", {0, kMaxHoldS, "s"}},
    {'s', "--speed", {0, 1, "of every speed cap", true}},
    {'T', "--heartbeat-timeout", {150, 60000, "ms", false, false, false, " (the nodes beat every 100 ms)"}},
    {'S', "--sdo-timeout", {10, 60000, "ms"}},
    {'W', "--host-watch", {200, 60000, "ms", false, false, false, " (the host beats every 100 ms)"}},
    {'C', "--cmd-timeout", {10, 60000, "ms", false, true, true}},
};

}  // namespace

const MasterOption kMasterOptions[] = {
    {'b', "-b,--bus", "--bus"},
    {'r', "-r,--rate", "--rate"},
    {'n', "-n,--nodes", "--nodes"},
    {'H', "-H,--hold", "--hold"},
    {'s', "-s,--speed", "--speed"},
    {'T', "-T,--heartbeat-timeout", "--heartbeat-timeout"},
    {'S', "-S,--sdo-timeout", "--sdo-timeout"},
    {'W', "-W,--host-watch", "--host-watch"},
    {'C', "-C,--cmd-timeout", "--cmd-timeout"},
    {'K', "--clock", "--clock"},
};
const std::size_t kNumMasterOptions = sizeof kMasterOptions / sizeof kMasterOptions[0];

bool master_option_value(int letter, const char *text, double &value, char *err, std::size_t errlen)
{
    if (text == nullptr) text = "";
    if (letter == 'K') {
        if (std::strcmp(text, "lockstep") != 0 && std::strcmp(text, "real") != 0) {
            std::snprintf(err, errlen, "--clock '%s': expected real or lockstep", text);
            return false;
        }
        value = std::strcmp(text, "lockstep") == 0 ? 1 : 0;
        return true;
    }
    for (const NumericOption &o : kNumeric) {
        if (o.letter != letter) continue;
        std::string why;
        if (args::check_number(o.name, text, o.range, value, why)) return true;
        std::snprintf(err, errlen, "%s", why.c_str());
        return false;
    }
    std::snprintf(err, errlen, "-%c: not an option of the master", letter);
    return false;
}

args::Parser::Check master_option_check(int letter, double &out)
{
    return [letter, &out](const std::string &text, std::string &err) {
        char why[320];
        if (master_option_value(letter, text.c_str(), out, why, sizeof why)) return true;
        err = why;
        return false;
    };
}

namespace {

/* What the command line asks for, checked before the bus is touched. */
struct CliConfig {
    const char *prog = "jaco2-master-demo";
    std::string bus_spec_text = "socketcan:vcan0";
    const char *bus_spec = "";    /* bus_spec_text's, once parsed */
    double rate = 100, hold_s = NAN;
    long nodes = 9;
    bool lockstep = false;
    double speed = 0.95, hb_timeout_ms = 350, sdo_timeout_ms = 200, watch_ms = 500;
    double cmd_timeout_ms = -1;   /* the master's default */
    const char *cmd = "";
    double q[6] = {};             /* move */
    long joint_id = 0;            /* joint */
    double joint_deg = 0;
    bool close = false;           /* fingers */
};

/* The options into cfg, the command and its arguments into words. -1: go
 * on; otherwise the exit status (0 after --help). */
int parse_options(int argc, char **argv, CliConfig &cfg, std::vector<std::string> &words)
{
    args::Parser p;
    std::string bus = cfg.bus_spec_text;
    double v[kNumMasterOptions] = {};
    std::string text[kNumMasterOptions];
    for (std::size_t i = 0; i < kNumMasterOptions; i++) {
        const MasterOption &o = kMasterOptions[i];
        if (o.letter == 'b') p.text(o.names, bus);
        else p.text(o.names, text[i], master_option_check(o.letter, v[i]));
    }
    const int rc = p.parse_or_help(cfg.prog, argc, argv, [&cfg] { usage(cfg.prog, stdout); });
    if (rc >= 0) return rc;
    cfg.bus_spec_text = bus;
    for (std::size_t i = 0; i < kNumMasterOptions; i++) {
        if (!p.given(kMasterOptions[i].name) || kMasterOptions[i].letter == 'b') continue;
        switch (kMasterOptions[i].letter) {
        case 'r': cfg.rate = v[i]; break;
        case 'n': cfg.nodes = static_cast<long>(v[i]); break;
        case 'H': cfg.hold_s = v[i]; break;
        case 's': cfg.speed = v[i]; break;
        case 'T': cfg.hb_timeout_ms = v[i]; break;
        case 'S': cfg.sdo_timeout_ms = v[i]; break;
        case 'W': cfg.watch_ms = v[i]; break;
        case 'C': cfg.cmd_timeout_ms = v[i]; break;
        case 'K': cfg.lockstep = v[i] != 0; break;
        default: break;
        }
    }
    words = p.operands();
    if (words.empty()) {
        std::fprintf(stderr, "%s: missing COMMAND: up, status, move, joint, reset, fingers or "
                             "zero-torque (%s --help)\n", cfg.prog, cfg.prog);
        return 1;
    }
    return -1;
}

/* The command and its arguments into cfg: true, or false with the problem
 * printed. */
bool parse_command(const char *prog, const std::vector<std::string> &words, CliConfig &cfg)
{
    const char *cmd = cfg.cmd;
    const int nargs = static_cast<int>(words.size()) - 1;
    std::vector<const char *> argp;
    for (std::size_t i = 1; i < words.size(); i++) argp.push_back(words[i].c_str());
    const char *const *args = argp.data();
    if (!std::strcmp(cmd, "move")) {
        if (nargs != 6) {
            std::fprintf(stderr, "%s: move needs six angles in degrees (move 180 180 180 180 180 180; %s --help)\n", prog, prog);
            return false;
        }
        for (int i = 0; i < 6; i++)
            if (!jaco2::text::parse_number(args[i], cfg.q[i])) {
                std::fprintf(stderr, "%s: move: '%s' is not an angle (a number of degrees)\n", prog, args[i]);
                return false;
            }
    } else if (!std::strcmp(cmd, "joint")) {
        double id = 0;
        if (nargs != 2 || !jaco2::text::parse_number(args[0], id) || id < 1 || id > 9 || id != std::floor(id) ||
            !jaco2::text::parse_number(args[1], cfg.joint_deg)) {
            std::fprintf(stderr, "%s: joint needs N (1-9) and an angle in degrees (joint 2 150; %s --help)\n", prog, prog);
            return false;
        }
        cfg.joint_id = static_cast<long>(id);
    } else if (!std::strcmp(cmd, "fingers")) {
        if (nargs != 1 || (std::strcmp(args[0], "open") && std::strcmp(args[0], "close"))) {
            std::fprintf(stderr, "%s: fingers needs open or close (fingers open)\n", prog);
            return false;
        }
        cfg.close = !std::strcmp(args[0], "close");
    } else if (std::strcmp(cmd, "up") && std::strcmp(cmd, "status") && std::strcmp(cmd, "reset") &&
               std::strcmp(cmd, "zero-torque")) {
        std::fprintf(stderr, "%s: unknown command '%s': expected up, status, move, joint, reset, "
                             "fingers or zero-torque (%s --help)\n", prog, cmd, prog);
        return false;
    } else if (nargs != 0) {
        std::fprintf(stderr, "%s: %s takes no arguments (%s --help)\n", prog, cmd, prog);
        return false;
    }
    return true;
}

MasterConfig master_config(const CliConfig &c)
{
    MasterConfig cfg;
    cfg.count = static_cast<size_t>(c.nodes);
    cfg.sync_period_us = static_cast<int64_t>(1e6 / c.rate);
    cfg.heartbeat_timeout_us = static_cast<int64_t>(c.hb_timeout_ms * 1000.0);
    cfg.sdo_timeout_us = static_cast<int64_t>(c.sdo_timeout_ms * 1000.0);
    cfg.node_watch_host_ms = static_cast<uint16_t>(c.watch_ms);
    cfg.cmd_timeout_ms = static_cast<int32_t>(c.cmd_timeout_ms);
    return cfg;
}

/* Carries out the command on an arm that is up: true, or false with err. */
bool do_command(const CliConfig &c, Master &m, jaco2::motion::Arm &arm, char *err, size_t cap)
{
    const char *cmd = c.cmd;
    if (!std::strcmp(cmd, "move")) {
        jaco2::motion::Targets g = arm.commanded();
        for (size_t i = 0; i < 6 && i < m.node_count(); i++) g[i] = c.q[i] * 1000.0;
        return arm.move_to(g, err, cap) && arm.wait_done(600000000, err, cap);
    }
    if (!std::strcmp(cmd, "joint"))
        return arm.move_axis_deg(static_cast<uint8_t>(c.joint_id), c.joint_deg, err, cap) &&
               arm.wait_done(600000000, err, cap);
    if (!std::strcmp(cmd, "reset"))
        return arm.reset_position(err, cap) && arm.wait_done(600000000, err, cap);
    if (!std::strcmp(cmd, "fingers"))
        return arm.fingers(c.close, err, cap) && arm.wait_done(60000000, err, cap);
    if (!std::strcmp(cmd, "zero-torque")) {
        jaco2::motion::TorqueZeroReport rep;
        const bool ok = arm.zero_torque(rep);
        if (!ok) std::snprintf(err, cap, "%.380s", rep.text);
        return ok;
    }
    return true;   /* up, status: the bring-up was the work */
}

/* Opens the bus, brings the arm up, carries out the command, leaves the arm
 * holding; the exit status. */
int run_master(const CliConfig &c)
{
    const char *prog = c.prog;
    char err[kTextLen * 2] = {};
    MasterConfig cfg = master_config(c);
    /* the frame budget, before touching the bus (again once it is open) */
    if (!frame_budget_ok_either(cfg, err, sizeof err)) {
        std::fprintf(stderr, "%s: --rate %g: %s\n", prog, c.rate, err);
        return 1;
    }
    /* The Bus and its Clock: the system's, or the lockstep bus's virtual time. */
    CanbusBus rt_bus;
    LockstepBus ls_bus;
    SteadyClock steady;
    if (c.lockstep ? !ls_bus.open(c.bus_spec, "host", err, sizeof err)
                   : !rt_bus.open(c.bus_spec, "jaco2-master", err, sizeof err)) {
        std::fprintf(stderr, "%s: %s%s\n", prog, c.lockstep ? "--clock lockstep: " : "", err);
        return 2;
    }
    Bus &bus = c.lockstep ? static_cast<Bus &>(ls_bus) : rt_bus;
    Clock &clock = c.lockstep ? static_cast<Clock &>(ls_bus) : steady;
    cfg.fd = bus.fd_capable();
    if (cfg.fd && bus.data_bitrate_bps() != 0) cfg.data_bitrate_bps = bus.data_bitrate_bps();
    if (!frame_budget_ok(cfg, err, sizeof err)) {
        std::fprintf(stderr, "%s: --rate %g on this %s bus: %s\n", prog, c.rate,
                     cfg.fd ? "CAN FD" : "classic", err);
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    Master m(bus, clock, cfg);
    m.set_event_sink(print_event, nullptr);
    jaco2::motion::Arm arm(m, c.speed);
    int rc = 0;
    if (!m.bring_up(err, sizeof err)) {
        std::fprintf(stderr, "%s: bring-up failed: %s (`jaco2 scan --bus %s` lists the nodes that "
                             "answer and their state)\n", prog, err, c.bus_spec);
        return 2;
    }
    if (!do_command(c, m, arm, err, sizeof err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err);
        rc = 2;
    }
    if (!std::strcmp(c.cmd, "up")) hold(m, std::isnan(c.hold_s) ? -1.0 : c.hold_s);
    else if (!std::isnan(c.hold_s)) hold(m, c.hold_s);
    print_status(m);
    if (m.halted() && rc == 0) rc = 2;
    master_exit_holding(m, prog, stderr);
    return rc;
}

}  // namespace

int master_cli(int argc, char **argv)
{
    CliConfig cfg;
    if (argc > 0) cfg.prog = argv[0];
    std::vector<std::string> words;
    const int rc = parse_options(argc, argv, cfg, words);
    if (rc >= 0) return rc;
    cfg.cmd = words[0].c_str();
    /* Check the command's arguments before touching the bus. */
    if (!parse_command(cfg.prog, words, cfg)) return 1;
    cfg.bus_spec = cfg.bus_spec_text.c_str();
    return run_master(cfg);
}

void master_exit_holding(Master &m, const char *prog, std::FILE *out)
{
    /* Leave every drive holding: quick stop -> quick stop active (0x605A = 6),
     * stopped and powered, until the next master takes over (targets = actual,
     * enable operation: no jump). Never disable voltage: the arm would fall. */
    if (!m.halted()) m.quick_stop_all(0, "host exiting");
    m.pump(3 * m.config().sync_period_us);
    std::fprintf(out, "%s: the arm holds at", prog);
    for (size_t i = 0; i < m.node_count(); i++)
        std::fprintf(out, "%s %u: %.1f", i ? "," : "", m.node_at(i).id,
                     m.node_at(i).position_mdeg * units::deg.factor);
    std::fprintf(out, " deg: drives powered in quick stop active; the next master takes over "
                      "with no jump\n");
}

}  // namespace jaco2::canopen
