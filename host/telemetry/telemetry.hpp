/*
 * telemetry.hpp -- the host's LCM telemetry (docs/telemetry.md): what the
 * CANopen master knows of the arm, turned into jaco2.arm_status_t once per
 * SYNC cycle and jaco2.event_t as things happen; jaco2.command_t checked
 * before anything moves.
 *
 * Nothing here does I/O: the daemon (daemon.cpp, `jaco2 telemetry`) owns the
 * bus, the Master, the Arm and the LCM instance and calls these pieces. They
 * are checked end to end by the telemetry suites (tests/telemetry/); the
 * command line's pieces (client.hpp) by tests/host/test_telemetry.cpp.
 *
 * Units: the master keeps the nodes' own units (0.001 deg, per mille of the
 * rated current 0x6075 / rated torque 0x6076, 0.1 degC, mm/s^2); the LCM
 * types carry SI-ish units named in every field (_deg, _A, _Nm, _degC,
 * _m_s2), converted with the factors of build/gen/jaco2_units.hpp (from
 * firmware/od/jaco2_units.py, as the DBC files). The rated values are the nodes' own (read over SDO after the
 * bring-up, Rated::read()), the factory values (jaco2_arm.h) until then.
 */
#ifndef JACO2_TELEMETRY_HPP
#define JACO2_TELEMETRY_HPP

#include "canopen/arm.h"
#include "canopen/master.h"
#include "jaco2_kin.hpp"

#include <jaco2/arm_status_t.hpp>
#include <jaco2/command_t.hpp>
#include <jaco2/event_t.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace jaco2::telemetry {

/* Channel names (docs/telemetry.md). */
constexpr const char *kChannelStatus = "JACO2_STATUS";
constexpr const char *kChannelEvent = "JACO2_EVENT";
constexpr const char *kChannelCommand = "JACO2_COMMAND";
/* The LCM URL when none is given: LCM's own default, which stays on the
 * machine (ttl=0). Written here once: the programs of the project pass no
 * URL (LCM then reads $LCM_DEFAULT_URL, else takes this one) or print it from
 * here (`jaco2 monitor --default-lcm-url`, which the Python tools and the
 * scripts ask). */
constexpr const char *kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/* $LCM_DEFAULT_URL when set, else kDefaultLcmUrl (the daemon, the command
 * line and the monitor agree on it). */
const char *default_lcm_url();

/* ---- runs (docs/telemetry.md, "Runs") ---- */
/* A fresh run id: 64 random bits, never 0. */
int64_t new_run_id();
/* 1 to 16 hex digits (an optional 0x), not 0: false otherwise. */
bool parse_run_id(const char *text, int64_t &out);
/* The run id as 16 lowercase hex digits (how every tool prints it). */
std::string run_id_text(int64_t id);
/* $JACO2_RUN_ID when set (make run sets it), else new_run_id(). False, with
 * err naming the problem, when $JACO2_RUN_ID is set but no run id. */
bool run_id_for_daemon(int64_t &out, std::string &err);
/* The run id rule of the daemon of run `run` for command c: "" when it may
 * be carried out, else why not. The command must carry this run's id;
 * 0 (none) is taken for KIND_STOP only (a stop is always safe); another
 * run's id is refused (a command for another run, or a replayed log). */
std::string check_run_id(const jaco2::command_t &c, int64_t run);
/* A provider LCM has: udpm://, tcpq://, memq:// or file://. */
bool lcm_url_ok(const char *url);

constexpr std::size_t kJoints = 6;
constexpr std::size_t kFingers = 3;
constexpr std::size_t kNodes = 9;

/* Rated current (0x6075, mA) and torque (0x6076, mNm) of nodes 1..9. */
struct Rated {
    std::array<uint32_t, kNodes> current_mA{};
    std::array<uint32_t, kNodes> torque_mNm{};
    std::array<bool, kNodes> from_node{};   /* read from the node, not the factory value */

    /* The factory values of the nodes' object dictionary (jaco2_arm.h,
     * docs/arm.md): 0x6075, the seed's maximum repetitive current, and 0x6076,
     * the rated torque, a project decision (not in the seed; docs/decisions.md). */
    static Rated seed();
    /* Reads 0x6075 and 0x6076 of every node of m over SDO (not from inside a
     * cycle hook: it pumps). A failed read keeps the factory value. Returns the
     * number of nodes read. */
    std::size_t read(canopen::Master &m);
};

/* Which LIMIT_* bits hold each node back. The nodes say "a limit holds"
 * (statusword bit 11) and name it by EMCY when it has held for a while
 * (0x8612 position, 0x8400 speed, 0x2311/0x2312 current, 0x4210 derating); an
 * EMCY error reset (0x0000) names none, only the error register that remains.
 * So a bit is set by its EMCY and by what the state shows (at the cap, at the
 * software limit, cap below 100 %), and cleared when the state shows it gone:
 * statusword bit 11 clear drops position, speed and current, the error
 * register losing the bit class drops it, a cap back at 100 % drops thermal. */
class LimitTracker {
public:
    void on_emcy(std::size_t node_index, uint16_t code, uint8_t error_register);
    /* The bits of node index i now, from the EMCYs seen and its state. */
    int32_t update(std::size_t node_index, const canopen::NodeState &n,
                   const motion::AxisLimits &lim);

private:
    std::array<int32_t, kNodes> emcy_bits_{};
};

/* The CAN controller state of each node as the host sees it
 * (arm_status_t.node_can_state, CAN_STATE_*), from the node's EMCYs: 0x8120
 * error passive; an error reset (0x0000) whose error register has no
 * communication bit (0x10) left, error active again (while another
 * communication error stands, the state stays passive: the reset names no
 * code); 0x8140 back from bus-off, error active, its byte 3 added to the
 * node's bus-off count; a boot-up, error active. A node in bus-off sends
 * nothing: lost while error passive is shown as bus-off, and heard again
 * without an 0x8140 as error passive again. */
class CanStateTracker {
public:
    void on_emcy(std::size_t node_index, uint16_t code, uint8_t error_register,
                 const uint8_t vendor[5]);
    void on_bootup(std::size_t node_index);
    /* The CAN_STATE_* of node index i now (lost: see above). */
    int8_t update(std::size_t node_index, const canopen::NodeState &n);
    int32_t bus_offs(std::size_t node_index) const
    {
        return node_index < kNodes ? bus_offs_[node_index] : 0;
    }

private:
    std::array<bool, kNodes> passive_{};
    std::array<int32_t, kNodes> bus_offs_{};
};

/* Bus load over a sliding window of about one second, from the master's own
 * count of on-wire bits (sent and received: on CAN every node sees every
 * frame). */
class BusLoad {
public:
    explicit BusLoad(double bitrate_bps = 1e6) : bitrate_(bitrate_bps) {}
    /* Adds a sample (now, total bits) and returns the load in percent over
     * the window (0 until two samples span some time). */
    double sample(int64_t now_us, uint64_t total_bits);

private:
    static constexpr std::size_t kRing = 256;
    double bitrate_;
    std::array<int64_t, kRing> t_{};
    std::array<uint64_t, kRing> bits_{};
    std::size_t head_ = 0, len_ = 0;
};

/* Fills arm_status_t from the master's state. */
class StatusBuilder {
public:
    StatusBuilder();

    Rated &rated() { return rated_; }
    LimitTracker &limits() { return limits_; }
    CanStateTracker &can() { return can_; }
    void set_bitrate(double bps) { load_ = BusLoad(bps); }

    /* The whole message for one SYNC. utime_us is wall-clock time (the LCM
     * convention), now_us the master's monotonic time (heartbeat ages). The
     * end-effector pose is FK of the published joint positions. */
    void build(const canopen::Master &m, const motion::Arm &arm, int64_t utime_us,
               int64_t now_us, jaco2::arm_status_t &out);

    const kin::Model &model() const { return model_; }

private:
    /* One node's fields of the status (slot: 0..5 joints, 6..8 fingers). */
    void fill_node(const canopen::NodeState &n, std::size_t slot, const motion::AxisLimits &lim,
                   int64_t now_us, jaco2::arm_status_t &s);
    /* The host's models at the published pose: gravity torques, expected
     * accelerometers, the end effector's pose. */
    void fill_models(jaco2::arm_status_t &s);
    kin::Model model_;
    kin::Data data_;
    Rated rated_;
    LimitTracker limits_;
    CanStateTracker can_;
    BusLoad load_;
};

/* CiA 402 drive state / NMT state as the LCM constants. */
int8_t lcm_drive_state(const canopen::NodeState &n);
int8_t lcm_nmt_state(const canopen::NodeState &n);
int8_t lcm_drive_state(canopen::DriveState d);
int8_t lcm_nmt_state(canopen::NmtState s);
/* The master's words for an LCM drive / NMT constant ("operation enabled",
 * "operational"); "unknown" / "lost" for DRIVE_STATE_UNKNOWN / NMT_LOST. */
const char *drive_state_name(int8_t lcm_drive);
const char *nmt_state_name(int8_t lcm_nmt);
/* "error active", "error passive", "bus-off" for a CAN_STATE_*; "unknown" else. */
const char *can_state_name(int8_t lcm_can);

/* Turns master events into event_t, and watches the drive states for the
 * ones the master does not post (a drive leaving FAULT). */
class EventMapper {
public:
    /* The event_t of a master event. emcy_data comes from the node's last
     * EMCY (the master stores it before posting). command_seq is the seq of
     * the command being carried out (refusals), else 0. */
    jaco2::event_t map(const canopen::Master &m, const canopen::Event &e, int64_t utime_us,
                       int64_t command_seq) const;
    /* KIND_FAULT_RESET events for drives that left FAULT since the last
     * call, seen at utime_us (wall) and clock_us (the master's clock);
     * returns how many were written into out (at most kNodes). */
    std::size_t drive_changes(const canopen::Master &m, int64_t utime_us, int64_t clock_us,
                              std::array<jaco2::event_t, kNodes> &out);

private:
    std::array<int8_t, kNodes> last_drive_{{-1, -1, -1, -1, -1, -1, -1, -1, -1}};
};

/* "joint 2", "finger 1": the actuator of a node ID. */
std::string node_name(uint8_t node_id);

/* Checks a command before it is carried out: kind known, speed_fraction in
 * (0, 1], every masked target finite and within the actuator's limits (the
 * node's, never wider than the seed's), at least one mask set for moves.
 * Returns "" when it may go, else why not ("joint 2 target 20 deg is outside
 * [50, 310] deg"). */
std::string check_command(const jaco2::command_t &c, const motion::Arm &arm,
                          const kin::Model &model);

/* The goal of every axis (mdeg) for a checked KIND_MOVE_JOINTS or
 * KIND_MOVE_FINGERS command: masked axes from the command, the others at
 * what the arm commands now. */
motion::Targets command_goal(const jaco2::command_t &c, const motion::Arm &arm,
                             const kin::Model &model);

/* A text as LCM strings carry it here: printable ASCII only (lcm-spy decodes
 * byte per char); anything else becomes '?'. */
std::string ascii(const char *text);

}  // namespace jaco2::telemetry

#endif
