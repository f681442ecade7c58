/*
 * daemon.cpp -- `jaco2 telemetry`: brings the arm up with the CANopen master,
 * runs the SYNC cycle and publishes the arm on LCM (docs/telemetry.md):
 * JACO2_STATUS at every SYNC, JACO2_EVENT as things happen; takes commands
 * only with --accept-commands, on its run's own channel (command_channel.hpp;
 * what comes on JACO2_COMMAND is refused), and answers every command with
 * events carrying its seq: refused, or accepted and later done or failed
 * (docs/telemetry.md, "Commands"). The `jaco2` command line finds the daemon
 * by its status (host_pid, host_bus, host_accepts_commands) and commands the
 * arm through it (client.hpp).
 *
 * One thread. The master pumps the bus; at every SYNC its cycle hook (the
 * Arm's, chained here) samples the trajectory and this file publishes the
 * status. Between pumps of 2 ms the LCM socket is polled for commands.
 */
#include "telemetry.hpp"
#include "client.hpp"
#include "command_channel.hpp"

#include "canopen/canbus_bus.h"
#include "canopen/master_cli.h"
#include "canopen/text.h"
#include "cli.hpp"
#include "jaco2_units.hpp"

#include <getopt.h>
#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <climits>
#include <cstdarg>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <unistd.h>

namespace jaco2::cli {

namespace {

using canopen::Event;
using canopen::EventType;
using canopen::Master;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

using telemetry::wall_us;

void usage()
{
    std::fprintf(stdout,
                 "Usage: jaco2 telemetry [options]\n"
                 "\n"
                 "The host daemon: brings the arm up with the CANopen master (boot-up, identity,\n"
                 "heartbeats, PDOs, every drive to operation enabled in CSP), runs the SYNC cycle\n"
                 "and publishes on LCM: JACO2_STATUS (jaco2.arm_status_t) at every SYNC,\n"
                 "JACO2_EVENT (jaco2.event_t) as things happen (EMCY, node lost/back, faults,\n"
                 "resets, quick stops, the answers to commands). Events also go to stdout, one\n"
                 "JSON per line.\n"
                 "If the bring-up fails it is tried again every 2 s. Ctrl-C stops it; every\n"
                 "drive is left holding (quick stop active, powered) when it exits. A rate\n"
                 "whose cycle needs more than 90 %% of the bus is refused.\n"
                 "\n"
                 "Options:\n"
                 "  -b, --bus SPEC         socketcan:IFNAME or sim:PATH (default socketcan:vcan0)\n"
                 "  -r, --rate HZ          SYNC rate, 1..1000 (default 100)\n"
                 "  -n, --nodes N          nodes 1..N (default 9)\n"
                 "  -u, --lcm-url URL      LCM URL (default $LCM_DEFAULT_URL, else\n"
                 "                         udpm://239.255.76.67:7667?ttl=0: stays on this machine)\n"
                 "  -c, --accept-commands  carry out jaco2.command_t: what `jaco2 joint 2 150`\n"
                 "                         and the other arm commands send when they see this\n"
                 "                         daemon, on this run's own channel, named in a file of\n"
                 "                         its user only (what comes on JACO2_COMMAND is refused;\n"
                 "                         off by default: LCM then only publishes, and they refuse)\n"
                 "      --bitrate BPS      the bus bitrate for the load figure (default 1000000)\n"
                 "  -d, --duration SEC     stop after SEC seconds (default: until Ctrl-C)\n"
                 "  -S, --sdo-timeout MS   SDO answer timeout (default 200; more on a slow machine)\n"
                 "  -T, --heartbeat-timeout MS\n"
                 "                         a node is lost after this much silence (default 350)\n"
                 "  -W, --host-watch MS    the nodes' watch of the host's heartbeat (0x1016;\n"
                 "                         default 500)\n"
                 "  -C, --cmd-timeout MS   the nodes stop and hold after MS without a new target\n"
                 "                         (their 0x2040; 0 = off; default 5 SYNC periods, >= 50)\n"
                 "      --clock real|lockstep\n"
                 "                         lockstep: the host is a participant of the simulated\n"
                 "                         bus's lockstep clock (client \"host\"; jaco2-sim -c\n"
                 "                         lockstep -H 1 waits for it), its time the bus's virtual\n"
                 "                         time (sim:PATH only; default real)\n"
                 "  -q, --quiet            no event lines on stdout\n"
                 "  -h, --help             this text\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 telemetry --bus socketcan:vcan0\n"
                 "  jaco2 telemetry --bus sim:/tmp/jaco2.bus --accept-commands\n"
                 "      (then, from another terminal: jaco2 joint 2 150)\n"
                 "  jaco2 telemetry --bus sim:/tmp/jaco2.bus --clock lockstep --accept-commands\n"
                 "  jaco2 telemetry -b socketcan:can0 --lcm-url 'udpm://239.255.76.67:7667?ttl=1'\n");
}

/* How a move's end is judged (KIND_DONE): every axis it moves within this of
 * its goal once the trajectory has ended, or this long after the end (then
 * the answer names the axes that are short: an object, a limit). */
constexpr double kArrivedJoint_mdeg = 500.0; /* 0.5 deg */
constexpr double kArrivedFinger_mm = 0.1;
constexpr int64_t kSettle_us = 2000000;
/* Commands received and not yet carried out (one loop turn is 2 ms). */
constexpr std::size_t kCommandQueue = 8;

class Daemon final : public canopen::CycleHook {
public:
    Daemon(Master &m, motion::Arm &arm, lcm::LCM &lcm, bool quiet, const std::string &bus,
           bool accept)
        : m_(m), arm_(arm), lcm_(lcm), quiet_(quiet), bus_(bus), accept_(accept)
    {
        m_.set_cycle_hook(this); /* after the Arm's constructor: chained below */
        m_.set_event_sink(&Daemon::sink, this);
    }

    telemetry::StatusBuilder &builder() { return builder_; }
    uint64_t published() const { return published_; }
    uint64_t events() const { return events_; }

    /* A status for every SYNC cycle: published as soon as the cycle's data is
     * in (on_cycle_data), or, when the next SYNC comes first (a node late or
     * silent), with what there is just before that SYNC goes out. */
    void on_cycle(Master &m, int64_t now_us) override
    {
        arm_.on_cycle(m, now_us);
        if (!cycle_published_) publish_status(m, now_us);
        cycle_published_ = false;
    }
    void on_cycle_data(Master &m, int64_t now_us) override
    {
        publish_status(m, now_us);
        cycle_published_ = true;
        publish_latency_.add(m.clock().now_us() - m.last_sync_us());
    }
    /* SYNC to the status on LCM, per cycle whose data came in complete */
    const canopen::LatencyHistogram &publish_latency() const { return publish_latency_; }

    void publish_status(Master &m, int64_t now_us)
    {
        const int64_t ut = wall_us();
        builder_.build(m, arm_, ut, now_us, status_);
        status_.host_pid = static_cast<int32_t>(getpid());
        status_.host_bus = bus_;
        status_.host_accepts_commands = accept_;
        if (lcm_.publish(telemetry::kChannelStatus, &status_) == 0) published_++;
        std::array<jaco2::event_t, telemetry::kNodes> evs;
        const std::size_t n = mapper_.drive_changes(m, ut, evs);
        for (std::size_t i = 0; i < n; i++) publish_event(evs[i]);
    }

    void publish_event(const jaco2::event_t &ev)
    {
        lcm_.publish(telemetry::kChannelEvent, &ev);
        events_++;
        if (quiet_) return;
        /* the JSON event line every jaco2 command prints (docs/telemetry.md) */
        std::printf("%s\n", telemetry::event_json(ev).c_str());
        std::fflush(stdout);
    }

    /* An event of the host itself (node 0). */
    void host_event(int8_t kind, int64_t seq, const char *fmt, ...)
        __attribute__((format(printf, 4, 5)))
    {
        char b[400];
        va_list ap;
        va_start(ap, fmt);
        std::vsnprintf(b, sizeof b, fmt, ap);
        va_end(ap);
        jaco2::event_t ev{};
        ev.utime = wall_us();
        ev.kind = kind;
        ev.command_seq = seq;
        ev.text = telemetry::ascii(b);
        publish_event(ev);
    }

    /* LCM's C callback (the C++ wrapper's member-function subscription trips
     * UBSan on a misaligned object inside lcm-cpp-impl.hpp): decodes one
     * command_t and queues it; a message that does not decode, or one more
     * than the queue holds, is answered with a refusal. */
    /* The run's own command channel (command_channel.hpp): commands come
     * there; JACO2_COMMAND is listened to only to refuse what comes on it. */
    void set_channel(const std::string &channel) { channel_ = channel; }

    static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
    {
        auto *d = static_cast<Daemon *>(user);
        jaco2::command_t c;
        const bool decoded = telemetry::decode_message(rbuf, c);
        if (d->channel_.empty() || channel == nullptr || d->channel_ != channel) {
            d->host_event(jaco2::event_t::KIND_REFUSED, decoded ? c.seq : 0,
                          "refused: command %lld on %s: this daemon takes commands only on its run's own "
                          "channel, named in %s (readable by its user only; `jaco2 joint ...` finds it)",
                          decoded ? static_cast<long long>(c.seq) : 0LL, channel ? channel : "?",
                          telemetry::command_channel_file(static_cast<int32_t>(getpid())).c_str());
            return;
        }
        if (!decoded) {
            d->host_event(jaco2::event_t::KIND_REFUSED, 0,
                          "refused: a JACO2_COMMAND message of %u bytes is not a jaco2.command_t",
                          rbuf->data_size);
            return;
        }
        if (d->queued_ == kCommandQueue) {
            d->host_event(jaco2::event_t::KIND_REFUSED, c.seq,
                          "refused: command %lld: %zu commands are waiting already; send it again",
                          static_cast<long long>(c.seq), kCommandQueue);
            return;
        }
        d->queue_[(d->head_ + d->queued_++) % kCommandQueue] = c;
    }

    /* Carries out the commands received (called from the main loop, never
     * from inside the master's pump). */
    void run_pending()
    {
        while (queued_ > 0) {
            const jaco2::command_t c = queue_[head_];
            head_ = (head_ + 1) % kCommandQueue;
            queued_--;
            run(c);
        }
    }

    /* Answers the move under way with KIND_DONE once it has arrived, or
     * KIND_FAILED when the arm stopped it (called from the main loop). */
    void watch_move()
    {
        if (move_.seq == 0) return;
        if (m_.halted()) {
            end_move(jaco2::event_t::KIND_FAILED, "failed: the arm stopped (%s)", m_.halt_reason());
            return;
        }
        if (arm_.moving()) return;
        const int64_t now = m_.clock().now_us();
        if (move_.ended_us == 0) move_.ended_us = now;
        std::string where, shortfall;
        for (std::size_t i = 0; i < m_.node_count() && i < motion::kAxes; i++) {
            if (!move_.moves[i]) continue;
            const canopen::NodeState &n = m_.node_at(i);
            const bool finger = i >= telemetry::kJoints;
            const double scale = 1.0 / (finger ? units::finger_mm.factor : units::deg.factor);
            const double at = n.position_mdeg / scale, goal = move_.goal[i] / scale;
            const double tol = finger ? kArrivedFinger_mm : kArrivedJoint_mdeg / scale;
            char b[120];
            std::snprintf(b, sizeof b, "%s%s at %.2f %s (target %.2f)", where.empty() ? "" : ", ",
                          telemetry::node_name(n.id).c_str(), at, finger ? "mm" : "deg", goal);
            where += b;
            if (std::fabs(at - goal) > tol) shortfall += shortfall.empty() ? telemetry::node_name(n.id)
                                                                           : ", " + telemetry::node_name(n.id);
        }
        if (!shortfall.empty() && now - move_.ended_us < kSettle_us) return;
        if (where.empty()) where = "nothing to move, already at the targets";
        if (shortfall.empty())
            end_move(jaco2::event_t::KIND_DONE, "done: arrived, %s", where.c_str());
        else
            end_move(jaco2::event_t::KIND_DONE,
                     "done: the move ended; %s short of the target %.1f s later (held by an object "
                     "or a limit?): %s",
                     shortfall.c_str(), static_cast<double>(kSettle_us) * 1e-6, where.c_str());
    }

private:
    struct Move {
        int64_t seq = 0;
        const char *what = "";
        motion::Targets goal{};
        std::array<bool, motion::kAxes> moves{};
        int64_t ended_us = 0;
    };

    /* The answer that ends the move under way: "command N (what) " + text. */
    void end_move(int8_t kind, const char *fmt, ...) __attribute__((format(printf, 3, 4)))
    {
        char b[400];
        va_list ap;
        va_start(ap, fmt);
        std::vsnprintf(b, sizeof b, fmt, ap);
        va_end(ap);
        host_event(kind, move_.seq, "command %lld (%s) %s", static_cast<long long>(move_.seq),
                   move_.what, b);
        move_ = Move{};
    }

    void run(const jaco2::command_t &c)
    {
        using jaco2::command_t;
        using jaco2::event_t;
        const long long seq = static_cast<long long>(c.seq);
        const std::string why = telemetry::check_command(c, arm_, builder_.model());
        if (!why.empty()) {
            host_event(event_t::KIND_REFUSED, c.seq, "refused: %s", why.c_str());
            return;
        }
        seq_ = c.seq; /* tags what the master posts meanwhile (the Arm's refusals) */
        char err[400] = {};
        switch (c.kind) {
        case command_t::KIND_MOVE_JOINTS:
        case command_t::KIND_MOVE_FINGERS:
        case command_t::KIND_RESET_POSITION: {
            const char *what = c.kind == command_t::KIND_MOVE_JOINTS    ? "move joints"
                               : c.kind == command_t::KIND_MOVE_FINGERS ? "move fingers"
                                                                        : "reset position";
            const motion::Targets start = arm_.commanded();
            /* speed_fraction of each cap, at most the Arm's own (0.95) */
            const bool ok = c.kind == command_t::KIND_RESET_POSITION
                                ? arm_.reset_position(c.speed_fraction, err, sizeof err)
                                : arm_.move_to(telemetry::command_goal(c, arm_, builder_.model()),
                                               c.speed_fraction, err, sizeof err);
            if (!ok) break; /* the Arm has posted the refusal, tagged with seq_ */
            if (move_.seq != 0)
                end_move(event_t::KIND_FAILED, "failed: replaced by command %lld before it arrived", seq);
            const motion::Trajectory &t = arm_.trajectory();
            move_.seq = c.seq;
            move_.what = what;
            for (std::size_t i = 0; i < t.axes && i < motion::kAxes; i++) {
                move_.goal[i] = t.goal(i);
                move_.moves[i] = std::fabs(move_.goal[i] - start[i]) >= 1.0;
            }
            host_event(event_t::KIND_ACCEPTED, c.seq, "command %lld accepted: %s (%.1f s)", seq, what,
                       t.duration_s);
            break;
        }
        case command_t::KIND_STOP:
            host_event(event_t::KIND_ACCEPTED, c.seq, "command %lld accepted: stop", seq);
            m_.quick_stop_all(0, "stop requested over LCM");
            host_event(event_t::KIND_DONE, c.seq, "command %lld (stop) done: every drive quick-stopped",
                       seq);
            break;
        case command_t::KIND_ZERO_TORQUE: {
            host_event(event_t::KIND_ACCEPTED, c.seq, "command %lld accepted: zero torque", seq);
            motion::TorqueZeroReport rep;
            const bool ok = arm_.zero_torque(rep);
            host_event(ok ? event_t::KIND_DONE : event_t::KIND_FAILED, c.seq,
                       "command %lld (zero torque) %s: %.300s", seq, ok ? "done" : "failed", rep.text);
            break;
        }
        case command_t::KIND_FAULT_RESET: {
            if (arm_.moving() && !m_.halted()) {
                /* nothing to recover from, and the move would carry on after it */
                host_event(event_t::KIND_REFUSED, c.seq,
                           "refused: command %lld: recover while a move is under way (command %lld); "
                           "wait for it to end",
                           seq, static_cast<long long>(move_.seq));
                break;
            }
            if (move_.seq != 0)
                end_move(event_t::KIND_FAILED, "failed: interrupted by command %lld (recover)", seq);
            host_event(event_t::KIND_ACCEPTED, c.seq,
                       "command %lld accepted: recover (clear faults, re-enable every drive)", seq);
            const bool ok = m_.recover(err, sizeof err);
            if (ok) builder_.rated().read(m_);
            if (ok)
                host_event(event_t::KIND_DONE, c.seq,
                           "command %lld (recover) done: every drive operation enabled", seq);
            else
                host_event(event_t::KIND_FAILED, c.seq, "command %lld (recover) failed: %s", seq, err);
            break;
        }
        default: break; /* check_command() refused it */
        }
        seq_ = 0;
    }

    static void sink(const Event &e, void *user)
    {
        auto *d = static_cast<Daemon *>(user);
        if (e.type == EventType::emcy) {
            if (e.node >= 1 && e.node <= telemetry::kNodes)
                d->builder_.limits().on_emcy(static_cast<std::size_t>(e.node - 1u), e.code,
                                             e.error_register);
        }
        d->publish_event(d->mapper_.map(d->m_, e, wall_us(), d->seq_));
    }

    Master &m_;
    motion::Arm &arm_;
    lcm::LCM &lcm_;
    bool quiet_;
    std::string bus_;
    bool accept_;
    std::string channel_;
    telemetry::StatusBuilder builder_;
    telemetry::EventMapper mapper_;
    jaco2::arm_status_t status_{};
    std::array<jaco2::command_t, kCommandQueue> queue_{};
    std::size_t head_ = 0, queued_ = 0;
    Move move_;
    int64_t seq_ = 0;
    uint64_t published_ = 0, events_ = 0;
    bool cycle_published_ = false;
    canopen::LatencyHistogram publish_latency_;
};

/* What `jaco2 telemetry` is asked to do, checked before LCM or the bus. */
struct DaemonConfig {
    const char *bus_spec = "socketcan:vcan0";
    const char *url = telemetry::default_lcm_url();
    double rate = 100, nodes = 9, bitrate = 1e6, duration = -1, sdo_ms = 200, hb_ms = 350,
           watch_ms = 500;
    double cmd_ms = -1;   /* the master's default */
    bool accept = false, quiet = false, lockstep = false;
};

/* The numeric options: letter, name, range, whole numbers only, 0 also
 * allowed (off), what the error message says is expected. */
struct NumericOption {
    int letter;
    const char *name;
    double lo, hi;
    bool integer, zero_off;
    const char *expected;
    double DaemonConfig::*field;
};
const NumericOption kNumeric[] = {
    {'r', "--rate", 1, 1000, false, false, "1..1000 Hz", &DaemonConfig::rate},
    {'n', "--nodes", 1, 9, true, false, "1..9", &DaemonConfig::nodes},
    {'B', "--bitrate", 10000, 8e6, false, false, "10000..8000000 bit/s", &DaemonConfig::bitrate},
    {'d', "--duration", 0, 1e7, false, false, "seconds >= 0", &DaemonConfig::duration},
    {'S', "--sdo-timeout", 10, 60000, false, false, "10..60000 ms", &DaemonConfig::sdo_ms},
    {'T', "--heartbeat-timeout", 150, 60000, false, false,
     "150..60000 ms (the nodes beat every 100 ms)", &DaemonConfig::hb_ms},
    {'W', "--host-watch", 200, 60000, false, false, "200..60000 ms (the host beats every 100 ms)",
     &DaemonConfig::watch_ms},
    {'C', "--cmd-timeout", 10, 60000, true, true, "0 (off) or 10..60000 ms", &DaemonConfig::cmd_ms},
};

/* One numeric option's value into cfg: true, or false with the problem printed. */
bool numeric_option(const NumericOption &o, const char *text, DaemonConfig &cfg)
{
    double v = 0;
    const bool ok = parse_number(text, v) &&
                    ((v >= o.lo && v <= o.hi) || (o.zero_off && v == 0)) &&
                    !(o.integer && v != std::floor(v));
    if (!ok) {
        std::fprintf(stderr, "jaco2 telemetry: %s '%s': expected %s\n", o.name, text, o.expected);
        return false;
    }
    cfg.*o.field = v;
    return true;
}

/* The command line into cfg. -1: go on; otherwise the exit status. */
int parse_daemon_options(int argc, char **argv, DaemonConfig &cfg)
{
    static const option opts[] = {{"bus", required_argument, nullptr, 'b'},
                                  {"rate", required_argument, nullptr, 'r'},
                                  {"nodes", required_argument, nullptr, 'n'},
                                  {"lcm-url", required_argument, nullptr, 'u'},
                                  {"accept-commands", no_argument, nullptr, 'c'},
                                  {"bitrate", required_argument, nullptr, 'B'},
                                  {"duration", required_argument, nullptr, 'd'},
                                  {"quiet", no_argument, nullptr, 'q'},
                                  {"sdo-timeout", required_argument, nullptr, 'S'},
                                  {"heartbeat-timeout", required_argument, nullptr, 'T'},
                                  {"host-watch", required_argument, nullptr, 'W'},
                                  {"clock", required_argument, nullptr, 'K'},
                                  {"cmd-timeout", required_argument, nullptr, 'C'},
                                  /* the old spellings of the master's: refused, naming the new */
                                  {"hb-timeout", optional_argument, nullptr, 'O'},
                                  {"watch-host", optional_argument, nullptr, 'O'},
                                  {"help", no_argument, nullptr, 'h'},
                                  {nullptr, 0, nullptr, 0}};
    optind = 1;
    opterr = 0;
    int c;
    /* the short letters are the master's (jaco2 up ...): -S -T -W -C */
    while ((c = getopt_long(argc, argv, ":b:r:n:u:cd:qhS:T:W:C:", opts, nullptr)) != -1) {
        const NumericOption *num = nullptr;
        for (const NumericOption &o : kNumeric)
            if (o.letter == c) num = &o;
        if (num) {
            if (!numeric_option(*num, optarg, cfg)) return kExitUsage;
            continue;
        }
        switch (c) {
        case 'b': cfg.bus_spec = optarg; break;
        case 'u': cfg.url = optarg; break;
        case 'c': cfg.accept = true; break;
        case 'q': cfg.quiet = true; break;
        case 'O': {
            std::string old = argv[optind - 1];
            old = old.substr(0, old.find('='));
            std::fprintf(stderr, "jaco2 telemetry: %s is now %s (the same value; jaco2 telemetry --help)\n",
                         old.c_str(), canopen::option_renamed_to(old.c_str()));
            return kExitUsage;
        }
        case 'K':
            if (std::strcmp(optarg, "lockstep") != 0 && std::strcmp(optarg, "real") != 0) {
                std::fprintf(stderr, "jaco2 telemetry: --clock '%s': expected real or lockstep\n",
                             optarg);
                return kExitUsage;
            }
            cfg.lockstep = std::strcmp(optarg, "lockstep") == 0;
            break;
        case 'h': usage(); return kExitOk;
        case ':':
            std::fprintf(stderr, "jaco2 telemetry: %s needs a value (jaco2 telemetry --help)\n",
                         argv[optind - 1]);
            return kExitUsage;
        default:
            std::fprintf(stderr, "jaco2 telemetry: unknown option '%s' (jaco2 telemetry --help)\n",
                         argv[optind - 1]);
            return kExitUsage;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "jaco2 telemetry: unexpected argument '%s' (jaco2 telemetry --help)\n",
                     argv[optind]);
        return kExitUsage;
    }
    if (!telemetry::lcm_url_ok(cfg.url)) {
        std::fprintf(stderr, "jaco2 telemetry: LCM URL '%s': expected udpm://, tcpq://, memq:// or file://\n",
                     cfg.url);
        return kExitUsage;
    }
    return -1;
}

canopen::MasterConfig master_config(const DaemonConfig &d)
{
    canopen::MasterConfig cfg;
    cfg.count = static_cast<std::size_t>(d.nodes);
    cfg.sync_period_us = static_cast<int64_t>(std::lround(1e6 / d.rate));
    cfg.sdo_timeout_us = static_cast<int64_t>(d.sdo_ms * 1000.0);
    cfg.heartbeat_timeout_us = static_cast<int64_t>(d.hb_ms * 1000.0);
    cfg.node_watch_host_ms = static_cast<uint16_t>(d.watch_ms);
    cfg.bitrate_bps = static_cast<uint32_t>(d.bitrate);   /* the frame budget, the load figure */
    cfg.cmd_timeout_ms = static_cast<int32_t>(d.cmd_ms);
    return cfg;
}

/* The daemon's loop until a signal or the duration: bring-up (tried again
 * every 2 s until it succeeds), the master's pump, the commands received.
 * True when the arm came up. */
bool serve(const DaemonConfig &c, Master &m, Daemon &d, lcm::LCM &lcm)
{
    canopen::Clock &clock = m.clock();
    char err[canopen::kTextLen * 2] = {};
    const int64_t end_us =
        c.duration < 0 ? INT64_MAX : clock.now_us() + static_cast<int64_t>(c.duration * 1e6);
    bool up = false;
    int64_t next_try = 0;
    while (!g_stop && clock.now_us() < end_us) {
        if (!up && clock.now_us() >= next_try) {
            up = m.bring_up(err, sizeof err);
            if (up) {
                const std::size_t got = d.builder().rated().read(m);
                d.host_event(jaco2::event_t::KIND_INFO, 0,
                             "telemetry: arm up, rated current and torque read from %zu of %zu nodes",
                             got, m.node_count());
            } else {
                next_try = clock.now_us() + 2000000;
            }
            continue;
        }
        m.pump(2000);
        if (c.accept) {
            (void)lcm.handleTimeout(0); /* never waits: in lockstep time stands meanwhile */
            d.run_pending();
            d.watch_move();
            if (!up && m.armed()) up = true; /* a recover brought it up: no more tries */
        }
    }
    return up;
}

/* Draws the run's command channel and subscribes to it and to
 * JACO2_COMMAND (whose commands are refused); false, message printed, when
 * either fails. */
bool take_commands(lcm::LCM &lcm, Daemon &d, int32_t pid)
{
    std::string channel, err;
    if (!telemetry::create_command_channel(pid, channel, err)) {
        std::fprintf(stderr, "jaco2 telemetry: --accept-commands: %s\n", err.c_str());
        return false;
    }
    d.set_channel(channel);
    for (const char *ch : {channel.c_str(), telemetry::kChannelCommand}) {
        if (lcm_subscribe(lcm.getUnderlyingLCM(), ch, &Daemon::on_command, &d) == nullptr) {
            std::fprintf(stderr, "jaco2 telemetry: cannot subscribe to %s\n", ch);
            telemetry::remove_command_channel(pid);
            return false;
        }
    }
    return true;
}

/* The SYNC cycle's latency (docs/host.md, "Cycle latency"): from the SYNC to
 * the cycle's last every-SYNC TPDO in and to its status on LCM, beside the
 * wire time of a cycle's frames measured in the same run (the load figure of
 * the last second over the SYNC rate). */
void print_cycle_latency(const Master &m, const Daemon &d, double rate)
{
    const canopen::LatencyHistogram &in = m.cycle_latency(), &out = d.publish_latency();
    if (in.count() == 0) return;
    std::fprintf(stderr,
                 "jaco2 telemetry: cycle latency from SYNC: data in p50 %lld us, p99 %lld us; "
                 "status published p50 %lld us, p99 %lld us, max %lld us; wire time of a cycle "
                 "%.0f us; %u cycles complete, %u overtaken by the next SYNC\n",
                 static_cast<long long>(in.percentile(50)), static_cast<long long>(in.percentile(99)),
                 static_cast<long long>(out.percentile(50)), static_cast<long long>(out.percentile(99)),
                 static_cast<long long>(out.max()), m.stats().bus_load_percent / 100.0 * 1e6 / rate,
                 m.stats().cycles_complete, m.stats().cycles_incomplete);
}

/* LCM, the bus, the master, the daemon: set up, serve, leave the arm holding. */
int run_daemon(const DaemonConfig &c)
{
    /* The frame budget before LCM, the bus or any frame. */
    canopen::MasterConfig cfg = master_config(c);
    char err[canopen::kTextLen * 2] = {};
    if (!canopen::frame_budget_ok_either(cfg, err, sizeof err)) {
        std::fprintf(stderr, "jaco2 telemetry: --rate %g: %s\n", c.rate, err);
        return kExitUsage;
    }
    lcm::LCM lcm(c.url);
    if (!lcm.good()) {
        std::fprintf(stderr, "jaco2 telemetry: LCM on '%s' failed (a multicast route? "
                             "ip route add 224.0.0.0/4 dev lo)\n", c.url);
        return kExitFailure;
    }
    /* The Bus and its Clock: the system's, or the lockstep bus's virtual time. */
    canopen::CanbusBus rt_bus;
    canopen::LockstepBus ls_bus;
    canopen::SteadyClock steady;
    canopen::Bus *busp = &rt_bus;
    canopen::Clock *clockp = &steady;
    if (c.lockstep) {
        if (!ls_bus.open(c.bus_spec, "host", err, sizeof err)) {
            std::fprintf(stderr, "jaco2 telemetry: --clock lockstep: %s\n", err);
            return kExitUsage;
        }
        busp = &ls_bus;
        clockp = &ls_bus;
    } else if (!rt_bus.open(c.bus_spec, "jaco2-telemetry", err, sizeof err)) {
        std::fprintf(stderr, "jaco2 telemetry: %s\n", err);
        return kExitFailure;
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);

    /* CAN FD where the bus carries it: the FD map, PDOs as FD frames */
    cfg.fd = busp->fd_capable();
    if (!canopen::frame_budget_ok(cfg, err, sizeof err)) {
        std::fprintf(stderr, "jaco2 telemetry: --rate %g on %s: %s\n", c.rate,
                     cfg.fd ? "this CAN FD bus" : "this classic bus", err);
        return kExitUsage;
    }
    Master m(*busp, *clockp, cfg);
    motion::Arm arm(m);
    Daemon d(m, arm, lcm, c.quiet, telemetry::canonical_bus(c.bus_spec), c.accept);
    d.builder().set_bitrate(c.bitrate);
    const int32_t pid = static_cast<int32_t>(getpid());
    if (c.accept && !take_commands(lcm, d, pid)) return kExitFailure;
    const canopen::FrameBudget budget = canopen::frame_budget(cfg);
    std::fprintf(stderr,
                 "jaco2 telemetry: bus %s%s%s, %zu nodes, SYNC %.0f Hz, PDO map %s (budget %.1f %% "
                 "of the bus), LCM %s, commands %s%s\n",
                 c.bus_spec, c.lockstep ? " (lockstep clock)" : "",
                 cfg.fd ? " (CAN FD, PDOs as FD frames)" : "", cfg.count, c.rate,
                 m.pdo_map().name, budget.load_percent, c.url,
                 c.accept ? "accepted on this run's own channel, named in "
                          : "off (--accept-commands turns them on)",
                 c.accept ? telemetry::command_channel_file(pid).c_str() : "");
    const bool up = serve(c, m, d, lcm);
    const double load = m.stats().bus_load_percent;   /* of the last second served */
    if (c.accept) telemetry::remove_command_channel(pid);
    if (m.cycling()) canopen::master_exit_holding(m, "jaco2 telemetry", stderr);
    std::fprintf(stderr,
                 "jaco2 telemetry: stopped (%llu status messages, %llu events published; %u SYNCs "
                 "sent, bus load %.1f %%)\n",
                 static_cast<unsigned long long>(d.published()),
                 static_cast<unsigned long long>(d.events()), m.stats().sync_sent, load);
    print_cycle_latency(m, d, c.rate);
    return up ? kExitOk : kExitFailure;
}

}  // namespace

int cmd_telemetry(int argc, char **argv)
{
    DaemonConfig cfg;
    const int rc = parse_daemon_options(argc, argv, cfg);
    return rc >= 0 ? rc : run_daemon(cfg);
}

}  // namespace jaco2::cli
