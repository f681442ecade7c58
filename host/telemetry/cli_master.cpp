/*
 * cli_master.cpp -- `jaco2 up|status|move|joint|reset|fingers|zero-torque|
 * recover`: the arm's commands on the command line.
 *
 * First they look for a running daemon (`jaco2 telemetry`) on LCM
 * (client.hpp): when one publishes JACO2_STATUS, the command goes through it
 * and the bus is never opened here, so the command line is never a second
 * CANopen master beside it. When none is heard, the command is the master
 * itself (host/canopen/master_cli.h), as `jaco2-master-demo` is.
 *
 * Options may come before or after the arguments
 * (`jaco2 move 170 190 170 10 -10 170 --bus sim:/tmp/jaco2.bus`); they are
 * the master's own (master_cli.h, kMasterOptions) and the daemon path's, on
 * the one parser (canopen/args.h), checked before LCM or a bus is touched.
 */
#include "canopen/args.h"
#include "canopen/master_cli.h"
#include "cli.hpp"
#include "client.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace jaco2::cli {

namespace {

/* The options of the daemon path. */
constexpr double kDefaultTimeoutS = 600; /* as the master's own wait for a move */
constexpr double kMaxTimeoutS = 1e6;     /* the longest --timeout, s */

struct Args {
    std::vector<std::string> master_opts;  /* for master_cli(), with values */
    std::vector<std::string> operands;
    std::vector<std::string> own_master;   /* given options that configure a master of our own */
    std::string bus;                       /* --bus, when given */
    std::string url;
    bool wait = true;
    double timeout_s = kDefaultTimeoutS;
    double speed = 1.0;                    /* --speed: the move's fraction of every cap */
    bool help = false;
};

/* The command line into a: -1 to go on, else the exit status (1 after the
 * problem on stderr). Every value is checked before LCM or a bus is touched. */
int parse(const char *prog, int argc, char **argv, Args &a)
{
    a.url = telemetry::default_lcm_url();
    args::Parser p;
    bool no_wait = false;
    double v[canopen::kNumMasterOptions] = {};
    std::string text[canopen::kNumMasterOptions];
    for (std::size_t i = 0; i < canopen::kNumMasterOptions; i++) {
        const canopen::MasterOption &o = canopen::kMasterOptions[i];
        if (o.letter == 'b') p.text(o.names, text[i]);
        else p.text(o.names, text[i], canopen::master_option_check(o.letter, v[i]));
    }
    p.text("-u,--lcm-url", a.url, [](const std::string &url, std::string &why) {
        if (telemetry::lcm_url_ok(url.c_str())) return true;
        why = "LCM URL '" + url + "': expected udpm://, tcpq://, memq:// or file://";
        return false;
    });
    p.number("--timeout", a.timeout_s,
             args::Range{0, kMaxTimeoutS, "s", true, false, false, "", "seconds > 0, at most 1000000"});
    p.flag("--no-wait", no_wait);
    const args::Result r = p.parse(argc, argv);
    if (r == args::Result::help) {
        a.help = true;
        return -1;
    }
    if (r == args::Result::error) {
        std::fprintf(stderr, "%s\n", p.message(prog).c_str());
        return kExitUsage;
    }
    for (std::size_t i = 0; i < canopen::kNumMasterOptions; i++) {
        const canopen::MasterOption &o = canopen::kMasterOptions[i];
        if (!p.given(o.name)) continue;
        a.master_opts.push_back(std::string(o.name) + "=" + text[i]);
        if (o.letter == 'b') a.bus = text[i];
        else if (o.letter == 's') a.speed = v[i]; /* either way: the move's */
        else a.own_master.emplace_back(o.name);
    }
    a.wait = !no_wait;
    a.operands = p.operands();
    return -1;
}

/* The master itself: argv for master_cli(). */
int as_master(const char *prog, const char *command, const Args &a)
{
    std::vector<std::string> all{prog};
    all.insert(all.end(), a.master_opts.begin(), a.master_opts.end());
    if (a.help) all.emplace_back("--help");
    all.emplace_back(command);
    all.emplace_back("--"); /* the operands as they came, after the options' end */
    all.insert(all.end(), a.operands.begin(), a.operands.end());
    std::vector<char *> av;
    for (std::string &s : all) av.push_back(&s[0]);
    av.push_back(nullptr);
    return canopen::master_cli(static_cast<int>(av.size() - 1), av.data());
}

void print_line(const std::string &json)
{
    std::printf("%s\n", json.c_str());
    std::fflush(stdout);
}

/* "the daemon `jaco2 telemetry` (pid 123, bus sim:/tmp/jaco2.bus)" */
std::string daemon_name(const jaco2::arm_status_t &s)
{
    return "the daemon `jaco2 telemetry` (pid " + std::to_string(s.host_pid) + ", bus " +
           (s.host_bus.empty() ? std::string("?") : s.host_bus) + ")";
}

/* Sends the command and prints the daemon's answers until the end. */
int command_through(const char *prog, telemetry::DaemonLink &link, jaco2::command_t c,
                    const Args &a)
{
    const std::string who = daemon_name(link.status());
    c.seq = telemetry::wall_us();
    c.utime = c.seq;
    std::string why;
    if (!link.send(c, why)) {
        std::fprintf(stderr, "%s: could not send the command to %s on LCM %s: %s\n", prog, who.c_str(),
                     a.url.c_str(), why.c_str());
        return kExitFailure;
    }
    std::fprintf(stderr, "%s: command %lld sent to %s\n", prog, static_cast<long long>(c.seq),
                 who.c_str());
    const int64_t t0 = telemetry::monotonic_ms();
    const auto timeout_ms = static_cast<int64_t>(a.timeout_s * 1000.0);
    bool accepted = false;
    for (;;) {
        link.handle(50);
        jaco2::event_t e;
        while (link.next_event(e)) {
            if (e.command_seq != c.seq) {
                /* what happens to the arm meanwhile; other commands' answers are theirs */
                if (accepted && e.command_seq == 0) print_line(telemetry::event_json(e));
                continue;
            }
            print_line(telemetry::event_json(e));
            switch (e.kind) {
            case jaco2::event_t::KIND_REFUSED:
                std::fprintf(stderr, "%s: %s%s\n", prog,
                             e.text.rfind("refused", 0) == 0 ? "" : "refused: ", e.text.c_str());
                return kExitFailure;
            case jaco2::event_t::KIND_ACCEPTED:
                accepted = true;
                if (!a.wait) return kExitOk;
                break;
            case jaco2::event_t::KIND_DONE: return kExitOk;
            case jaco2::event_t::KIND_FAILED:
                std::fprintf(stderr, "%s: %s\n", prog, e.text.c_str());
                return kExitFailure;
            default: break;
            }
        }
        const int64_t waited = telemetry::monotonic_ms() - t0;
        if (link.silent_ms() > telemetry::kSilenceTimeoutMs) {
            std::fprintf(stderr, "%s: %s has been silent for %d s (no status, no event): it may have "
                                 "stopped; what command %lld did is unknown\n",
                         prog, who.c_str(), telemetry::kSilenceTimeoutMs / 1000,
                         static_cast<long long>(c.seq));
            return kExitFailure;
        }
        if (!accepted && waited > telemetry::kAnswerTimeoutMs) {
            std::fprintf(stderr, "%s: no answer to command %lld from %s within %d s (busy with a long "
                                 "command such as zero-torque?)\n",
                         prog, static_cast<long long>(c.seq), who.c_str(),
                         telemetry::kAnswerTimeoutMs / 1000);
            return kExitFailure;
        }
        if (waited > timeout_ms) {
            std::fprintf(stderr, "%s: command %lld not done within %g s; the daemon carries on "
                                 "(jaco2 status shows the arm)\n",
                         prog, static_cast<long long>(c.seq), a.timeout_s);
            return kExitFailure;
        }
    }
}

/* --help: what this command does through a daemon, then the master's own help. */
int help(const std::string &prog, const char *command, const Args &a)
{
    const Command *row = find_command(command);
    std::fprintf(stdout,
                 "Usage: %s %s [options]\n"
                 "  %s\n"
                 "\n"
                 "With a daemon running (`jaco2 telemetry`, which make run starts), the command goes\n"
                 "through it and this never opens the bus: it listens %d ms for the daemon's\n"
                 "JACO2_STATUS on LCM, sends a jaco2.command_t on JACO2_COMMAND and prints the\n"
                 "daemon's answers as JSON lines (accepted or refused, then done or failed) and what\n"
                 "happens to the arm meanwhile. A move returns when the daemon reports it done.\n"
                 "Exit 0 when done, 2 when refused or failed, or when the daemon takes no commands\n"
                 "(start it with --accept-commands). `status` prints the daemon's view of every\n"
                 "node; `up` says whether its drives are all enabled. Options that set up a master\n"
                 "of our own (--rate, --nodes, --hold and the timeouts) are refused then; --speed F\n"
                 "is the move's: F of every cap, at most the daemon's own fraction.\n"
                 "With --bus naming another bus than the daemon's, this is that bus's master.\n"
                 "\n"
                 "Options through a daemon:\n"
                 "  -u, --lcm-url URL   LCM URL (default $LCM_DEFAULT_URL, else %s)\n"
                 "      --no-wait       return once the daemon has accepted the command\n"
                 "      --timeout SEC   wait at most SEC for the end (default %g)\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 joint 2 150\n"
                 "  jaco2 move 180 170 180 180 180 180 --no-wait\n"
                 "  jaco2 joint 2 170 --speed 0.3\n"
                 "  jaco2 recover\n"
                 "  jaco2 status\n"
                 "\n"
                 "When no daemon is heard, this command is the CANopen master itself%s:\n\n",
                 prog.c_str(), row != nullptr ? row->synopsis : "", row != nullptr ? row->summary : "",
                 telemetry::kLookForDaemonMs, telemetry::kDefaultLcmUrl,
                 kDefaultTimeoutS,
                 std::strcmp(command, "recover") == 0
                     ? " (`recover` is then the bring-up, which clears faults and re-enables every "
                       "drive at its actual position, and prints every node's state)"
                     : "");
    return as_master(prog.c_str(), std::strcmp(command, "recover") == 0 ? "status" : command, a);
}

/* status and up through a daemon: its view of the arm, and for up whether
 * every drive it heard is enabled. */
int answer_from_status(const std::string &prog, const telemetry::Request &req,
                       const jaco2::arm_status_t &st, const std::string &who)
{
    print_line(telemetry::status_json(st));
    if (req.type == telemetry::Request::Type::status) return kExitOk;
    int heard = 0;
    for (int8_t nmt : st.node_nmt_state) heard += nmt != jaco2::arm_status_t::NMT_LOST;
    const int enabled = telemetry::drives_enabled(st);
    if (heard > 0 && enabled == heard) {
        std::fprintf(stderr, "%s: %s holds the arm up already (%d drives operation enabled); "
                             "nothing to bring up\n",
                     prog.c_str(), who.c_str(), enabled);
        return kExitOk;
    }
    std::fprintf(stderr, "%s: %s runs the arm, but only %d of %d drives are operation enabled: "
                         "jaco2 recover re-enables them\n",
                 prog.c_str(), who.c_str(), enabled, heard);
    return kExitFailure;
}

int run(const char *command, int argc, char **argv)
{
    const std::string prog = std::string("jaco2 ") + command;
    Args a;
    const int rc = parse(prog.c_str(), argc, argv, a);
    if (rc >= 0) return rc;
    if (a.help) return help(prog, command, a);

    const kin::Model model = kin::make_model();
    telemetry::Request req;
    /* speed_fraction: --speed, else 1 (the daemon moves at most at its own fraction) */
    if (!telemetry::make_request(command, a.operands, a.speed, model, req)) {
        if (std::strcmp(command, "recover") == 0) {
            std::fprintf(stderr, "%s: recover takes no arguments\n", prog.c_str());
            return kExitUsage;
        }
        return as_master(prog.c_str(), command, a); /* it names the problem, before any bus */
    }

    telemetry::DaemonLink link(a.url.c_str());
    bool found = false;
    if (!link.good()) {
        std::fprintf(stderr, "%s: LCM on '%s' failed (a multicast route? ip route add 224.0.0.0/4 dev lo): "
                             "cannot look for a daemon; this command is the master itself\n",
                     prog.c_str(), a.url.c_str());
    } else {
        found = link.look(telemetry::kLookForDaemonMs);
    }
    const jaco2::arm_status_t &st = link.status();
    const char *master_command = std::strcmp(command, "recover") == 0 ? "status" : command;
    if (found && !a.bus.empty() && !st.host_bus.empty() &&
        telemetry::canonical_bus(a.bus.c_str()) != st.host_bus) {
        std::fprintf(stderr, "%s: %s masters another bus than --bus %s: this command is the master of %s\n",
                     prog.c_str(), daemon_name(st).c_str(), a.bus.c_str(), a.bus.c_str());
        return as_master(prog.c_str(), master_command, a);
    }
    if (!found) {
        if (link.good())
            std::fprintf(stderr, "%s: no daemon on LCM %s within %d ms: this command is the master itself\n",
                         prog.c_str(), a.url.c_str(), telemetry::kLookForDaemonMs);
        return as_master(prog.c_str(), master_command, a);
    }

    const std::string who = daemon_name(st);
    if (!a.own_master.empty()) {
        std::string list;
        for (const std::string &o : a.own_master) list += (list.empty() ? "" : ", ") + o;
        std::fprintf(stderr, "%s: %s set up a master of our own, but %s masters the bus: leave %s out "
                             "(the daemon's settings apply), or stop the daemon first\n",
                     prog.c_str(), list.c_str(), who.c_str(), a.own_master.size() > 1 ? "them" : "it");
        return kExitUsage;
    }
    if (req.type != telemetry::Request::Type::command) return answer_from_status(prog, req, st, who);
    if (!st.host_accepts_commands) {
        std::fprintf(stderr, "%s: %s runs the arm but takes no commands: it was started without "
                             "--accept-commands. Restart it with --accept-commands (make run does), or "
                             "stop it so that this command can be the master itself. The bus was not "
                             "touched.\n",
                     prog.c_str(), who.c_str());
        return kExitFailure;
    }
    return command_through(prog.c_str(), link, req.cmd, a);
}

}  // namespace

int cmd_up(int argc, char **argv) { return run("up", argc, argv); }
int cmd_status(int argc, char **argv) { return run("status", argc, argv); }
int cmd_move(int argc, char **argv) { return run("move", argc, argv); }
int cmd_joint(int argc, char **argv) { return run("joint", argc, argv); }
int cmd_reset(int argc, char **argv) { return run("reset", argc, argv); }
int cmd_fingers(int argc, char **argv) { return run("fingers", argc, argv); }
int cmd_zero_torque(int argc, char **argv) { return run("zero-torque", argc, argv); }
int cmd_recover(int argc, char **argv) { return run("recover", argc, argv); }

}  // namespace jaco2::cli
