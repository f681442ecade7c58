/*
 * cli.cpp -- subcommand table, argument parsing and JSON for `jaco2`.
 * No I/O here (see cli.hpp).
 */
#include "cli.hpp"

#include "canopen/args.h"

#include <Eigen/Geometry>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace jaco2::cli {

const Command kCommands[] = {
    {"fk", "--deg|--rad Q1 Q2 Q3 Q4 Q5 Q6 [--frames] [--ignore-limits]",
     "forward kinematics: pose of the hand's centre in the base frame (JSON)", cmd_fk},
    {"gravity", "--deg|--rad Q1 Q2 Q3 Q4 Q5 Q6 [--ignore-limits]",
     "gravity torque each joint holds at a pose, N.m (JSON)", cmd_gravity},
    {"accel", "--deg|--rad Q1 Q2 Q3 Q4 Q5 Q6 [--ignore-limits]",
     "what each joint's accelerometer reads at rest at a pose, m/s^2 (JSON)", cmd_accel},
    {"up", "[--bus SPEC] [--hold SEC]",
     "bring the arm up and hold it (events as JSON lines); beside a daemon: is it up?", cmd_up},
    {"status", "[--bus SPEC]", "every node's state (JSON): the daemon's view, else a bring-up",
     cmd_status},
    {"move", "Q1 Q2 Q3 Q4 Q5 Q6 [--bus SPEC] [--no-wait]",
     "move the six joints to these angles (deg), all arriving together", cmd_move},
    {"joint", "N DEG [--bus SPEC] [--no-wait]", "move joint N (1-6) or finger N (7-9) to DEG",
     cmd_joint},
    {"reset", "[--bus SPEC] [--no-wait]", "joints to the reset position (180 deg)", cmd_reset},
    {"fingers", "open|close [--bus SPEC] [--no-wait]", "open or close the three fingers",
     cmd_fingers},
    {"zero-torque", "[--bus SPEC]", "the seed's torque-sensor zero procedure", cmd_zero_torque},
    {"recover", "[--bus SPEC]",
     "clear faults and re-enable every drive, holding where it is", cmd_recover},
    {"telemetry", "[--bus SPEC] [--lcm-url URL] [--accept-commands]",
     "the host daemon: bring-up, SYNC cycle, arm status and events on LCM", cmd_telemetry},
    {"monitor", "[--once] [--lcm-url URL]", "live terminal view of the LCM telemetry", cmd_monitor},
    {"sdo", "read|write NODE INDEX:SUB [VALUE] [--bus SPEC] [--raw]",
     "read or write one object of a node (SDO), with its name, type and unit", cmd_sdo},
    {"scan", "[--bus SPEC] [--ids A-B] [--sdo-timeout MS]",
     "find the nodes on the bus: ID, NMT state, device name, identity", cmd_scan},
    {"plot", "RUN [--out DIR]", "PNG plots of a make run folder (build/runs/latest)", cmd_plot},
};
const std::size_t kNumCommands = sizeof kCommands / sizeof kCommands[0];

const Command *find_command(const char *name)
{
    for (std::size_t i = 0; i < kNumCommands; ++i) {
        if (std::strcmp(kCommands[i].name, name) == 0) {
            return &kCommands[i];
        }
    }
    return nullptr;
}

std::string command_names()
{
    std::string s;
    for (std::size_t i = 0; i < kNumCommands; ++i) {
        if (i > 0) {
            s += ", ";
        }
        s += kCommands[i].name;
    }
    return s;
}

namespace {

/* The pose options' parser (with --frames or without), made once a thread
 * and parsed again for every call: the options' values land here. */
struct JointParser {
    explicit JointParser(bool allow_frames)
    {
        p.values("--deg", deg);
        p.values("--rad", rad);
        p.flag("--ignore-limits", ignore_limits);
        if (allow_frames) p.flag("--frames", frames);
    }
    args::Result parse(int argc, char *const *argv)
    {
        deg.clear();
        rad.clear();
        ignore_limits = false;
        frames = false;
        return p.parse(argc, argv);
    }
    args::Parser p;
    std::vector<std::string> deg, rad;
    bool ignore_limits = false, frames = false;
};

}  // namespace

bool parse_joint_args(int argc, char *const *argv, bool allow_frames, JointArgs &out,
                      std::string &error)
{
    out = JointArgs{};
    thread_local JointParser with_frames(true), without_frames(false);
    JointParser &jp = allow_frames ? with_frames : without_frames;
    const args::Result r = jp.parse(argc, argv);
    const args::Parser &p = jp.p;
    const std::vector<std::string> &deg = jp.deg, &rad = jp.rad;
    out.ignore_limits = jp.ignore_limits;
    out.frames = jp.frames;
    if (r == args::Result::help) {
        out.help = true;
        return true;
    }
    if (r == args::Result::error) {
        error = p.error();
        return false;
    }
    double dummy = 0.0;
    if (!p.operands().empty()) {
        const std::string &a = p.operands()[0];
        error = parse_number(a.c_str(), dummy)
                    ? "unexpected number '" + a + "' (six angles follow --deg or --rad, no more)"
                    : "unexpected argument '" + a + "'";
        return false;
    }
    const int given = p.occurrences("--deg") + p.occurrences("--rad");
    if (given > 1) {
        error = "joint angles given twice (one --deg or --rad only)";
        return false;
    }
    if (given == 0) {
        error = "missing joint angles (--deg Q1 .. Q6 or --rad Q1 .. Q6)";
        return false;
    }
    const bool in_deg = p.given("--deg");
    const std::vector<std::string> &q = in_deg ? deg : rad;
    for (std::size_t n = 0; n < q.size() && n < 6; ++n) {
        double v = 0.0;
        if (!parse_number(q[n].c_str(), v)) {
            error = "joint " + std::to_string(n + 1) + " angle '" + q[n] + "' is not a finite number";
            return false;
        }
        const Eigen::Index k = static_cast<Eigen::Index>(n);
        out.q_arm_deg(k) = in_deg ? v : v * kin::kRadToDeg;
        out.q_arm_rad(k) = in_deg ? v * kin::kDegToRad : v;
        if (!std::isfinite(out.q_arm_deg(k))) { /* --rad 1e308: no finite degrees */
            error = "joint " + std::to_string(n + 1) + " angle '" + q[n] + "' rad is out of range";
            return false;
        }
    }
    if (q.size() > 6) {
        error = parse_number(q[6].c_str(), dummy)
                    ? "unexpected number '" + q[6] + "' (six angles follow --deg or --rad, no more)"
                    : "unexpected argument '" + q[6] + "'";
        return false;
    }
    if (q.size() < 6) {
        error = std::string("expected 6 joint angles after ") + (in_deg ? "--deg" : "--rad") + ", got " +
                std::to_string(q.size());
        return false;
    }
    out.have_angles = true;
    return true;
}

std::string json_number(double v)
{
    if (std::fabs(v) < 1e-12) {
        v = 0.0; /* no "-0", no 6e-17 */
    }
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.12g", v);
    return buf;
}

std::string limits_message(const kin::Model &model, const kin::Vector6d &q_arm_deg)
{
    const int j = kin::first_joint_outside_limits(model, q_arm_deg);
    if (j < 0) {
        return "";
    }
    const kin::JointLimits &l = model.limits[static_cast<std::size_t>(j)];
    return "joint " + std::to_string(j + 1) + " at " + json_number(q_arm_deg(j)) +
           " deg is outside its software limits [" + json_number(l.min_deg) + ", " +
           json_number(l.max_deg) + "] deg";
}

namespace {

std::string vec3(const Eigen::Vector3d &v)
{
    return "[" + json_number(v.x()) + ", " + json_number(v.y()) + ", " + json_number(v.z()) + "]";
}

std::string pose_fields(const Eigen::Isometry3d &X)
{
    const Eigen::Matrix3d R = X.linear();
    Eigen::Quaterniond q(R);
    q.normalize();
    if (q.w() < 0.0) {
        q.coeffs() = -q.coeffs();
    }
    std::string s = "\"position_m\": " + vec3(X.translation());
    s += ", \"quaternion_xyzw\": [" + json_number(q.x()) + ", " + json_number(q.y()) + ", " +
         json_number(q.z()) + ", " + json_number(q.w()) + "]";
    s += ", \"rotation\": [" + vec3(R.row(0).transpose()) + ", " + vec3(R.row(1).transpose()) +
         ", " + vec3(R.row(2).transpose()) + "]";
    return s;
}

std::string vec6(const kin::Vector6d &v)
{
    std::string s = "[";
    for (Eigen::Index i = 0; i < 6; ++i) {
        s += (i > 0 ? ", " : "") + json_number(v(i));
    }
    return s + "]";
}

} // namespace

std::string fk_json(const kin::Data &data, bool frames)
{
    std::string s = "{" + pose_fields(data.X_BT);
    if (frames) {
        s += ", \"frames\": [";
        for (std::size_t i = 1; i <= kin::kNumJoints; ++i) {
            s += (i > 1 ? ", {" : "{") + pose_fields(data.X_Bi[i]) + "}";
        }
        s += "]";
    }
    return s + "}";
}

std::string gravity_json(const kin::Data &data)
{
    return "{\"joint_angles_deg\": " + vec6(kin::deg_from_rad(data.q_arm_rad)) +
           ", \"tau_g_Nm\": " + vec6(data.tau_g_Nm) + "}";
}

std::string accel_json(const kin::Data &data)
{
    std::string s = "{\"frame\": \"actuator frame A of each joint (z along its positive axis)\", "
                    "\"accel_at_rest_m_s2\": [";
    for (std::size_t i = 0; i < kin::kNumJoints; ++i) {
        s += (i > 0 ? ", " : "") + vec3(data.accel_at_rest_m_s2[i]);
    }
    return s + "]}";
}

} // namespace jaco2::cli
