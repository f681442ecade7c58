/*
 * jaco2-slcan-bridge -- puts an SLCAN device (firmware/can/slcan.h) on a
 * bus: the Cortex-M4F image under qemu (its UART0 on qemu's -serial), or
 * any Lawicel adapter on a tty, becomes one more client of the simulated
 * bus (sim:PATH) or of a SocketCAN interface:
 *
 *   jaco2-slcan-bridge unix:/tmp/fw-node3.serial sim:/tmp/jaco2.bus
 *
 * It ends any half line in the device ('\r'), opens the channel (C, S8, O),
 * then copies both ways: each frame of the
 * bus that passes the filters as its t/T/r/R line to the device, each
 * t/T/r/R line of the device as a frame onto the bus. The filters are the
 * device's acceptance filter: a serial line carries a few thousand frames a
 * second at most (115200 baud: about 500; qemu's UART, a byte per interrupt,
 * some thousands), less than a busy bus, so the device gets what its node
 * consumes (-N) or what -f lets through; without either, every frame. The device's answers ('\r', "z\r") are read and
 * dropped, its refusals (BELL) counted and reported once. Real time: the
 * bridge adds no clock of its own (docs/porting.md, "Time").
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "can_fw.h"
#include "canbus.h"
#include "slcan.h"

#define MAX_FILTERS 16

static volatile sig_atomic_t stop;
static void on_signal(int sig) { (void)sig; stop = 1; }

static void usage(FILE *f, const char *prg)
{
    fprintf(f,
            "%s - an SLCAN (Lawicel) device on a CAN bus, both ways.\n\n"
            "Usage: %s [options] <device> <bus>\n"
            "  device: unix:PATH (a Unix socket, e.g. qemu's -serial unix:PATH,server=on)\n"
            "          or a tty (/dev/ttyACM0, a pty of qemu's -serial pty)\n"
            "  bus:    sim:PATH or socketcan:IFNAME (SLCAN carries classic frames)\n\n"
            "Options:\n"
            "  -f <id>:<mask>  pass the bus's frames with (frame id & mask) == (id & mask)\n"
            "               to the device (hex, candump style; repeatable, up to %d)\n"
            "  -N <node>    the filters of CANopen node 1-127: NMT 000, SYNC 080, every\n"
            "               heartbeat 700:780, LSS 7E5, and the node's own COB-IDs\n"
            "               (id & 07F == node: RPDOs, SDO)\n"
            "  -n <name>    client name on a sim bus (default slcan)\n"
            "  -w <sec>     wait up to sec seconds for the device's socket (default 30)\n"
            "  -v           print every frame copied (candump style, to stdout)\n"
            "  -h           this text\n\n"
            "Examples:\n\n"
            "  qemu-system-arm -M mps2-an386 -nographic -monitor none \\\n"
            "    -semihosting-config enable=on,target=native,arg=fw,arg=id=3 \\\n"
            "    -kernel build/arm/fw-mps2-an386-node.elf \\\n"
            "    -serial unix:/tmp/fw-node3.serial,server=on,wait=off &\n"
            "  %s -N 3 unix:/tmp/fw-node3.serial sim:/tmp/jaco2.bus\n",
            prg, prg, MAX_FILTERS, prg);
}

/* Connects to a Unix socket, retrying until wait_s has passed. */
static int open_unix(const char *path, double wait_s)
{
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    if (strlen(path) >= sizeof sa.sun_path) {
        fprintf(stderr, "jaco2-slcan-bridge: socket path too long: %s\n", path);
        return -1;
    }
    memcpy(sa.sun_path, path, strlen(path) + 1);
    struct timespec t0, now;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd < 0) {
            perror("jaco2-slcan-bridge: socket");
            return -1;
        }
        if (connect(fd, (struct sockaddr *)&sa, sizeof sa) == 0)
            return fd;
        int e = errno;
        close(fd);
        clock_gettime(CLOCK_MONOTONIC, &now);
        double dt = (double)(now.tv_sec - t0.tv_sec) + (double)(now.tv_nsec - t0.tv_nsec) * 1e-9;
        if ((e != ENOENT && e != ECONNREFUSED) || dt >= wait_s || stop) {
            fprintf(stderr, "jaco2-slcan-bridge: cannot connect to %s: %s\n", path, strerror(e));
            return -1;
        }
        usleep(50000);
    }
}

/* Opens a tty raw (no echo, no line editing). */
static int open_tty(const char *path)
{
    int fd = open(path, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        fprintf(stderr, "jaco2-slcan-bridge: %s: %s\n", path, strerror(errno));
        return -1;
    }
    struct termios t;
    if (tcgetattr(fd, &t) == 0) {
        cfmakeraw(&t);
        cfsetspeed(&t, B115200);
        (void)tcsetattr(fd, TCSANOW, &t);
    }
    return fd;
}

/* Writes all n bytes (the device reads at its pace). */
static int write_all(int fd, const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

struct filter {
    uint32_t id, mask;
};

struct bridge {
    struct filter filter[MAX_FILTERS];
    int n_filters;          /* 0: every frame passes */
    int dev;
    canbus_t *bus;
    slcan_rx_t rx;
    int verbose;
    uint64_t to_bus, to_dev, not_sent, filtered, bells, bad_lines;
};

static int add_filter(struct bridge *b, uint32_t id, uint32_t mask)
{
    if (b->n_filters == MAX_FILTERS) {
        fprintf(stderr, "jaco2-slcan-bridge: at most %d filters\n", MAX_FILTERS);
        return -1;
    }
    b->filter[b->n_filters++] = (struct filter){id & mask, mask};
    return 0;
}

/* -f ID:MASK (hex). */
static int parse_filter(struct bridge *b, const char *arg)
{
    char *end;
    unsigned long id = strtoul(arg, &end, 16);
    if (end == arg || *end != ':') {
        fprintf(stderr, "jaco2-slcan-bridge: bad filter '%s' (ID:MASK in hex, e.g. 603:7FF)\n", arg);
        return -1;
    }
    const char *m = end + 1;
    unsigned long mask = strtoul(m, &end, 16);
    if (end == m || *end != '\0' || id > 0x1FFFFFFFul || mask > 0x1FFFFFFFul) {
        fprintf(stderr, "jaco2-slcan-bridge: bad filter '%s' (ID:MASK in hex, e.g. 603:7FF)\n", arg);
        return -1;
    }
    return add_filter(b, (uint32_t)id, (uint32_t)mask);
}

/* -N NODE: what a CANopen node consumes with the default COB-IDs. */
static int node_filters(struct bridge *b, const char *arg)
{
    char *end;
    long node = strtol(arg, &end, 10);
    if (*arg == '\0' || *end != '\0' || node < 1 || node > 127) {
        fprintf(stderr, "jaco2-slcan-bridge: bad node '%s' (1-127)\n", arg);
        return -1;
    }
    if (add_filter(b, 0x000, 0x7FF) || add_filter(b, 0x080, 0x7FF) ||
        add_filter(b, 0x700, 0x780) || add_filter(b, 0x7E5, 0x7FF) ||
        add_filter(b, (uint32_t)node, 0x07F))
        return -1;
    return 0;
}

static int passes(const struct bridge *b, const fw_can_frame_t *f)
{
    if (b->n_filters == 0)
        return 1;
    for (int i = 0; i < b->n_filters; i++)
        if ((f->id & b->filter[i].mask) == b->filter[i].id)
            return 1;
    return 0;
}

/* One complete line of the device. */
static void device_line(struct bridge *b, const char *line, size_t len)
{
    fw_can_frame_t f;
    switch (slcan_parse(line, len, &f)) {
    case SLCAN_FRAME: {
        struct canfd_frame cf;
        size_t size = can_fw_to_frame(&f, &cf);
        if (canbus_send(b->bus, &cf, size) != 0) {
            b->not_sent++;
            if (b->not_sent == 1)
                fprintf(stderr, "jaco2-slcan-bridge: %s (further ones only counted)\n",
                        canbus_error(b->bus));
            return;
        }
        b->to_bus++;
        if (b->verbose)
            printf("dev > bus  %.*s\n", (int)len, line);
        return;
    }
    case SLCAN_BAD:
        if (b->bad_lines++ == 0)
            fprintf(stderr, "jaco2-slcan-bridge: malformed frame line from the device: %.*s\n",
                    (int)len, line);
        return;
    case SLCAN_NOT_FRAME:
    default:
        return; /* an answer: '\r' (empty), "z", "Z", V..., N..., F... */
    }
}

/* What the device sent; <0 when it closed. */
static int pump_device(struct bridge *b)
{
    char buf[512];
    ssize_t n = read(b->dev, buf, sizeof buf);
    if (n < 0 && (errno == EINTR || errno == EAGAIN))
        return 0;
    if (n <= 0) {
        fprintf(stderr, "jaco2-slcan-bridge: the device closed the connection\n");
        return -1;
    }
    for (ssize_t i = 0; i < n; i++) {
        if (buf[i] == '\a') {
            if (b->bells++ == 0)
                fprintf(stderr, "jaco2-slcan-bridge: the device refused a line (BELL; "
                                "further ones only counted)\n");
            slcan_rx_init(&b->rx);
            continue;
        }
        if (slcan_rx_byte(&b->rx, (uint8_t)buf[i]) == SLCAN_RX_LINE)
            device_line(b, b->rx.line, b->rx.len);
    }
    return 0;
}

/* What the bus has ready, as lines to the device; <0 on failure. */
static int pump_bus(struct bridge *b)
{
    for (int k = 0; k < 64; k++) {
        struct canfd_frame cf;
        int r = canbus_recv(b->bus, &cf, 0, NULL);
        if (r == 0 || r == CANBUS_TICK)
            return 0;
        if (r < 0) {
            fprintf(stderr, "jaco2-slcan-bridge: %s\n", canbus_error(b->bus));
            return r;
        }
        fw_can_frame_t f;
        can_fw_from_frame(&cf, (size_t)r, &f);
        if (!passes(b, &f)) {
            b->filtered++;
            continue;
        }
        char line[SLCAN_LINE_MAX];
        size_t n = slcan_encode(&f, line, sizeof line);
        if (n == 0) {
            b->not_sent++; /* an FD or error frame: no SLCAN line */
            continue;
        }
        if (write_all(b->dev, line, n) != 0) {
            perror("jaco2-slcan-bridge: write to the device");
            return -1;
        }
        b->to_dev++;
        if (b->verbose)
            printf("bus > dev  %.*s\n", (int)(n - 1), line);
    }
    return 0;
}

/* A '\r' first ends whatever half line an earlier client left in the device
 * (a bridge killed mid-line); its answer, and anything else the device had
 * queued for the old client, is read and dropped for 200 ms. */
static int flush_device(struct bridge *b)
{
    if (write_all(b->dev, "\r", 1) != 0)
        return -1;
    struct timespec t0, now;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        clock_gettime(CLOCK_MONOTONIC, &now);
        long ms = (now.tv_sec - t0.tv_sec) * 1000L + (now.tv_nsec - t0.tv_nsec) / 1000000L;
        if (ms >= 200)
            return 0;
        struct pollfd p = {.fd = b->dev, .events = POLLIN};
        if (poll(&p, 1, (int)(200 - ms)) > 0) {
            char buf[256];
            if (read(b->dev, buf, sizeof buf) <= 0)
                return -1;
        }
    }
}

static int run(struct bridge *b)
{
    static const char open_channel[] = "C\rS8\rO\r";
    if (flush_device(b) != 0 || write_all(b->dev, open_channel, sizeof open_channel - 1) != 0) {
        perror("jaco2-slcan-bridge: write to the device");
        return 1;
    }
    while (!stop) {
        struct pollfd p[2] = {{.fd = b->dev, .events = POLLIN},
                              {.fd = canbus_fd(b->bus), .events = POLLIN}};
        int n = poll(p, 2, 500);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            perror("jaco2-slcan-bridge: poll");
            return 1;
        }
        if ((p[0].revents & (POLLIN | POLLHUP | POLLERR)) && pump_device(b) < 0)
            return 1;
        if ((p[1].revents & (POLLIN | POLLHUP | POLLERR)) && pump_bus(b) < 0)
            return 1;
        if (b->verbose)
            fflush(stdout);
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *prg = "jaco2-slcan-bridge";
    const char *name = "slcan";
    double wait_s = 30;
    struct bridge b;
    memset(&b, 0, sizeof b);
    int opt;
    char *end;
    while ((opt = getopt(argc, argv, "f:N:n:w:vh")) != -1) {
        switch (opt) {
        case 'f':
            if (parse_filter(&b, optarg) != 0)
                return 1;
            break;
        case 'N':
            if (node_filters(&b, optarg) != 0)
                return 1;
            break;
        case 'n': name = optarg; break;
        case 'w':
            wait_s = strtod(optarg, &end);
            if (*optarg == '\0' || *end != '\0' || !(wait_s >= 0)) {
                fprintf(stderr, "%s: bad wait '%s' (seconds)\n", prg, optarg);
                return 1;
            }
            break;
        case 'v': b.verbose = 1; break;
        case 'h': usage(stdout, prg); return 0;
        default: usage(stderr, prg); return 1;
        }
    }
    if (argc - optind != 2) {
        usage(stderr, prg);
        return 1;
    }
    const char *dev = argv[optind], *spec = argv[optind + 1];
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    struct canbus_opts o;
    memset(&o, 0, sizeof o);
    o.name = name;
    o.no_fd = 1; /* SLCAN carries classic frames only */
    char err[256];
    b.bus = canbus_open(spec, &o, err, sizeof err);
    if (!b.bus) {
        fprintf(stderr, "%s: %s\n", prg, err);
        return 1;
    }
    b.dev = strncmp(dev, "unix:", 5) == 0 ? open_unix(dev + 5, wait_s) : open_tty(dev);
    if (b.dev < 0) {
        canbus_close(b.bus);
        return 1;
    }
    slcan_rx_init(&b.rx);
    fprintf(stderr, "%s: %s <-> %s\n", prg, dev, spec);
    int rc = run(&b);
    fprintf(stderr, "%s: %" PRIu64 " frames device -> bus, %" PRIu64 " bus -> device (%" PRIu64
                    " filtered out), %" PRIu64 " not carried, %" PRIu64
                    " refused by the device (BELL)\n",
            prg, b.to_bus, b.to_dev, b.filtered, b.not_sent, b.bells);
    close(b.dev);
    canbus_close(b.bus);
    return rc;
}
