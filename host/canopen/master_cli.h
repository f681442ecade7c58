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

namespace jaco2::canopen {

int master_cli(int argc, char **argv);

}  // namespace jaco2::canopen

#endif
