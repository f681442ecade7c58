/* command_channel.cpp -- a daemon's own command channel (command_channel.hpp). */
#include "command_channel.hpp"

#include "telemetry.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

namespace jaco2::telemetry {

namespace {

constexpr std::size_t kRandomBytes = 16; /* 32 hex digits */

std::string channel_dir()
{
    const char *x = std::getenv("XDG_RUNTIME_DIR");
    if (x != nullptr && x[0] == '/') return std::string(x) + "/jaco2";
    return "/tmp/jaco2-" + std::to_string(static_cast<long>(geteuid()));
}

/* mode 0700, this user's, a directory (not a link): else err says which. */
bool private_dir(const std::string &dir, bool create, std::string &err)
{
    if (create && mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
        err = dir + ": cannot create: " + std::strerror(errno);
        return false;
    }
    struct stat st {};
    if (lstat(dir.c_str(), &st) != 0) {
        err = dir + ": " + std::strerror(errno);
        return false;
    }
    if (!S_ISDIR(st.st_mode) || st.st_uid != geteuid() || (st.st_mode & 077) != 0) {
        char b[160];
        std::snprintf(b, sizeof b, ": not a directory of mode 0700 owned by uid %ld (mode %03o, uid %ld)",
                      static_cast<long>(geteuid()), static_cast<unsigned>(st.st_mode & 0777),
                      static_cast<long>(st.st_uid));
        err = dir + b;
        return false;
    }
    return true;
}

}  // namespace

std::string command_channel_file(int32_t pid)
{
    return channel_dir() + "/telemetry-" + std::to_string(pid) + ".channel";
}

bool command_channel_ok(const std::string &channel)
{
    const std::string head = std::string(kChannelCommand) + "_";
    if (channel.size() != head.size() + 2 * kRandomBytes || channel.compare(0, head.size(), head) != 0)
        return false;
    for (std::size_t i = head.size(); i < channel.size(); i++)
        if (std::strchr("0123456789abcdef", channel[i]) == nullptr) return false;
    return true;
}

bool create_command_channel(int32_t pid, std::string &channel, std::string &err)
{
    unsigned char r[kRandomBytes];
    if (getrandom(r, sizeof r, 0) != static_cast<ssize_t>(sizeof r)) {
        err = std::string("no random bytes for the command channel: ") + std::strerror(errno);
        return false;
    }
    channel = std::string(kChannelCommand) + "_";
    for (unsigned char c : r) {
        char h[3];
        std::snprintf(h, sizeof h, "%02x", c);
        channel += h;
    }
    if (!private_dir(channel_dir(), true, err)) return false;
    const std::string file = command_channel_file(pid);
    (void)unlink(file.c_str()); /* a stale file of a daemon that had this pid */
    const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) {
        err = file + ": cannot create: " + std::strerror(errno);
        return false;
    }
    const std::string text = channel + "\n";
    const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    const int e = errno;
    close(fd);
    if (!ok) {
        err = file + ": cannot write: " + std::strerror(e);
        (void)unlink(file.c_str());
    }
    return ok;
}

bool read_command_channel(int32_t pid, std::string &channel, std::string &err)
{
    const std::string file = command_channel_file(pid);
    if (!private_dir(channel_dir(), false, err)) return false;
    const int fd = open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
        err = file + ": " + std::strerror(errno);
        return false;
    }
    struct stat st {};
    char b[64] = {};
    const bool mine = fstat(fd, &st) == 0 && st.st_uid == geteuid() && (st.st_mode & 077) == 0;
    const ssize_t n = mine ? read(fd, b, sizeof b - 1) : 0;
    close(fd);
    if (!mine) {
        err = file + ": not this user's, or readable by others (it must be mode 0600)";
        return false;
    }
    channel.assign(b, n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!channel.empty() && channel.back() == '\n') channel.pop_back();
    if (!command_channel_ok(channel)) {
        err = file + ": holds no command channel (JACO2_COMMAND_ and 32 hex digits)";
        return false;
    }
    return true;
}

void remove_command_channel(int32_t pid) { (void)unlink(command_channel_file(pid).c_str()); }

}  // namespace jaco2::telemetry
