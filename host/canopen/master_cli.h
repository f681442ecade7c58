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

#include <cstdio>

namespace jaco2::canopen {

class Master;

int master_cli(int argc, char **argv);

/* How a master ends its run: every drive to quick stop active (unless the arm
 * already holds), three cycles so that it goes out, and one line on out:
 * "PROG: the arm holds at 1: 180.0, 2: 150.0, ... deg: drives powered in quick
 * stop active; the next master takes over with no jump". */
void master_exit_holding(Master &m, const char *prog, std::FILE *out);

}  // namespace jaco2::canopen

#endif
