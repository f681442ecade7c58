/*
 * command_channel.hpp -- the channel a daemon takes commands on: one of its
 * run's own, never the well-known JACO2_COMMAND (docs/telemetry.md).
 *
 * LCM has no notion of a sender: anything on this machine that can send to
 * the multicast group could otherwise stop, move or re-enable the arm. A
 * daemon started with --accept-commands draws a random channel name
 * (JACO2_COMMAND_ and 32 hex digits) and writes it to a file only its user
 * can read, named after its pid: command_channel_file(pid), in
 * $XDG_RUNTIME_DIR/jaco2/ or else /tmp/jaco2-UID/ (a directory of mode
 * 0700 owned by that user). The command line finds the daemon by its status
 * (host_pid), reads the file and sends there; what comes on JACO2_COMMAND
 * is refused with an event that says where commands go.
 *
 * This keeps out other users and any program that does not read the file;
 * it is no secret from a process that can watch the group's traffic.
 */
#ifndef JACO2_COMMAND_CHANNEL_HPP
#define JACO2_COMMAND_CHANNEL_HPP

#include <cstdint>
#include <string>

namespace jaco2::telemetry {

/* The file that names the command channel of the daemon of this pid. */
std::string command_channel_file(int32_t pid);

/* A channel name this module makes: JACO2_COMMAND_ and 32 lowercase hex digits. */
bool command_channel_ok(const std::string &channel);

/* Draws a fresh channel and writes it to command_channel_file(pid) (mode
 * 0600, replacing a stale file of that pid). False, with err naming the
 * file or directory and why, when that cannot be done safely. */
bool create_command_channel(int32_t pid, std::string &channel, std::string &err);

/* Reads the channel of the daemon of this pid. False, with err saying what
 * is wrong with the file (missing, not this user's, readable by others, no
 * channel in it). */
bool read_command_channel(int32_t pid, std::string &channel, std::string &err);

/* Removes the file (the daemon, at its end). */
void remove_command_channel(int32_t pid);

}  // namespace jaco2::telemetry

#endif
