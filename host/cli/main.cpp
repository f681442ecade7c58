/*
 * main.cpp -- `jaco2`: the operator's command for the JACO2 arm.
 *
 *   jaco2 SUBCOMMAND [ARGS...]      (jaco2 --help lists them)
 *
 * Usage goes to stderr; bad arguments exit with status 1 and a message that
 * names the problem. The subcommands live in the table of cli.cpp.
 */
#include "cli.hpp"

#include <cstdio>
#include <cstring>

namespace {

void usage()
{
    std::fprintf(stderr, "Usage: jaco2 SUBCOMMAND [ARGS...]\n\nSubcommands:\n");
    for (std::size_t i = 0; i < jaco2::cli::kNumCommands; ++i) {
        const jaco2::cli::Command &c = jaco2::cli::kCommands[i];
        std::fprintf(stderr, "  %-8s %s\n           %s\n", c.name, c.synopsis, c.summary);
    }
    std::fprintf(stderr,
                 "\n`jaco2 SUBCOMMAND --help` describes one subcommand.\n"
                 "\n"
                 "The arm's commands (up, status, move, joint, reset, fingers, zero-torque,\n"
                 "recover) go through the daemon `jaco2 telemetry` when one runs (make run starts\n"
                 "it with --accept-commands); without one they are the CANopen master themselves.\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 fk --deg 180 180 180 180 180 180\n"
                 "  jaco2 fk --deg 180 270 90 180 180 0 --frames\n"
                 "  jaco2 gravity --deg 0 270 90 180 180 0\n"
                 "  jaco2 joint 2 150\n"
                 "  jaco2 recover\n");
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage();
        return jaco2::cli::kExitUsage;
    }
    if (std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0 ||
        std::strcmp(argv[1], "help") == 0) {
        usage();
        return jaco2::cli::kExitOk;
    }
    const jaco2::cli::Command *c = jaco2::cli::find_command(argv[1]);
    if (c == nullptr) {
        std::fprintf(stderr, "jaco2: unknown subcommand '%s' (available: %s; jaco2 --help)\n",
                     argv[1], jaco2::cli::command_names().c_str());
        return jaco2::cli::kExitUsage;
    }
    return c->run(argc - 1, argv + 1);
}
