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

/* Options of the jaco2 commands that were renamed so that one thing has one
 * name in every command (docs/host.md, "Options"): the new long name of an
 * old one ("--hb-timeout" -> "--heartbeat-timeout"), or nullptr. The old
 * spellings are refused with a message that names the new one. */
const char *option_renamed_to(const char *old_name);

/* How a master ends its run: every drive to quick stop active (unless the arm
 * already holds), three cycles so that it goes out, and one line on out:
 * "PROG: the arm holds at 1: 180.0, 2: 150.0, ... deg: drives powered in quick
 * stop active; the next master takes over with no jump". */
void master_exit_holding(Master &m, const char *prog, std::FILE *out);

}  // namespace jaco2::canopen

#endif
