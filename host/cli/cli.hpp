/*
 * cli.hpp -- the pieces of the `jaco2` command that carry no I/O, so that the
 * unit tests can reach them: the subcommand table, the argument parsers and
 * the JSON formatting.
 *
 * Adding a subcommand: write `int cmd_NAME(int argc, char **argv)` (argv[0]
 * is the subcommand's name; its options parsed by canopen/args.h, help on
 * stdout, problems on stderr, exit status as returned) in a
 * file of host/cli/, declare it here, and add one row to kCommands in
 * cli.cpp. The dispatcher, `jaco2 --help` and the "unknown subcommand"
 * message follow the table.
 */
#ifndef JACO2_CLI_HPP
#define JACO2_CLI_HPP

#include "canopen/text.h"
#include "jaco2_kin.hpp"
#include "jaco2_od_host.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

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

/* ---- the object dictionary (cli_od.cpp; the generated table) --------- */

/* The entry index:sub of the generated table, or nullptr. */
const od::OdEntry *od_find(uint16_t index, uint8_t sub);
/* "0x1017:00 Producer heartbeat time", "0x1018:02 Identity object: Product
 * code", "0x5000:00 (not in the JACO2 object dictionary)". */
std::string od_label(uint16_t index, uint8_t sub);
/* 1..127; false with the problem in error. */
bool parse_node_id(const char *text, uint8_t &node, std::string &error);
/* "0x6064:0", "6064:00", "0x1018:0x02", "1017" (sub 0): the index in hex,
 * the sub-index decimal or 0x hex. */
bool parse_od_address(const char *text, uint16_t &index, uint8_t &sub, std::string &error);
/* A value read: "100 ms (0x0064)", "-5 0.001 deg", "\"JACO2 ...\"", or the
 * raw bytes "[2 bytes: 64 00]" for an unknown entry or a size that differs
 * from the entry's. */
std::string od_value_text(const od::OdEntry *e, const uint8_t *buf, std::size_t len);
std::string od_raw_text(const uint8_t *buf, std::size_t len);
/* The kind (index of od::kKindNames) of a product code (0x1018:2), or -1. */
int od_kind_of_product(uint32_t product_code);
/* Whether e's range differs between kinds (then a write reads 0x1018:2). */
bool od_range_depends_on_kind(const od::OdEntry &e);
/* "" when a read may go out, else why not (a write-only entry). */
std::string od_read_refusal(uint16_t index, uint8_t sub);
/* The bytes of writing `value` to e on a node of `kind` (-1: unknown, the
 * first kind's range); false, with the problem and the abort code the node
 * would send in error, when e is read-only or the value is outside e's range
 * or not a number. */
bool od_encode(const od::OdEntry &e, int kind, const char *value, uint8_t *buf, std::size_t cap,
               std::size_t &len, std::string &error);
/* "C8 00", "c800", "C8:00" into bytes; false with the problem in error. */
bool od_parse_raw(const char *text, uint8_t *buf, std::size_t cap, std::size_t &len,
                  std::string &error);

/* `jaco2 sdo` and `jaco2 scan` (cli_sdo.cpp). */
int cmd_sdo(int argc, char **argv);
int cmd_scan(int argc, char **argv);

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
