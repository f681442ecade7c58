/*
 * cli_monitor.cpp -- the jaco2 commands written in Python, run with the
 * project's Python (build/venv) and the generated LCM types
 * (build/gen/lcmtypes/python) on its path:
 *   `jaco2 monitor [ARGS]`  the live terminal view, host/telemetry/jaco2_monitor.py;
 *   `jaco2 plot RUN [ARGS]` PNG plots of a make run folder, host/telemetry/jaco2_plot.py. The build directory is this program's own path less bin/jaco2
 * (ROOT/build/bin/jaco2, or the optimised ROOT/build/opt/bin/jaco2), the
 * project's root the first directory above it that holds the view's script.
 *
 * The view sends the arm's commands on the daemon's own command channel. It
 * learns that channel from this program, so that the rule of where the file
 * is and what it must hold stays in command_channel.cpp alone: the view runs
 * `jaco2 monitor --command-channel-of PID` (this program's path in
 * $JACO2_BIN), which prints the channel, or names the problem and exits 2.
 * `jaco2 monitor --default-lcm-url` prints the LCM URL the project's programs
 * use ($LCM_DEFAULT_URL, else LCM's own default, telemetry.hpp): the scripts
 * and tests take it from here rather than writing it again.
 */
#include "cli.hpp"
#include "canopen/args.h"
#include "command_channel.hpp"
#include "telemetry.hpp"

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace jaco2::cli {

namespace {

/* Runs host/telemetry/<file> in place of this process: only returns on failure. */
int exec_python(const char *what, const char *file, int argc, char **argv)
{
    if (argc == 2 && std::strcmp(argv[1], "--default-lcm-url") == 0) {
        /* the one source of the URL (telemetry.hpp), for the scripts and tests */
        std::printf("%s\n", telemetry::default_lcm_url());
        return 0;
    }
    if (argc > 1 && std::strcmp(argv[1], "--command-channel-of") == 0) {
        const char *prog = "jaco2 monitor";
        std::string text, channel, err;
        int32_t pid = 0;
        args::Parser p;
        p.text("--command-channel-of", text, [&pid](const std::string &t, std::string &why) {
            double v = 0;
            if (parse_number(t.c_str(), v) && v >= 1 && v <= INT32_MAX && v == static_cast<int32_t>(v)) {
                pid = static_cast<int32_t>(v);
                return true;
            }
            why = "--command-channel-of takes a daemon's pid (a whole number 1.." +
                  std::to_string(INT32_MAX) + "), not '" + t + "'";
            return false;
        });
        const int rc = p.parse_or_help(prog, argc, argv, [&] {
            std::printf("Usage: jaco2 monitor --command-channel-of PID\n"
                        "  prints the command channel of the daemon PID (the live view asks)\n"
                        "jaco2 monitor [options]: the live view (jaco2 monitor --help)\n");
        });
        if (rc >= 0) return rc;
        if (!p.operands().empty()) {
            std::fprintf(stderr, "%s: unexpected argument '%s' (%s --help)\n", prog,
                         p.operands()[0].c_str(), prog);
            return kExitUsage;
        }
        if (!telemetry::read_command_channel(pid, channel, err)) {
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            return kExitFailure;
        }
        std::printf("%s\n", channel.c_str());
        return 0;
    }
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) {
        std::fprintf(stderr, "jaco2 %s: readlink /proc/self/exe: %s\n", what, std::strerror(errno));
        return kExitFailure;
    }
    const auto up = [](const std::string &p) {
        const std::size_t slash = p.rfind('/');
        return slash == std::string::npos || slash == 0 ? std::string("/") : p.substr(0, slash);
    };
    const std::string build = up(up(std::string(exe, static_cast<std::size_t>(n))));
    const std::string rel = std::string("/host/telemetry/") + file;
    std::string root = up(build);
    for (int k = 0; k < 3 && root != "/" && access((root + rel).c_str(), R_OK) != 0; k++)
        root = up(root);
    const std::string py = root + "/build/venv/bin/python";
    const std::string script = root + rel;
    const std::string types = build + "/gen/lcmtypes/python";
    if (access(py.c_str(), X_OK) != 0 || access(script.c_str(), R_OK) != 0) {
        std::fprintf(stderr, "jaco2 %s: needs %s and %s (make deps; make all)\n", what, py.c_str(),
                     script.c_str());
        return kExitFailure;
    }
    const char *old = std::getenv("PYTHONPATH");
    const std::string path = old != nullptr && *old != '\0' ? types + ":" + old : types;
    setenv("PYTHONPATH", path.c_str(), 1);
    setenv("JACO2_BIN", std::string(exe, static_cast<std::size_t>(n)).c_str(), 1);
    setenv("LCM_DEFAULT_URL", telemetry::default_lcm_url(), 1); /* the view shows which */
    std::vector<std::string> all{py, script};
    for (int i = 1; i < argc; i++) all.emplace_back(argv[i]);
    std::vector<char *> av;
    for (std::string &s : all) av.push_back(&s[0]);
    av.push_back(nullptr);
    execv(py.c_str(), av.data());
    std::fprintf(stderr, "jaco2 %s: exec %s: %s\n", what, py.c_str(), std::strerror(errno));
    return kExitFailure;
}

} // namespace

int cmd_monitor(int argc, char **argv)
{
    return exec_python("monitor", "jaco2_monitor.py", argc, argv);
}

int cmd_plot(int argc, char **argv)
{
    return exec_python("plot", "jaco2_plot.py", argc, argv);
}

}  // namespace jaco2::cli
