/*
 * cli_kin.cpp -- the kinematics subcommands of `jaco2`: fk, gravity, accel.
 * They need no bus: the arm's own angles in, JSON on stdout.
 */
#include "cli.hpp"

#include <cstdio>
#include <string>

namespace jaco2::cli {

namespace {

void usage(const char *name, const char *what, bool frames)
{
    std::fprintf(stdout,
                 "Usage: jaco2 %s --deg Q1 Q2 Q3 Q4 Q5 Q6 [options]\n"
                 "       jaco2 %s --rad Q1 Q2 Q3 Q4 Q5 Q6 [options]\n"
                 "\n"
                 "%s\n"
                 "Q1..Q6 are the arm's own joint angles (the angles the actuators report),\n"
                 "in degrees (--deg) or radians (--rad). The base frame is DH frame 0 of the\n"
                 "seed's model (z up along joint 1's axis); see docs/kinematics.md.\n"
                 "\n"
                 "Options:\n"
                 "  --ignore-limits  compute even where a joint is beyond its software limits\n"
                 "%s"
                 "  -h, --help       this text\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 %s --deg 180 180 180 180 180 180      # the reset position\n"
                 "  jaco2 %s --deg 180 270 90 180 180 0         # the seed's DH-frame figure\n"
                 "  jaco2 %s --deg 0 180 180 0 0 180            # the torque-zero position\n",
                 name, name, what,
                 frames ? "  --frames         add the pose of every DH frame 1..6\n" : "", name,
                 name, name);
}

/* Parses, checks the limits, runs FK. Returns -1 to go on, or an exit status. */
int prepare(int argc, char **argv, const char *what, bool frames, const kin::Model &model,
            kin::Data &data, JointArgs &args)
{
    std::string error;
    if (!parse_joint_args(argc, argv, frames, args, error)) {
        std::fprintf(stderr, "jaco2 %s: %s (jaco2 %s --help)\n", argv[0], error.c_str(),
                     argv[0]);
        return kExitUsage;
    }
    if (args.help) {
        usage(argv[0], what, frames);
        return kExitOk;
    }
    if (!args.ignore_limits) {
        const std::string m = limits_message(model, args.q_arm_deg);
        if (!m.empty()) {
            std::fprintf(stderr, "jaco2 %s: %s (--ignore-limits to compute anyway)\n", argv[0],
                         m.c_str());
            return kExitUsage;
        }
    }
    kin::forward_kinematics(model, data, args.q_arm_rad);
    return -1;
}

} // namespace

int cmd_fk(int argc, char **argv)
{
    const kin::Model model = kin::make_model();
    kin::Data data;
    JointArgs args;
    const int rc = prepare(argc, argv,
                           "Prints the pose of the tool frame (the centre of the hand) in the base\n"
                           "frame as one JSON object: position_m, quaternion_xyzw, rotation (rows).",
                           true, model, data, args);
    if (rc >= 0) {
        return rc;
    }
    std::printf("%s\n", fk_json(data, args.frames).c_str());
    return kExitOk;
}

int cmd_gravity(int argc, char **argv)
{
    const kin::Model model = kin::make_model();
    kin::Data data;
    JointArgs args;
    const int rc = prepare(argc, argv,
                           "Prints the torque each joint must produce (N.m, in its own positive\n"
                           "direction) to hold the pose against gravity, from the seed's masses.",
                           false, model, data, args);
    if (rc >= 0) {
        return rc;
    }
    kin::gravity_torques(model, data);
    std::printf("%s\n", gravity_json(data).c_str());
    return kExitOk;
}

int cmd_accel(int argc, char **argv)
{
    const kin::Model model = kin::make_model();
    kin::Data data;
    JointArgs args;
    const int rc = prepare(argc, argv,
                           "Prints what each joint's accelerometer reads with the arm at rest\n"
                           "(m/s^2, in each actuator's frame A: fixed to its housing, z along the joint's\n"
                           "positive axis; docs/kinematics.md).",
                           false, model, data, args);
    if (rc >= 0) {
        return rc;
    }
    kin::accelerometers_at_rest(model, data);
    std::printf("%s\n", accel_json(data).c_str());
    return kExitOk;
}

} // namespace jaco2::cli
