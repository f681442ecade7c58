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
 * status. Between pumps of 2 ms the LCM socket is polled for commands
 * (without --accept-commands the pumps are 50 ms: a lockstep host is then
 * woken only by its timers, its SYNC, and the frames it answers).
 */
#include "telemetry.hpp"
#include "client.hpp"
#include "command_channel.hpp"

#include "canopen/args.h"
#include "canopen/canbus_bus.h"
#include "canbus.h" // CANBUS_SPEC_FORMS
#include "canopen/master_cli.h"
#include "canopen/text.h"
#include "cli.hpp"
#include "jaco2_units.hpp"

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
                 "  -b, --bus SPEC         " CANBUS_SPEC_FORMS "\n"
                 "                         (default socketcan:vcan0)\n"
                 "  -r, --rate HZ          SYNC rate, 1..1000 (default 100)\n"
                 "  -n, --nodes N          nodes 1..N (default 9)\n"
                 "  -u, --lcm-url URL      LCM URL (default $LCM_DEFAULT_URL, else\n"
                 "                         %s: stays on this machine)\n"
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
                 "Environment: JACO2_RUN_ID=HEX, the run id (1 to 16 hex digits; make run sets\n"
                 "it), else one drawn at random; every message carries it, and commands must\n"
                 "(docs/telemetry.md, \"Runs\").\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 telemetry --bus socketcan:vcan0\n"
                 "  jaco2 telemetry --bus sim:/tmp/jaco2.bus --accept-commands\n"
                 "      (then, from another terminal: jaco2 joint 2 150)\n"
                 "  jaco2 telemetry --bus sim:/tmp/jaco2.bus --clock lockstep --accept-commands\n"
                 "  jaco2 telemetry -b socketcan:can0 --lcm-url 'udpm://239.255.76.67:7667?ttl=1'\n",
                 telemetry::kDefaultLcmUrl);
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
           bool accept, int64_t run_id)
        : m_(m), arm_(arm), lcm_(lcm), quiet_(quiet), bus_(bus), accept_(accept), run_id_(run_id)
    {
        m_.set_cycle_hook(this); /* after the Arm's constructor: chained below */
        m_.set_event_sink(&Daemon::sink, this);
    }

    telemetry::StatusBuilder &builder() { return builder_; }
    uint64_t published() const { return published_; }
    uint64_t events() const { return events_; }

    /* A status for every SYNC cycle: published as soon as the cycle's data is
     * in (on_cycle_data), or, when the next SYNC comes first (a node late or
     * silent), with what there is just before that SYNC goes out. None before
     * the first SYNC (no cycle yet): a status per SYNC sent, and no other. */
    void on_cycle(Master &m, int64_t now_us) override
    {
        arm_.on_cycle(m, now_us);
        if (!cycle_published_ && m.stats().sync_sent > 0) publish_status(m, now_us);
        cycle_published_ = false;
    }
    void on_cycle_data(Master &m, int64_t now_us) override
    {
        publish_status(m, now_us);
        cycle_published_ = true;
        publish_latency_.add(m.clock().now_us() - m.last_sync_us());
    }
    /* The status of the last SYNC when the run ends before its cycle closed
     * (no next SYNC comes to close it): with what there is, so that every
     * SYNC sent has its status. */
    void close_last_cycle(Master &m)
    {
        if (m.stats().sync_sent > 0 && status_.sync_count != m.stats().sync_sent)
            publish_status(m, m.clock().now_us());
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
        status_.run_id = run_id_;
        if (lcm_.publish(telemetry::kChannelStatus, &status_) == 0) published_++;
        std::array<jaco2::event_t, telemetry::kNodes> evs;
        const std::size_t n = mapper_.drive_changes(m, ut, now_us, evs);
        for (std::size_t i = 0; i < n; i++) publish_event(evs[i]);
    }

    void publish_event(jaco2::event_t ev)
    {
        ev.run_id = run_id_;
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
        ev.clock_us = m_.clock().now_us();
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

    /* Re-enabling takes a fresh command only: a recover sent again as it
     * was (this run's own LCM log played back) is no new request. False,
     * refusal posted, for one not sent after the last recover taken. */
    bool fresh_recover(const jaco2::command_t &c)
    {
        if (c.utime <= last_recover_utime_) {
            host_event(jaco2::event_t::KIND_REFUSED, c.seq,
                       "refused: command %lld: recover sent at %lld us, not after the last "
                       "recover (%lld us): a message sent again (a replayed log?); send a new one",
                       static_cast<long long>(c.seq), static_cast<long long>(c.utime),
                       static_cast<long long>(last_recover_utime_));
            return false;
        }
        last_recover_utime_ = c.utime;
        return true;
    }

    void run(const jaco2::command_t &c)
    {
        using jaco2::command_t;
        using jaco2::event_t;
        const long long seq = static_cast<long long>(c.seq);
        const std::string run_why = telemetry::check_run_id(c, run_id_);
        if (!run_why.empty()) {
            host_event(event_t::KIND_REFUSED, c.seq, "refused: command %lld: %s", seq, run_why.c_str());
            return;
        }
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
            if (!fresh_recover(c)) break;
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
        const std::size_t slot = e.node >= 1 && e.node <= telemetry::kNodes
                                     ? static_cast<std::size_t>(e.node - 1u)
                                     : telemetry::kNodes;
        if (e.type == EventType::emcy && slot < telemetry::kNodes) {
            d->builder_.limits().on_emcy(slot, e.code, e.error_register);
            const int k = d->m_.index_of(e.node); /* the master stored the frame before posting */
            d->builder_.can().on_emcy(slot, e.code, e.error_register,
                                      k >= 0 ? d->m_.node_at(static_cast<std::size_t>(k)).last_emcy.vendor
                                             : nullptr);
        }
        if (e.type == EventType::bootup) d->builder_.can().on_bootup(slot);
        d->publish_event(d->mapper_.map(d->m_, e, wall_us(), d->seq_));
    }

    Master &m_;
    motion::Arm &arm_;
    lcm::LCM &lcm_;
    bool quiet_;
    std::string bus_;
    bool accept_;
    int64_t run_id_;
    int64_t last_recover_utime_ = 0;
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
    std::string bus, url_text; /* what bus_spec and url point into, once parsed */
    double rate = 100, nodes = 9, bitrate = 1e6, duration = -1, sdo_ms = 200, hb_ms = 350,
           watch_ms = 500;
    double cmd_ms = -1;   /* the master's default */
    bool accept = false, quiet = false, lockstep = false;
};

/* The command line into cfg. -1: go on; otherwise the exit status. The
 * master's options (--rate, --nodes, the timeouts, --clock) are the
 * master's, with its ranges (canopen/master_cli.h); the short letters too. */
int parse_daemon_options(int argc, char **argv, DaemonConfig &cfg)
{
    const char *prog = "jaco2 telemetry";
    args::Parser p;
    std::string bus = cfg.bus_spec, url = cfg.url, text[canopen::kNumMasterOptions];
    double v[canopen::kNumMasterOptions] = {};
    p.text("-b,--bus", bus);
    for (std::size_t i = 0; i < canopen::kNumMasterOptions; i++) {
        const canopen::MasterOption &o = canopen::kMasterOptions[i];
        /* the daemon holds until stopped and moves at its own speed */
        if (o.letter == 'b' || o.letter == 'H' || o.letter == 's') continue;
        p.text(o.names, text[i], canopen::master_option_check(o.letter, v[i]));
    }
    p.text("-u,--lcm-url", url, [](const std::string &u, std::string &why) {
        if (telemetry::lcm_url_ok(u.c_str())) return true;
        why = "LCM URL '" + u + "': expected udpm://, tcpq://, memq:// or file://";
        return false;
    });
    p.flag("-c,--accept-commands", cfg.accept);
    p.number("--bitrate", cfg.bitrate, args::Range{10000, 8e6, "bit/s"});
    p.number("-d,--duration", cfg.duration, args::Range{0, 1e7, "s"});
    p.flag("-q,--quiet", cfg.quiet);
    const int rc = p.parse_or_help(prog, argc, argv, [] { usage(); });
    if (rc >= 0) return rc;
    if (!p.operands().empty()) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (%s --help)\n", prog,
                     p.operands()[0].c_str(), prog);
        return kExitUsage;
    }
    cfg.bus = bus;
    cfg.url_text = url;
    for (std::size_t i = 0; i < canopen::kNumMasterOptions; i++) {
        if (!p.given(canopen::kMasterOptions[i].name)) continue;
        switch (canopen::kMasterOptions[i].letter) {
        case 'r': cfg.rate = v[i]; break;
        case 'n': cfg.nodes = v[i]; break;
        case 'T': cfg.hb_ms = v[i]; break;
        case 'S': cfg.sdo_ms = v[i]; break;
        case 'W': cfg.watch_ms = v[i]; break;
        case 'C': cfg.cmd_ms = v[i]; break;
        case 'K': cfg.lockstep = v[i] != 0; break;
        default: break;
        }
    }
    cfg.bus_spec = cfg.bus.c_str();
    cfg.url = cfg.url_text.c_str();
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
        /* polls LCM for commands every 2 ms; nothing to poll: the master's
         * own deadlines only (each pump's end is a wake-up in lockstep) */
        const int64_t slice = c.accept ? 2000 : 50000;
        m.pump(std::min(slice, end_us - clock.now_us()));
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
    int64_t run_id = 0;
    std::string run_err;
    if (!telemetry::run_id_for_daemon(run_id, run_err)) {
        std::fprintf(stderr, "jaco2 telemetry: %s\n", run_err.c_str());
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
    if (cfg.fd && busp->data_bitrate_bps() != 0) cfg.data_bitrate_bps = busp->data_bitrate_bps();
    if (!canopen::frame_budget_ok(cfg, err, sizeof err)) {
        std::fprintf(stderr, "jaco2 telemetry: --rate %g on %s: %s\n", c.rate,
                     cfg.fd ? "this CAN FD bus" : "this classic bus", err);
        return kExitUsage;
    }
    Master m(*busp, *clockp, cfg);
    motion::Arm arm(m);
    Daemon d(m, arm, lcm, c.quiet, telemetry::canonical_bus(c.bus_spec), c.accept, run_id);
    d.builder().set_bitrate(c.bitrate);
    const int32_t pid = static_cast<int32_t>(getpid());
    if (c.accept && !take_commands(lcm, d, pid)) return kExitFailure;
    const canopen::FrameBudget budget = canopen::frame_budget(cfg);
    std::fprintf(stderr,
                 "jaco2 telemetry: bus %s%s%s, %zu nodes, SYNC %.0f Hz, PDO map %s (budget %.1f %% "
                 "of the bus, its heaviest cycle %.1f %% of a period), LCM %s, run %s, commands "
                 "%s%s\n",
                 c.bus_spec, c.lockstep ? " (lockstep clock)" : "",
                 cfg.fd ? " (CAN FD, PDOs as FD frames)" : "", cfg.count, c.rate,
                 m.pdo_map().name, budget.load_percent,
                 100.0 * budget.heaviest_cycle_bits * budget.rate_hz / cfg.bitrate_bps, c.url,
                 telemetry::run_id_text(run_id).c_str(),
                 c.accept ? "accepted on this run's own channel, named in "
                          : "off (--accept-commands turns them on)",
                 c.accept ? telemetry::command_channel_file(pid).c_str() : "");
    const bool up = serve(c, m, d, lcm);
    const double load = m.stats().bus_load_percent;   /* of the last second served */
    if (c.accept) telemetry::remove_command_channel(pid);
    if (m.cycling()) {
        canopen::master_exit_holding(m, "jaco2 telemetry", stderr);
        d.close_last_cycle(m);
    }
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
