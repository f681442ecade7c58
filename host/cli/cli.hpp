/*
 * cli.hpp -- the pieces of the `jaco2` command that carry no I/O, so that the
 * unit tests can reach them: the subcommand table, the argument parsers and
 * the JSON formatting.
 *
 * Adding a subcommand: write `int cmd_NAME(int argc, char **argv)` (argv[0]
 * is the subcommand's name, usage on stderr, exit status as returned) in a
 * file of host/cli/, declare it here, and add one row to kCommands in
 * cli.cpp. The dispatcher, `jaco2 --help` and the "unknown subcommand"
 * message follow the table.
 */
#ifndef JACO2_CLI_HPP
#define JACO2_CLI_HPP

#include "canopen/text.h"
#include "jaco2_kin.hpp"

#include <cstddef>
#include <string>

namespace jaco2::cli {

/* Exit statuses: 0 success, 1 bad arguments (can-utils style), 2 a failure
 * after the arguments were accepted (a bus or a system call). */
constexpr int kExitOk = 0;
constexpr int kExitUsage = 1;
constexpr int kExitFailure = 2;

struct Command {
    const char *name;
    const char *synopsis; /* the arguments, for the overview */
    const char *summary;  /* one line */
    int (*run)(int argc, char **argv);
};

/* The table of subcommands and its length. */
extern const Command kCommands[];
extern const std::size_t kNumCommands;

/* The row named `name`, or nullptr. */
const Command *find_command(const char *name);

/* "fk, gravity, accel" -- the names of the table, for messages. */
std::string command_names();

/* Joint angles given on a command line: `--deg Q1 .. Q6` or `--rad Q1 .. Q6`,
 * plus the flags of the subcommand. */
struct JointArgs {
    kin::Vector6d q_arm_rad = kin::Vector6d::Zero();
    kin::Vector6d q_arm_deg = kin::Vector6d::Zero();
    bool have_angles = false;
    bool ignore_limits = false; /* --ignore-limits */
    bool frames = false;        /* --frames (fk only) */
    bool help = false;          /* -h / --help */
};

/* Parses argv[1..argc-1] (argv[0] is the subcommand). allow_frames says
 * whether --frames is accepted. Returns true on success; on failure `error`
 * names the problem (without the program's name) and false is returned.
 * Numbers must be finite decimals (strtod syntax, nothing trailing). */
bool parse_joint_args(int argc, char *const *argv, bool allow_frames, JointArgs &out,
                      std::string &error);

/* Parses one finite number: the host's one parser (canopen/text.h). */
using jaco2::text::parse_number;

/* "joint 2 at 20 deg is outside its software limits [50, 310] deg", or ""
 * when every joint is within its limits. */
std::string limits_message(const kin::Model &model, const kin::Vector6d &q_arm_deg);

/* JSON of the tool pose in data (forward_kinematics() done):
 * {"position_m": [x, y, z], "quaternion_xyzw": [x, y, z, w],
 *  "rotation": [[r00, r01, r02], [..], [..]]} (rows of R_BT; the quaternion
 * has w >= 0). With frames, a "frames" array holds the same three fields for
 * DH frames 1..6. */
std::string fk_json(const kin::Data &data, bool frames);

/* {"joint_angles_deg": [...], "tau_g_Nm": [...]} (gravity_torques() done). */
std::string gravity_json(const kin::Data &data);

/* {"frame": "...", "accel_at_rest_m_s2": [[x, y, z] x6]}
 * (accelerometers_at_rest() done). */
std::string accel_json(const kin::Data &data);

/* One number as JSON: 12 significant digits; a magnitude below 1e-12 (the
 * rounding noise of the trigonometry, a picometre or a nano-degree here)
 * and -0 print as 0. */
std::string json_number(double v);

/* The subcommands of this file set (cli_kin.cpp). */
int cmd_fk(int argc, char **argv);
int cmd_gravity(int argc, char **argv);
int cmd_accel(int argc, char **argv);

/* The host's daemon and live view (host/telemetry/daemon.cpp, cli_monitor.cpp). */
int cmd_telemetry(int argc, char **argv);
int cmd_monitor(int argc, char **argv);
int cmd_plot(int argc, char **argv);
/* The arm's commands (host/telemetry/cli_master.cpp): through a running daemon
 * when one is heard on LCM, else the CANopen master itself (master_cli()). */
int cmd_up(int argc, char **argv);
int cmd_status(int argc, char **argv);
int cmd_move(int argc, char **argv);
int cmd_joint(int argc, char **argv);
int cmd_reset(int argc, char **argv);
int cmd_fingers(int argc, char **argv);
int cmd_zero_torque(int argc, char **argv);
int cmd_recover(int argc, char **argv);

} // namespace jaco2::cli

#endif /* JACO2_CLI_HPP */
