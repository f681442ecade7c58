/*
 * fuzz_pose.cpp -- the jaco2 command line's pose parser
 * (host/cli/cli.cpp, parse_joint_args: `--deg|--rad Q1 .. Q6` with
 * --frames, --ignore-limits, -h of fk, gravity and accel) on any argument
 * vector: the input split at NUL bytes into up to 16 arguments (argv[0]
 * the subcommand), --frames allowed or not by its first byte. The harness
 * links cli.cpp alone (its subcommand table is left out by the linker's
 * garbage collection), not the whole command.
 *
 * Checks, beside the sanitizers (fz_fail otherwise):
 *   - accepted without -h: the angles were given, each finite, and the
 *     degrees and radians agree (to rounding); --frames only where allowed;
 *   - accepted: every argument was one the parser knows (six numbers after
 *     the one --deg or --rad, the flags);
 *   - refused: a non-empty error text that names no more than it was given
 *     (at most the arguments' length plus a message's worth).
 */
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"

extern "C" {
#include "fuzz_input.h"
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) {
        return 0;
    }
    const bool allow_frames = (data[0] & 1u) != 0;
    std::vector<std::string> args{"fk"};
    std::string cur;
    for (size_t i = 1; i < size && args.size() < 16; i++) {
        if (data[i] == 0) {
            args.push_back(cur);
            cur.clear();
        } else {
            cur += static_cast<char>(data[i]);
        }
    }
    if (args.size() < 16) {
        args.push_back(cur);
    }
    std::vector<char *> argv;
    size_t total = 0;
    for (auto &a : args) {
        argv.push_back(&a[0]);
        total += a.size();
    }
    argv.push_back(nullptr);
    const int argc = static_cast<int>(args.size());

    jaco2::cli::JointArgs out;
    std::string error;
    const bool ok = jaco2::cli::parse_joint_args(argc, argv.data(), allow_frames, out, error);
    if (!ok) {
        if (error.empty()) fz_fail("refused without saying why");
        if (error.size() > total + 200) fz_fail("an error text longer than what it was given");
        return 0;
    }
    if (out.help) {
        return 0;
    }
    if (!out.have_angles) fz_fail("accepted without the angles");
    if (out.frames && !allow_frames) fz_fail("--frames accepted where it is not");
    for (int k = 0; k < 6; k++) {
        const double d = out.q_arm_deg(k), r = out.q_arm_rad(k);
        if (!std::isfinite(d) || !std::isfinite(r)) fz_fail("an angle that is not finite");
        if (std::fabs(d * M_PI / 180.0 - r) > 1e-9 * (1.0 + std::fabs(r)))
            fz_fail("degrees and radians disagree");
    }
    int known = 0;
    for (int i = 1; i < argc; i++) {
        const std::string &a = args[static_cast<size_t>(i)];
        if (a == "--deg" || a == "--rad") {
            i += 6;
            known += 7;
        } else if (a == "--deg=" || a == "--rad=") {
            i += 6; /* nothing attached: the six angles after it, as for --deg */
            known += 7;
        } else if (a.rfind("--deg=", 0) == 0 || a.rfind("--rad=", 0) == 0) {
            i += 5; /* the first angle given with the option, five after it */
            known += 6;
        } else if (a == "--ignore-limits" || a == "--frames") {
            known += 1;
        } else if (a == "--" && i == argc - 1) {
            known += 1; /* the end of the options, nothing after it (anything is refused) */
        }
    }
    if (known != argc - 1) fz_fail("accepted an argument the parser does not know");
    return 0;
}
