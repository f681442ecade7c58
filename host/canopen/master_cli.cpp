/* master_cli.cpp -- bring-up, moves, status and torque zero from the command line. */
#include "master_cli.h"

#include "arm.h"
#include "canbus_bus.h"
#include "master.h"
#include "text.h"
#include "jaco2_units.hpp"

#include <getopt.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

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
        std::fprintf(out, "Usage: %s [options] COMMAND [ARGS]   (options before the command)\n", prog);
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
                 "  -b, --bus SPEC        socketcan:IFNAME or sim:PATH (default socketcan:vcan0)\n"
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

/* The numeric options: letter, long name, range [lo, hi] (lo excluded when
 * lo_open; 0 also allowed when zero_off), whole numbers only, unit. Every
 * value is checked here, before it becomes a time or a count. */
struct NumericOption {
    int letter;
    const char *name;
    double lo, hi;
    bool lo_open, zero_off, integer;
    const char *unit;
};
const NumericOption kNumeric[] = {
    {'r', "--rate", 1, 1000, false, false, false, "Hz"},
    {'n', "--nodes", 1, 9, false, false, true, "nodes"},
    {'H', "--hold", 0, kMaxHoldS, false, false, false, "s"},
    {'s', "--speed", 0, 1, true, false, false, "of every speed cap"},
    {'T', "--heartbeat-timeout", 150, 60000, false, false, false, "ms"},
    {'S', "--sdo-timeout", 10, 60000, false, false, false, "ms"},
    {'W', "--host-watch", 200, 60000, false, false, false, "ms"},
    {'C', "--cmd-timeout", 10, 60000, false, true, true, "ms"},
};

}  // namespace

namespace {

const char *const kRenamed[][2] = {
    {"--hb-timeout", "--heartbeat-timeout"},
    {"--watch-host", "--host-watch"},
};

}  // namespace

const char *option_renamed_to(const char *old_name)
{
    for (const auto &r : kRenamed)
        if (std::strcmp(r[0], old_name) == 0) return r[1];
    return nullptr;
}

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
        double v = 0;
        const bool number = jaco2::text::parse_number(text, v);
        const bool in = v >= o.lo && v <= o.hi && !(o.lo_open && v <= o.lo);
        if (number && (in || (o.zero_off && v == 0)) && !(o.integer && v != std::floor(v))) {
            value = v;
            return true;
        }
        char range[64];
        std::snprintf(range, sizeof range, o.lo_open ? "(%.15g, %.15g]" : "%.15g..%.15g", o.lo, o.hi);
        std::snprintf(err, errlen, "%s '%s': expected %s%s%s %s", o.name, text,
                      o.integer ? "a whole number " : "", o.zero_off ? "0 (off) or " : "", range,
                      o.unit);
        return false;
    }
    std::snprintf(err, errlen, "-%c: not an option of the master", letter);
    return false;
}

namespace {

/* What the command line asks for, checked before the bus is touched. */
struct CliConfig {
    const char *prog = "jaco2-master-demo";
    const char *bus_spec = "socketcan:vcan0";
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

/* The options into cfg. -1: go on; otherwise the exit status (0 after --help). */
int parse_options(int argc, char **argv, CliConfig &cfg)
{
    static const option opts[] = {{"bus", required_argument, nullptr, 'b'},
                                  {"rate", required_argument, nullptr, 'r'},
                                  {"nodes", required_argument, nullptr, 'n'},
                                  {"hold", required_argument, nullptr, 'H'},
                                  {"speed", required_argument, nullptr, 's'},
                                  {"heartbeat-timeout", required_argument, nullptr, 'T'},
                                  {"sdo-timeout", required_argument, nullptr, 'S'},
                                  {"host-watch", required_argument, nullptr, 'W'},
                                  /* the old spellings: refused, naming the new */
                                  {"hb-timeout", optional_argument, nullptr, 'O'},
                                  {"watch-host", optional_argument, nullptr, 'O'},
                                  {"cmd-timeout", required_argument, nullptr, 'C'},
                                  {"clock", required_argument, nullptr, 'K'},
                                  {"help", no_argument, nullptr, 'h'},
                                  {nullptr, 0, nullptr, 0}};
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, "+b:r:n:H:s:T:S:W:C:h", opts, nullptr)) != -1) {
        double v = 0;
        char why[160];
        if (c == 'O') {
            std::string old = argv[optind - 1];
            old = old.substr(0, old.find('='));
            std::fprintf(stderr, "%s: %s is now %s (the same value; %s --help)\n", cfg.prog,
                         old.c_str(), option_renamed_to(old.c_str()), cfg.prog);
            return 1;
        }
        if (c != 'b' && c != 'h' && c != '?' && !master_option_value(c, optarg, v, why, sizeof why)) {
            std::fprintf(stderr, "%s: %s\n", cfg.prog, why);
            return 1;
        }
        switch (c) {
        case 'b': cfg.bus_spec = optarg; break;
        case 'r': cfg.rate = v; break;
        case 'n': cfg.nodes = static_cast<long>(v); break;
        case 'H': cfg.hold_s = v; break;
        case 's': cfg.speed = v; break;
        case 'T': cfg.hb_timeout_ms = v; break;
        case 'S': cfg.sdo_timeout_ms = v; break;
        case 'W': cfg.watch_ms = v; break;
        case 'C': cfg.cmd_timeout_ms = v; break;
        case 'K': cfg.lockstep = v != 0; break;
        case 'h': usage(cfg.prog, stdout); return 0;
        default:
            std::fprintf(stderr, "%s: the options are listed by %s --help\n", cfg.prog, cfg.prog);
            return 1;
        }
    }
    if (optind >= argc) {
        std::fprintf(stderr, "%s: missing COMMAND: up, status, move, joint, reset, fingers or "
                             "zero-torque, after the options (%s --help)\n", cfg.prog, cfg.prog);
        return 1;
    }
    return -1;
}

/* The command and its arguments into cfg: true, or false with the problem
 * printed. */
bool parse_command(const char *prog, int nargs, char **args, CliConfig &cfg)
{
    const char *cmd = cfg.cmd;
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
    const int rc = parse_options(argc, argv, cfg);
    if (rc >= 0) return rc;
    cfg.cmd = argv[optind];
    /* Check the command's arguments before touching the bus. */
    if (!parse_command(cfg.prog, argc - optind - 1, argv + optind + 1, cfg)) return 1;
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
