/*
 * cli_master.cpp -- `jaco2 up|status|move|joint|reset|fingers|zero-torque`:
 * the CANopen master's commands (host/canopen/master_cli.h) under the jaco2
 * command. Options may come before or after the arguments here
 * (`jaco2 move 170 190 170 10 -10 170 --bus sim:/tmp/jaco2.bus`); they are
 * moved in front of the command for master_cli(), which stops at the first
 * operand.
 */
#include "canopen/master_cli.h"
#include "cli.hpp"

#include <cstring>
#include <string>
#include <vector>

namespace jaco2::cli {

namespace {

/* Options of master_cli() that take a value. */
bool takes_value(const char *a)
{
    static const char *const kWithValue[] = {"-b", "--bus", "-r", "--rate", "-n", "--nodes",
                                             "-H", "--hold", "--clock"};
    for (const char *o : kWithValue)
        if (std::strcmp(a, o) == 0) return true;
    return false;
}

/* A negative number is an operand (an angle), not an option. */
bool is_option(const char *a)
{
    if (a[0] != '-' || a[1] == '\0') return false;
    return !((a[1] >= '0' && a[1] <= '9') || a[1] == '.');
}

int forward(const char *command, int argc, char **argv)
{
    std::string prog = std::string("jaco2 ") + command;
    std::vector<std::string> opts, operands;
    for (int i = 1; i < argc; i++) {
        if (std::strcmp(argv[i], "--") == 0) {
            for (int k = i + 1; k < argc; k++) operands.emplace_back(argv[k]);
            break;
        }
        if (is_option(argv[i])) {
            opts.emplace_back(argv[i]);
            if (takes_value(argv[i]) && i + 1 < argc) opts.emplace_back(argv[++i]);
        } else {
            operands.emplace_back(argv[i]);
        }
    }
    std::vector<std::string> all;
    all.push_back(prog);
    all.insert(all.end(), opts.begin(), opts.end());
    all.emplace_back(command);
    all.insert(all.end(), operands.begin(), operands.end());
    std::vector<char *> av;
    for (std::string &s : all) av.push_back(&s[0]);
    av.push_back(nullptr);
    return canopen::master_cli(static_cast<int>(av.size() - 1), av.data());
}

}  // namespace

int cmd_up(int argc, char **argv) { return forward("up", argc, argv); }
int cmd_status(int argc, char **argv) { return forward("status", argc, argv); }
int cmd_move(int argc, char **argv) { return forward("move", argc, argv); }
int cmd_joint(int argc, char **argv) { return forward("joint", argc, argv); }
int cmd_reset(int argc, char **argv) { return forward("reset", argc, argv); }
int cmd_fingers(int argc, char **argv) { return forward("fingers", argc, argv); }
int cmd_zero_torque(int argc, char **argv) { return forward("zero-torque", argc, argv); }

}  // namespace jaco2::cli
