/*
 * jaco2-bus-bridge -- copies frames between two buses both ways, e.g. the
 * simulated bus and a SocketCAN interface, so candump, canbusload and any
 * other SocketCAN tool watch (and take part in) the simulated traffic:
 *
 *   jaco2-bus-bridge sim:/tmp/jaco2.bus socketcan:vcan0
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "canbus.h"
#include "canlog.h"

static volatile sig_atomic_t stop;
static void on_signal(int sig) { (void)sig; stop = 1; }

static void usage(const char *prg)
{
    fprintf(stderr,
            "%s - copy CAN frames between two buses, both ways.\n\n"
            "Usage: %s [options] <bus A> <bus B>\n"
            "  (a bus is " CANBUS_SPEC_FORMS ";\n"
            "  use CTRL-C to terminate)\n\n"
            "Options:\n"
            "         -1           one way only: A to B\n"
            "         -n <name>    client name on a sim bus (default bridge)\n"
            "         -v           print every frame copied (candump style, to stdout)\n"
            "         -h           this text\n\n"
            "Examples:\n\n"
            "  %s sim:/tmp/jaco2.bus socketcan:vcan0 &\n"
            "  candump -ta vcan0\n"
            "  canbusload -e vcan0@1000000\n",
            prg, prg, prg);
}

struct side {
    const char *spec;
    canbus_t *bus;
    uint64_t copied, refused;
    int warned;
};

/* Copies what `from` has ready onto `to`; <0 when `from` failed. */
static int pump(struct side *from, struct side *to, int verbose)
{
    for (int k = 0; k < 64; k++) {
        struct canfd_frame f;
        struct canbus_meta m;
        int r = canbus_recv(from->bus, &f, 0, &m);
        if (r == 0 || r == CANBUS_TICK)
            return 0;
        if (r < 0) {
            fprintf(stderr, "jaco2-bus-bridge: %s\n", canbus_error(from->bus));
            return r;
        }
        if (!to)
            continue;
        int s = canbus_send(to->bus, &f, (size_t)r);
        if (s != 0) {
            from->refused++;
            if (!from->warned) {
                fprintf(stderr, "jaco2-bus-bridge: %s (further refusals only counted)\n",
                        canbus_error(to->bus));
                from->warned = 1;
            }
            if (s != -EINVAL)
                return s;
            continue;
        }
        from->copied++;
        if (verbose) {
            char line[CANLOG_LINE_MAX];
            canlog_line(line, sizeof(line), m.time_ns, from->spec, &f, r == CANFD_MTU);
            fputs(line, stdout);
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *prg = "jaco2-bus-bridge";
    const char *name = "bridge";
    int oneway = 0, verbose = 0, opt;
    while ((opt = getopt(argc, argv, "1n:vh")) != -1) {
        switch (opt) {
        case '1': oneway = 1; break;
        case 'n': name = optarg; break;
        case 'v': verbose = 1; break;
        case 'h': usage(prg); return 0;
        default: usage(prg); return 1;
        }
    }
    if (argc - optind != 2) {
        usage(prg);
        return 1;
    }
    struct side a = {.spec = argv[optind]}, b = {.spec = argv[optind + 1]};
    struct canbus_opts o;
    memset(&o, 0, sizeof(o));
    o.name = name;
    char err[256];
    a.bus = canbus_open(a.spec, &o, err, sizeof(err));
    if (!a.bus) {
        fprintf(stderr, "%s: %s\n", prg, err);
        return 1;
    }
    b.bus = canbus_open(b.spec, &o, err, sizeof(err));
    if (!b.bus) {
        fprintf(stderr, "%s: %s\n", prg, err);
        canbus_close(a.bus);
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    fprintf(stderr, "%s: %s %s %s\n", prg, a.spec, oneway ? "->" : "<->", b.spec);

    int rc = 0;
    while (!stop) {
        struct pollfd p[2] = {{.fd = canbus_fd(a.bus), .events = POLLIN},
                              {.fd = canbus_fd(b.bus), .events = POLLIN}};
        int n = poll(p, 2, 500);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            perror("poll");
            rc = 1;
            break;
        }
        if ((p[0].revents & (POLLIN | POLLHUP | POLLERR)) && pump(&a, &b, verbose) < 0) {
            rc = 1;
            break;
        }
        if ((p[1].revents & (POLLIN | POLLHUP | POLLERR)) &&
            pump(&b, oneway ? NULL : &a, verbose) < 0) {
            rc = 1;
            break;
        }
        if (verbose)
            fflush(stdout);
    }
    fprintf(stderr, "%s: %" PRIu64 " frames %s -> %s (%" PRIu64 " refused), %" PRIu64
                    " frames back (%" PRIu64 " refused)\n",
            prg, a.copied, a.spec, b.spec, a.refused, b.copied, b.refused);
    canbus_close(a.bus);
    canbus_close(b.bus);
    return rc;
}
