/*
 * client.hpp -- the `jaco2` command line as a client of a running daemon
 * (docs/telemetry.md, "Commands while a daemon runs"): `jaco2 joint 2 150`
 * and its siblings first listen on LCM for a daemon's JACO2_STATUS; when one
 * is there the command goes to it as a jaco2.command_t on JACO2_COMMAND and
 * its answers (jaco2.event_t with the command's seq) are printed, so that
 * the command line never becomes a second CANopen master beside it.
 *
 * The pieces without I/O (a subcommand's request, JSON of a status or an
 * event, the comparison of two bus specs) come first; DaemonLink does the
 * LCM side.
 */
#ifndef JACO2_TELEMETRY_CLIENT_HPP
#define JACO2_TELEMETRY_CLIENT_HPP

#include "telemetry.hpp"

#include <lcm/lcm-cpp.hpp>

#include <climits>
#include <cstdint>
#include <string>
#include <vector>

namespace jaco2::telemetry {

/* How long the command line listens for a daemon's JACO2_STATUS before it
 * decides that none runs: 50 status periods at the daemon's default 100 Hz,
 * room for a daemon that stalls a few hundred ms on a loaded machine. */
constexpr int kLookForDaemonMs = 500;
/* A daemon answers a command (accepted or refused) between two SYNCs; this
 * long without an answer means it is stuck in a long command (zero-torque,
 * recover) or does not answer at all. */
constexpr int kAnswerTimeoutMs = 15000;
/* No status and no event from the daemon for this long: it is gone. Longer
 * than a recovery that brings the arm up again (no status meanwhile). */
constexpr int kSilenceTimeoutMs = 15000;

/* What a subcommand asks of a daemon. */
struct Request {
    enum class Type { command, status, up };
    Type type = Type::command;
    jaco2::command_t cmd{};   /* Type::command: kind, targets, speed; seq and utime unset */
};

/* The request of subcommand `sub` (joint, move, reset, fingers, zero-torque,
 * recover, status, up) with its operands. False when the operands are not the
 * subcommand's (the master's own parser then names the problem).
 * `joint N DEG` for N 7..9 is finger N-6 at DEG degrees of its motor, as the
 * master's `joint` takes it (converted to mm by the seed's 6800 deg over
 * JACO2_FINGER_TRAVEL_MM). speed is each cap's fraction (the master's --speed). */
bool make_request(const std::string &sub, const std::vector<std::string> &operands, double speed,
                  const kin::Model &model, Request &out);

/* "sim:PATH" with PATH made absolute and its links resolved (when it
 * exists), anything else as it is: the daemon publishes its bus this way,
 * and the command line compares its --bus with it. */
std::string canonical_bus(const char *spec);

/* "emcy", "node_lost", ..., "accepted", "done", "failed"; "kind N" for a
 * kind this host does not know. */
std::string event_kind_name(int8_t kind);

/* One event as a JSON line (no newline): utime, event, node, code,
 * command_seq, run_id (16 hex digits), text. */
std::string event_json(const jaco2::event_t &e);

/* `jaco2 status` through a daemon: the daemon (pid, bus, commands on) and
 * every node's NMT state, drive state, statusword, position, velocity,
 * current, temperature and fault code, as one JSON object. */
std::string status_json(const jaco2::arm_status_t &s);

/* Wall-clock microseconds since the Unix epoch (LCM's utime), and a
 * monotonic clock in milliseconds (timeouts). */
int64_t wall_us();
int64_t monotonic_ms();

/* How many of the nine drives a status shows operation enabled. */
int drives_enabled(const jaco2::arm_status_t &s);

/* Decodes one LCM message of type T; false when it is not one. */
template <typename T> bool decode_message(const lcm_recv_buf_t *rbuf, T &out)
{
    return rbuf->data_size <= static_cast<uint32_t>(INT32_MAX) &&
           out.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) >= 0;
}

/* The LCM side of the client: subscribed to JACO2_STATUS and JACO2_EVENT
 * from construction on, so that no answer is missed. */
class DaemonLink {
public:
    explicit DaemonLink(const char *url);
    ~DaemonLink();
    DaemonLink(const DaemonLink &) = delete;
    DaemonLink &operator=(const DaemonLink &) = delete;

    bool good() const { return ok_; }
    /* Waits up to ms for a status; true (and status() filled) when one came.
     * The first run heard is the one this link speaks to from then on: the
     * statuses and events of another run (another daemon on the URL) are
     * dropped. */
    bool look(int ms);
    const jaco2::arm_status_t &status() const { return status_; }
    /* Sends c, with the run id of the daemon heard (the daemon refuses any
     * other), on its command channel (its run's own, read from
     * command_channel_file(its pid)); false, err saying why, when
     * that file cannot be read or LCM could not send. */
    bool send(const jaco2::command_t &c, std::string &err);
    /* Handles what arrives within ms; events are queued for next_event(). */
    void handle(int ms);
    bool next_event(jaco2::event_t &e);
    /* Milliseconds since the daemon was last heard (status or event). */
    int64_t silent_ms() const;

private:
    static void on_status(const lcm_recv_buf_t *rbuf, const char *, void *user);
    static void on_event(const lcm_recv_buf_t *rbuf, const char *, void *user);

    lcm::LCM lcm_;
    bool ok_ = false;
    bool have_status_ = false;
    jaco2::arm_status_t status_{};
    std::vector<jaco2::event_t> events_;
    std::size_t next_ = 0;
    int64_t last_heard_ms_ = 0;
    lcm_subscription_t *sub_status_ = nullptr, *sub_event_ = nullptr;
};

}  // namespace jaco2::telemetry

#endif
