/*
 * main.cpp -- `jaco2`: the operator's command for the JACO2 arm.
 *
 *   jaco2 SUBCOMMAND [ARGS...]      (jaco2 --help lists them)
 *
 * Help (`jaco2 --help`, `jaco2 help [SUBCOMMAND]`, `jaco2 SUBCOMMAND --help`)
 * goes to stdout with exit 0; bad arguments exit with status 1 and a message
 * on stderr that names the problem and what to do. The subcommands live in
 * the table of cli.cpp.
 */
#include "cli.hpp"

#include <cstdio>
#include <cstring>

namespace {

void usage(std::FILE *out)
{
    std::fprintf(out, "Usage: jaco2 SUBCOMMAND [ARGS...]\n\nSubcommands:\n");
    for (std::size_t i = 0; i < jaco2::cli::kNumCommands; ++i) {
        const jaco2::cli::Command &c = jaco2::cli::kCommands[i];
        std::fprintf(out, "  %-8s %s\n           %s\n", c.name, c.synopsis, c.summary);
    }
    std::fprintf(out,
                 "\n`jaco2 SUBCOMMAND --help` (or `jaco2 help SUBCOMMAND`) describes one subcommand.\n"
                 "\n"
                 "The arm's commands (up, status, move, joint, reset, fingers, zero-torque,\n"
                 "recover) go through the daemon `jaco2 telemetry` when one runs (make run starts\n"
                 "it with --accept-commands); without one they are the CANopen master themselves.\n"
                 "`sdo` and `scan` are an SDO client of their own, beside a master or without one.\n"
                 "\n"
                 "Exit status: 0 done, 1 bad arguments (the message says which), 2 a failure\n"
                 "after the arguments were accepted (the bus, the arm, a node's refusal).\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 fk --deg 180 180 180 180 180 180\n"
                 "  jaco2 fk --deg 180 270 90 180 180 0 --frames\n"
                 "  jaco2 gravity --deg 0 270 90 180 180 0\n"
                 "  jaco2 joint 2 150\n"
                 "  jaco2 recover\n"
                 "  jaco2 scan --bus sim:/tmp/jaco2-bus.sock\n"
                 "  jaco2 sdo read 1 0x1008:0 --bus sim:/tmp/jaco2-bus.sock\n");
}

const jaco2::cli::Command *known(const char *name)
{
    const jaco2::cli::Command *c = jaco2::cli::find_command(name);
    if (c == nullptr) {
        std::fprintf(stderr, "jaco2: unknown subcommand '%s' (available: %s; jaco2 --help)\n",
                     name, jaco2::cli::command_names().c_str());
    }
    return c;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "jaco2: missing SUBCOMMAND (available: %s; jaco2 --help)\n",
                     jaco2::cli::command_names().c_str());
        return jaco2::cli::kExitUsage;
    }
    const bool help = std::strcmp(argv[1], "help") == 0;
    if (std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0 ||
        (help && argc == 2)) {
        usage(stdout);
        return jaco2::cli::kExitOk;
    }
    if (help) { /* jaco2 help CMD: CMD --help */
        if (argc > 3) {
            std::fprintf(stderr, "jaco2 help: one SUBCOMMAND at most (jaco2 --help)\n");
            return jaco2::cli::kExitUsage;
        }
        const jaco2::cli::Command *c = known(argv[2]);
        if (c == nullptr) {
            return jaco2::cli::kExitUsage;
        }
        char opt[] = "--help";
        char *args[] = {argv[2], opt, nullptr};
        return c->run(2, args);
    }
    const jaco2::cli::Command *c = known(argv[1]);
    return c == nullptr ? jaco2::cli::kExitUsage : c->run(argc - 1, argv + 1);
}
