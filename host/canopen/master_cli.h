/*
 * master_cli.h -- the master's command-line front end, as a function so that
 * the `jaco2` CLI can offer the same commands (`jaco2 up`, `jaco2 move` ...)
 * by calling master_cli(argc, argv) with its own argv (argv[0] = program name).
 *
 * Prints events and results as one JSON object per line on stdout, usage on
 * stderr. Returns 0 on success, 1 on bad arguments, 2 when the arm refused or
 * failed (bring-up error, refused move, quick stop).
 */
#ifndef JACO2_CANOPEN_MASTER_CLI_H
#define JACO2_CANOPEN_MASTER_CLI_H

#include "args.h"

#include <cstddef>
#include <cstdio>

namespace jaco2::canopen {

class Master;

int master_cli(int argc, char **argv);

/* The longest --hold, s (a longer hold is `up` without --hold: until Ctrl-C). */
constexpr double kMaxHoldS = 1e6;

/* Checks the value of one of master_cli()'s options with a value, named by
 * its short letter (r, n, H, s, T, S, W, C; K for --clock: 1 lockstep, 0
 * real) against its range. true with the number in value; false with the
 * problem in err, naming the option and its range ("--hold '1e15': expected
 * seconds 0..1000000"). The `jaco2` arm commands check with it before
 * looking for a daemon. */
bool master_option_value(int letter, const char *text, double &value, char *err,
                         std::size_t errlen);

/* The options of master_cli() that take a value: master_option_value()'s
 * letter, the names for the parser (args.h), the long name. The `jaco2` arm
 * commands take the same ones. */
struct MasterOption {
    int letter;
    const char *names; /* "-b,--bus" */
    const char *name;  /* "--bus" */
};
extern const MasterOption kMasterOptions[];
extern const std::size_t kNumMasterOptions;

/* A check of the parser (args.h) for the option of `letter`: its value into
 * out. */
args::Parser::Check master_option_check(int letter, double &out);

/* The renamed options' table (docs/host.md, "Options"), in args.h. */
using args::option_renamed_to;

/* How a master ends its run: every drive to quick stop active (unless the arm
 * already holds), three cycles so that it goes out, and one line on out:
 * "PROG: the arm holds at 1: 180.0, 2: 150.0, ... deg: drives powered in quick
 * stop active; the next master takes over with no jump". */
void master_exit_holding(Master &m, const char *prog, std::FILE *out);

}  // namespace jaco2::canopen

#endif
