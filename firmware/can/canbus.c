/*
 * canbus.c -- the frame transport: SocketCAN raw sockets and the simulated
 * bus's Unix socket behind one API (canbus.h).
 */
#define _GNU_SOURCE /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): ppoll */
#include "canbus.h"

#include <errno.h>
#include <fcntl.h>
#include <net/if.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include "canbits.h"
#include "simbus_proto.h"

#define WELCOME_TIMEOUT_MS 5000
#define CTL_TIMEOUT_MS 10000
/* A lockstep participant on a socket (docs/simbus.md, "Cost of a step"):
 * the messages of a wake-up read RX_BATCH at a time with one recvmmsg(),
 * its frames sent with its DONE in one sendmmsg(). */
#define RX_BATCH 32
#define TX_BATCH 32
#define TX_MSG (sizeof(struct sbp_hdr) + CANFD_MTU)

struct canbus {
    enum canbus_kind kind;
    int fd;
    int fd_capable;
    int kstamp; /* socketcan: SO_TIMESTAMPNS is on, each frame carries its kernel time */
    uint32_t dbitrate; /* sim: the FD data phase's bit/s (0: unknown) */
    int lockstep_bus;
    enum canbus_lockstep ls;
    uint32_t epoch;
    uint32_t client_id;
    uint64_t time_ns;
    int nonblock;      /* opts.nonblock: sends never wait */
    uint64_t tick_at;  /* local ticks: when canbus_recv() says CANBUS_TICK */
    int tick_pending;
    uint64_t refused;  /* received messages refused as malformed (canbus_refused()) */
    int piped;         /* in-process: messages through pipe, no descriptor */
    struct canbus_pipe pipe;
    struct canbus_errstate es; /* the controller's state (canbus_err_state()) */
    char spec[CANBUS_PATH_MAX + 16];
    char err[256];
    int batched;       /* a lockstep participant on a socket: reads ahead, sends with DONE */
    uint8_t *rx_buf;   /* RX_BATCH messages of SBP_MSG_MAX, read ahead, not yet taken */
    unsigned rx_len[RX_BATCH], rx_n, rx_next;
    uint8_t tx_buf[TX_BATCH][TX_MSG]; /* frames to go with the DONE */
    size_t tx_len[TX_BATCH];
    unsigned tx_n;
};

static void seterr(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void seterr(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    /* NOLINTNEXTLINE(clang-analyzer-valist.Uninitialized): va_start() just above */
    (void)vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

static uint64_t ns_of(const struct timespec *ts)
{
    return (uint64_t)ts->tv_sec * 1000000000u + (uint64_t)ts->tv_nsec;
}

static uint64_t realtime_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return ns_of(&ts);
}

static uint64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u;
}

int canbus_spec_parse(const char *spec, struct canbus_spec *out, char *err,
                      size_t errlen)
{
    static const char expect[] = "expected " CANBUS_SPEC_FORMS;
    memset(out, 0, sizeof(*out));
    if (!spec || !*spec) {
        seterr(err, errlen, "empty bus spec: %s", expect);
        return -EINVAL;
    }
    const char *colon = strchr(spec, ':');
    if (!colon) {
        seterr(err, errlen, "bad bus spec '%s': %s", spec, expect);
        return -EINVAL;
    }
    size_t klen = (size_t)(colon - spec);
    const char *rest = colon + 1;
    size_t rlen = strlen(rest);
    const int fd = klen == 12 && strncmp(spec, "socketcan-fd", 12) == 0;
    if ((klen == 9 && strncmp(spec, "socketcan", 9) == 0) || fd) {
        if (rlen == 0) {
            seterr(err, errlen, "bad bus spec '%s': missing interface name after '%.*s:'", spec,
                   (int)klen, spec);
            return -EINVAL;
        }
        if (rlen >= CANBUS_IFNAME_MAX) {
            seterr(err, errlen, "bad bus spec '%s': interface name is %zu characters, at most %d allowed",
                   spec, rlen, CANBUS_IFNAME_MAX - 1);
            return -EINVAL;
        }
        for (size_t i = 0; i < rlen; i++) {
            unsigned char c = (unsigned char)rest[i];
            if (c <= ' ' || c == '/' || c == ':' || c >= 0x7F) {
                seterr(err, errlen, "bad bus spec '%s': character '%c' not allowed in an interface name",
                       spec, c > ' ' && c < 0x7F ? c : '?');
                return -EINVAL;
            }
        }
        out->kind = CANBUS_SOCKETCAN;
        out->fd = fd;
    } else if (klen == 3 && strncmp(spec, "sim", 3) == 0) {
        if (rlen == 0) {
            seterr(err, errlen, "bad bus spec '%s': missing socket path after 'sim:'", spec);
            return -EINVAL;
        }
        if (rlen >= CANBUS_PATH_MAX) {
            seterr(err, errlen, "bad bus spec '%s': socket path is %zu bytes, at most %d allowed",
                   spec, rlen, CANBUS_PATH_MAX - 1);
            return -EINVAL;
        }
        out->kind = CANBUS_SIM;
    } else {
        seterr(err, errlen, "bad bus spec '%s': unknown transport '%.*s' (%s)", spec,
               (int)klen, spec, expect);
        return -EINVAL;
    }
    memcpy(out->target, rest, rlen + 1);
    return 0;
}

/* The size and length of a frame: classic at most 8 bytes, FD (on an FD
 * bus) a DLC length up to 64 and no remote frame. 0 or -EINVAL, why in err. */
static int check_kind_len(const struct canfd_frame *f, size_t size, int fd_capable,
                          char *err, size_t errlen)
{
    if (size == CAN_MTU) {
        if (f->len > CAN_MAX_DLEN) {
            seterr(err, errlen, "classic frame with %u data bytes (at most 8)", f->len);
            return -EINVAL;
        }
    } else if (size == CANFD_MTU) {
        if (!fd_capable) {
            seterr(err, errlen, "CAN FD frame on a bus without CAN FD");
            return -EINVAL;
        }
        if (f->len > CANFD_MAX_DLEN) {
            seterr(err, errlen, "CAN FD frame with %u data bytes (at most 64)", f->len);
            return -EINVAL;
        }
        if (canbits_fd_dlc(f->len) < 0) {
            seterr(err, errlen, "CAN FD frame with %u data bytes: not a DLC length (0-8, 12, 16, 20, 24, 32, 48, 64)",
                   f->len);
            return -EINVAL;
        }
        if (f->can_id & CAN_RTR_FLAG) {
            seterr(err, errlen, "CAN FD has no remote frames");
            return -EINVAL;
        }
    } else {
        seterr(err, errlen, "frame size %zu: expected %d (can_frame) or %d (canfd_frame)",
               size, (int)CAN_MTU, (int)CANFD_MTU);
        return -EINVAL;
    }
    return 0;
}

int canbus_check_frame(const void *frame, size_t size, int fd_capable,
                       char *err, size_t errlen)
{
    struct canbits bits;
    const struct canfd_frame *f = frame;
    if (!frame) {
        seterr(err, errlen, "no frame");
        return -EINVAL;
    }
    if (check_kind_len(f, size, fd_capable, err, errlen) != 0)
        return -EINVAL;
    if (f->can_id & CAN_ERR_FLAG) {
        seterr(err, errlen, "error frames cannot be sent");
        return -EINVAL;
    }
    if (!(f->can_id & CAN_EFF_FLAG) && (f->can_id & CAN_EFF_MASK) > CAN_SFF_MASK) {
        seterr(err, errlen, "identifier 0x%X needs the extended format (CAN_EFF_FLAG)",
               f->can_id & CAN_EFF_MASK);
        return -EINVAL;
    }
    if (canbits_frame(f, size == CANFD_MTU, &bits) != 0) {
        seterr(err, errlen, "frame cannot be sent");
        return -EINVAL;
    }
    return 0;
}

/* ---- SocketCAN --------------------------------------------------------- */

static int open_socketcan(struct canbus *b, const char *ifname, int want_fd,
                          const struct canbus_opts *o, char *err, size_t errlen)
{
    int s = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (s < 0) {
        int e = errno;
        seterr(err, errlen, "socketcan:%s: socket(PF_CAN): %s%s", ifname, strerror(e),
               e == EAFNOSUPPORT ? " (this kernel has no SocketCAN: use the simulated bus, "
                                   "sim:PATH, or a vcan under qemu, tests/vcan/run.sh)" : "");
        return -e;
    }
    unsigned idx = if_nametoindex(ifname);
    if (idx == 0) {
        int e = errno;
        if (e == ENODEV || e == ENXIO)
            seterr(err, errlen, "socketcan:%s: no such interface (%s)", ifname, strerror(e));
        else
            seterr(err, errlen, "socketcan:%s: if_nametoindex: %s", ifname, strerror(e));
        close(s);
        return -e;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof(ifr));
    strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
    int fdcap = 0;
    if (want_fd) {
        int one = 1;
        int bad = 1;
        if (o->no_fd)
            seterr(err, errlen, "socketcan-fd:%s: this program carries classic frames only: "
                   "use socketcan:%s", ifname, ifname);
        else if (ioctl(s, SIOCGIFMTU, &ifr) != 0 || ifr.ifr_mtu != CANFD_MTU)
            seterr(err, errlen, "socketcan-fd:%s: the interface carries classic frames only "
                   "(MTU not 72): switch CAN FD on (a vcan: ip link set %s mtu 72; an adapter: "
                   "ip link set %s type can bitrate 1000000 dbitrate 5000000 fd on) or use "
                   "socketcan:%s", ifname, ifname, ifname, ifname);
        else if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof(one)) != 0)
            seterr(err, errlen, "socketcan-fd:%s: CAN_RAW_FD_FRAMES: %s: use socketcan:%s",
                   ifname, strerror(errno), ifname);
        else
            bad = 0;
        if (bad) {
            close(s);
            return -EPROTONOSUPPORT;
        }
        fdcap = 1;
    }
    if (o->recv_own) {
        int one = 1;
        setsockopt(s, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof(one));
    }
    /* each frame's time is the kernel's, when it reached the socket
     * (SO_TIMESTAMPNS; recv_socketcan()), not when a loaded reader got to it;
     * where the kernel refuses, the time of the read */
    int stamp = 1;
    b->kstamp = setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &stamp, sizeof(stamp)) == 0;
    /* the controller's state changes come as error frames (canbus_err_frame()) */
    can_err_mask_t errs = CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
    setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errs, sizeof(errs));
    b->es.known = 1;
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(s, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
        int e = errno;
        seterr(err, errlen, "socketcan:%s: bind: %s", ifname, strerror(e));
        close(s);
        return -e;
    }
    b->fd = s;
    b->fd_capable = fdcap;
    return 0;
}

/* ---- simulated bus ------------------------------------------------------ */

/* send_msg() with send(2)'s flags (MSG_DONTWAIT: -EAGAIN when full). */
/* One message into buf (SBP_MSG_MAX bytes): its size. */
static size_t build_msg(uint8_t *buf, uint8_t type, uint8_t flags, uint32_t epoch, uint64_t t,
                        const void *payload, size_t len)
{
    struct sbp_hdr h;
    memset(&h, 0, sizeof(h));
    h.type = type;
    h.flags = flags;
    h.len = (uint16_t)len;
    h.epoch = epoch;
    h.time_ns = t;
    memcpy(buf, &h, sizeof(h));
    if (len)
        memcpy(buf + sizeof(h), payload, len);
    return sizeof(h) + len;
}

static int send_msg_flags(int fd, int msgflags, uint8_t type, uint8_t flags, uint32_t epoch,
                          uint64_t t, const void *payload, size_t len)
{
    uint8_t buf[SBP_MSG_MAX];
    if (len > SBP_TEXT_MAX)
        return -EMSGSIZE;
    size_t n = build_msg(buf, type, flags, epoch, t, payload, len);
    for (;;) {
        ssize_t r = send(fd, buf, n, MSG_NOSIGNAL | msgflags);
        if (r >= 0)
            return 0;
        if (errno != EINTR)
            return -errno;
    }
}

static int send_msg(int fd, uint8_t type, uint8_t flags, uint32_t epoch,
                    uint64_t t, const void *payload, size_t len)
{
    return send_msg_flags(fd, 0, type, flags, epoch, t, payload, len);
}

/* A message of this handle to the bus: through its socket or its pipe. */
static int flush_tx(canbus_t *bus);

static int bus_msg(canbus_t *bus, int msgflags, uint8_t type, uint8_t flags, uint64_t t,
                   const void *payload, size_t len)
{
    if (bus->tx_n) { /* the frames held back go first, in order */
        int r = flush_tx(bus);
        if (r < 0)
            return r;
    }
    if (!bus->piped)
        return send_msg_flags(bus->fd, msgflags, type, flags, bus->epoch, t, payload, len);
    uint8_t buf[SBP_MSG_MAX];
    if (len > SBP_TEXT_MAX)
        return -EMSGSIZE;
    return bus->pipe.send(bus->pipe.ctx, buf, build_msg(buf, type, flags, bus->epoch, t, payload, len));
}

/* poll() with a timeout in ns (< 0: forever). */
static int poll_ns(struct pollfd *p, int64_t timeout_ns)
{
    if (timeout_ns < 0)
        return ppoll(p, 1, NULL, NULL);
    struct timespec ts = {.tv_sec = (time_t)(timeout_ns / 1000000000),
                          .tv_nsec = (long)(timeout_ns % 1000000000)};
    return ppoll(p, 1, &ts, NULL);
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ns_of(&ts);
}

/* Reads one message within timeout_ns (< 0: forever). >0 size, 0 timeout.
 * (No spinning before sleeping here: with ten processes on two cores,
 * spinning clients slowed the bus down; measured, docs/simbus.md.) */
static int recv_msg_ns(int fd, uint8_t *buf, size_t cap, int64_t timeout_ns)
{
    struct pollfd p = {.fd = fd, .events = POLLIN};
    for (;;) {
        /* no timeout, or none to wait: recv() alone, one system call a
         * message instead of two (a lockstep participant's every wake-up) */
        int r = timeout_ns > 0 ? poll_ns(&p, timeout_ns) : 1;
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return -errno;
        if (r == 0)
            return 0;
        ssize_t n = recv(fd, buf, cap, timeout_ns == 0 ? MSG_DONTWAIT : 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && timeout_ns == 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return 0;
        if (n < 0)
            return -errno;
        if (n == 0)
            return -EPIPE;
        if ((size_t)n < sizeof(struct sbp_hdr))
            return -EPROTO;
        return (int)n;
    }
}

/* A batched handle's held-back messages in one sendmmsg() (more if the
 * socket takes fewer): 0, or -errno (they are dropped then). */
static int flush_tx(canbus_t *bus)
{
    struct mmsghdr mm[TX_BATCH];
    struct iovec iov[TX_BATCH];
    unsigned n = bus->tx_n, done = 0;
    bus->tx_n = 0;
    memset(mm, 0, sizeof(mm));
    for (unsigned i = 0; i < n; i++) {
        iov[i].iov_base = bus->tx_buf[i];
        iov[i].iov_len = bus->tx_len[i];
        mm[i].msg_hdr.msg_iov = &iov[i];
        mm[i].msg_hdr.msg_iovlen = 1;
    }
    while (done < n) {
        int r = sendmmsg(bus->fd, mm + done, n - done, MSG_NOSIGNAL);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return -errno;
        done += (unsigned)r;
    }
    return 0;
}

/* Holds one message back for the next flush_tx() (first flushing a full
 * batch): 0, or -errno. */
static int hold_msg(canbus_t *bus, uint8_t type, uint8_t flags, uint64_t t, const void *payload,
                    size_t len)
{
    if (bus->tx_n == TX_BATCH) {
        int r = flush_tx(bus);
        if (r < 0)
            return r;
    }
    bus->tx_len[bus->tx_n] = build_msg(bus->tx_buf[bus->tx_n], type, flags, bus->epoch, t,
                                       payload, len);
    bus->tx_n++;
    return 0;
}

/* recv_msg_ns() for a batched handle: the next message read ahead, or
 * (none left) up to RX_BATCH at once -- waiting for the first only. The
 * frames held back go out before it waits. */
static int recv_ahead(canbus_t *bus, uint8_t *buf, size_t cap, int64_t timeout_ns)
{
    if (bus->rx_next == bus->rx_n) {
        if (timeout_ns != 0 && bus->tx_n) {
            int r = flush_tx(bus);
            if (r < 0)
                return r;
        }
        if (timeout_ns > 0) {
            struct pollfd p = {.fd = bus->fd, .events = POLLIN};
            int r;
            while ((r = poll_ns(&p, timeout_ns)) < 0 && errno == EINTR)
                ;
            if (r < 0)
                return -errno;
            if (r == 0)
                return 0;
        }
        struct mmsghdr mm[RX_BATCH];
        struct iovec iov[RX_BATCH];
        memset(mm, 0, sizeof(mm));
        for (unsigned i = 0; i < RX_BATCH; i++) {
            iov[i].iov_base = bus->rx_buf + (size_t)i * SBP_MSG_MAX;
            iov[i].iov_len = SBP_MSG_MAX;
            mm[i].msg_hdr.msg_iov = &iov[i];
            mm[i].msg_hdr.msg_iovlen = 1;
        }
        int n;
        while ((n = recvmmsg(bus->fd, mm, RX_BATCH, timeout_ns < 0 ? MSG_WAITFORONE : MSG_DONTWAIT,
                             NULL)) < 0 && errno == EINTR)
            ;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return 0;
        if (n < 0)
            return -errno;
        if (n == 0)
            return -EPIPE;
        for (int i = 0; i < n; i++)
            bus->rx_len[i] = mm[i].msg_len;
        bus->rx_n = (unsigned)n;
        bus->rx_next = 0;
    }
    unsigned i = bus->rx_next++;
    size_t n = bus->rx_len[i];
    if (n == 0) { /* the end of the connection */
        bus->rx_next = bus->rx_n = 0;
        return -EPIPE;
    }
    if (n < sizeof(struct sbp_hdr))
        return -EPROTO;
    if (n > cap)
        n = cap;
    memcpy(buf, bus->rx_buf + (size_t)i * SBP_MSG_MAX, n);
    return (int)n;
}

static int recv_msg(int fd, uint8_t *buf, size_t cap, int timeout_ms)
{
    return recv_msg_ns(fd, buf, cap, timeout_ms < 0 ? -1 : (int64_t)timeout_ms * 1000000);
}

/* Checks one message of n bytes (at least a header) that came from the bus:
 * its header's length must be the bytes that came after it, and a frame
 * must be a frame this bus carries (canbus_check_frame(): classic at most
 * 8 bytes, FD a DLC length up to 64). Fills *h. Returns 0, or -EPROTO with
 * the reason in why: the message is refused and nothing of it is used. */
static int sbp_check_msg(const uint8_t *buf, size_t n, int fd_capable, struct sbp_hdr *h,
                         char *why, size_t whylen)
{
    memcpy(h, buf, sizeof(*h));
    size_t body = n - sizeof(*h);
    if (h->len != body) {
        seterr(why, whylen, "message of type %u says %u bytes follow its header, %zu came",
               h->type, h->len, body);
        return -EPROTO;
    }
    if (h->type == SBP_ERRSTATE && body != sizeof(struct sbp_errstate)) {
        seterr(why, whylen, "controller state message of %zu bytes, expected %zu", body,
               sizeof(struct sbp_errstate));
        return -EPROTO;
    }
    if (h->type == SBP_FRAME) {
        size_t size = (h->flags & SBP_F_FD) ? CANFD_MTU : CAN_MTU;
        if (body != size) {
            seterr(why, whylen, "%s frame message of %zu bytes, expected %zu",
                   size == CANFD_MTU ? "CAN FD" : "classic", body, size);
            return -EPROTO;
        }
        struct canfd_frame f;
        memset(&f, 0, sizeof(f));
        memcpy(&f, buf + sizeof(*h), size);
        char fwhy[160];
        if (canbus_check_frame(&f, size, fd_capable, fwhy, sizeof(fwhy)) != 0) {
            seterr(why, whylen, "frame refused: %s", fwhy);
            return -EPROTO;
        }
    }
    return 0;
}

/* The hello of a client of `role` with these options (no name: "pid<PID>"). */
static void make_hello(struct sbp_hello *h, uint32_t role, const struct canbus_opts *o)
{
    memset(h, 0, sizeof(*h));
    h->version = SBP_VERSION;
    h->role = role;
    h->lockstep = (uint32_t)o->lockstep;
    h->recv_own = o->recv_own ? 1u : 0u;
    if (o->name && *o->name)
        strncpy(h->name, o->name, sizeof(h->name) - 1);
    else
        (void)snprintf(h->name, sizeof(h->name), "pid%ld", (long)getpid());
}

static int sim_connect(const char *path, uint32_t role, const struct canbus_opts *o,
                       struct sbp_welcome *w, char *err, size_t errlen)
{
    int s = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (s < 0) {
        int e = errno;
        seterr(err, errlen, "sim:%s: socket(AF_UNIX): %s", path, strerror(e));
        return -e;
    }
    struct sockaddr_un a;
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    strncpy(a.sun_path, path, sizeof(a.sun_path) - 1);
    if (connect(s, (struct sockaddr *)&a, sizeof(a)) < 0) {
        int e = errno;
        seterr(err, errlen, "sim:%s: connect: %s%s", path, strerror(e),
               (e == ENOENT || e == ECONNREFUSED) ? " (is jaco2-bus running there?)" : "");
        close(s);
        return -e;
    }
    struct sbp_hello h;
    make_hello(&h, role, o);
    int r = send_msg(s, SBP_HELLO, 0, 0, 0, &h, sizeof(h));
    if (r < 0) {
        seterr(err, errlen, "sim:%s: send: %s", path, strerror(-r));
        close(s);
        return r;
    }
    uint8_t buf[SBP_MSG_MAX];
    uint64_t deadline = mono_ms() + WELCOME_TIMEOUT_MS;
    for (;;) {
        uint64_t now = mono_ms();
        int left = now >= deadline ? 0 : (int)(deadline - now);
        r = recv_msg(s, buf, sizeof(buf), left);
        if (r == 0) {
            seterr(err, errlen, "sim:%s: no answer from the bus within %d s", path,
                   WELCOME_TIMEOUT_MS / 1000);
            close(s);
            return -ETIMEDOUT;
        }
        if (r < 0) {
            seterr(err, errlen, "sim:%s: %s", path,
                   r == -EPIPE ? "the bus closed the connection" : strerror(-r));
            close(s);
            return r;
        }
        struct sbp_hdr hd;
        char why[160];
        if (sbp_check_msg(buf, (size_t)r, 1, &hd, why, sizeof(why)) != 0) {
            seterr(err, errlen, "sim:%s: malformed message from the bus: %s", path, why);
            close(s);
            return -EPROTO;
        }
        if (hd.type == SBP_ERROR) {
            seterr(err, errlen, "sim:%s: refused: %.*s", path, (int)hd.len,
                   (const char *)buf + sizeof(hd));
            close(s);
            return -ECONNREFUSED;
        }
        if (hd.type == SBP_WELCOME && hd.len >= sizeof(*w)) {
            memcpy(w, buf + sizeof(hd), sizeof(*w));
            return s;
        }
    }
}

/* The bus's welcome into b: 0, or -EPROTO (another protocol version). */
static int sim_welcomed(struct canbus *b, const struct sbp_welcome *w, const struct canbus_opts *o,
                        char *err, size_t errlen)
{
    if (w->version != SBP_VERSION) {
        seterr(err, errlen, "%s: bus speaks protocol version %u, this client %u", b->spec,
               w->version, SBP_VERSION);
        return -EPROTO;
    }
    b->fd_capable = w->fd != 0;
    b->dbitrate = w->fd != 0 ? w->dbitrate : 0u;
    b->lockstep_bus = w->lockstep != 0;
    b->ls = o->lockstep;
    b->client_id = w->client_id;
    b->time_ns = w->time_ns;
    return 0;
}

/* canbus_open() without errno: *e is the cause when NULL is returned. */
static canbus_t *open_bus(const char *spec, const struct canbus_opts *opts,
                          char *err, size_t errlen, int *e)
{
    struct canbus_spec sp;
    struct canbus_opts o;
    memset(&o, 0, sizeof(o));
    if (opts)
        o = *opts;
    *e = EINVAL;
    if (canbus_spec_parse(spec, &sp, err, errlen) != 0)
        return NULL;
    if (o.name && strlen(o.name) >= CANBUS_NAME_MAX) {
        seterr(err, errlen, "%s: client name '%s' too long (at most %d characters)", spec,
               o.name, CANBUS_NAME_MAX - 1);
        return NULL;
    }
    struct canbus *b = calloc(1, sizeof(*b));
    if (!b) {
        *e = ENOMEM;
        seterr(err, errlen, "%s: out of memory", spec);
        return NULL;
    }
    b->kind = sp.kind;
    b->fd = -1;
    b->nonblock = o.nonblock != 0;
    (void)snprintf(b->spec, sizeof(b->spec), "%s", spec);
    if (sp.kind == CANBUS_SOCKETCAN) {
        int r = open_socketcan(b, sp.target, sp.fd, &o, err, errlen);
        if (r != 0) {
            *e = -r;
            free(b);
            return NULL;
        }
        return b;
    }
    struct sbp_welcome w;
    int s = sim_connect(sp.target, SBP_ROLE_NODE, &o, &w, err, errlen);
    if (s < 0) {
        *e = -s;
        free(b);
        return NULL;
    }
    if (sim_welcomed(b, &w, &o, err, errlen) != 0) {
        *e = EPROTO;
        close(s);
        free(b);
        return NULL;
    }
    b->fd = s;
    if (b->lockstep_bus && b->ls != CANBUS_LS_NONE && !b->nonblock) {
        b->rx_buf = malloc((size_t)RX_BATCH * SBP_MSG_MAX);
        b->batched = b->rx_buf != NULL; /* else one message a call, as other clients */
    }
    return b;
}

canbus_t *canbus_open(const char *spec, const struct canbus_opts *opts,
                      char *err, size_t errlen)
{
    int e = 0;
    canbus_t *b = open_bus(spec, opts, err, errlen, &e);
    if (!b)
        errno = e;
    return b;
}

/* The hello through a pipe, and the welcome it answers at once: 0, or -1. */
static int pipe_hello(struct canbus *b, const struct canbus_opts *o, struct sbp_welcome *w,
                      char *err, size_t errlen)
{
    struct sbp_hello h;
    make_hello(&h, SBP_ROLE_NODE, o);
    uint8_t buf[SBP_MSG_MAX];
    int r = b->pipe.send(b->pipe.ctx, buf, build_msg(buf, SBP_HELLO, 0, 0, 0, &h, sizeof(h)));
    while (r >= 0) {
        r = b->pipe.recv(b->pipe.ctx, buf, sizeof(buf));
        if (r <= 0)
            break;
        struct sbp_hdr hd;
        char why[160];
        if ((size_t)r < sizeof(hd) || sbp_check_msg(buf, (size_t)r, 1, &hd, why, sizeof(why)) != 0)
            break;
        if (hd.type == SBP_ERROR) {
            seterr(err, errlen, "%s: refused: %.*s", b->spec, (int)hd.len,
                   (const char *)buf + sizeof(hd));
            return -1;
        }
        if (hd.type == SBP_WELCOME && hd.len >= sizeof(*w)) {
            memcpy(w, buf + sizeof(hd), sizeof(*w));
            return 0;
        }
    }
    seterr(err, errlen, "%s: no welcome from the bus (%s)", b->spec,
           r < 0 ? strerror(-r) : "nothing answered the hello");
    return -1;
}

canbus_t *canbus_open_pipe(const struct canbus_pipe *pipe, const struct canbus_opts *opts,
                           char *err, size_t errlen)
{
    struct canbus_opts o;
    memset(&o, 0, sizeof(o));
    if (opts)
        o = *opts;
    if (!pipe || !pipe->send || !pipe->recv || (o.name && strlen(o.name) >= CANBUS_NAME_MAX)) {
        seterr(err, errlen, "pipe: %s", pipe ? "client name too long" : "no pipe");
        return NULL;
    }
    struct canbus *b = calloc(1, sizeof(*b));
    if (!b) {
        seterr(err, errlen, "pipe: out of memory");
        return NULL;
    }
    b->kind = CANBUS_SIM;
    b->fd = -1;
    b->piped = 1;
    b->pipe = *pipe;
    (void)snprintf(b->spec, sizeof(b->spec), "pipe:%s", o.name ? o.name : "");
    struct sbp_welcome w;
    if (pipe_hello(b, &o, &w, err, errlen) != 0 || sim_welcomed(b, &w, &o, err, errlen) != 0) {
        b->piped = 0; /* never joined: nothing to close */
        canbus_close(b);
        return NULL;
    }
    return b;
}

void canbus_close(canbus_t *bus)
{
    if (!bus)
        return;
    if (bus->tx_n)
        (void)flush_tx(bus); /* what was sent reaches the bus, as unbatched */
    free(bus->rx_buf);
    if (bus->fd >= 0)
        close(bus->fd);
    if (bus->piped && bus->pipe.close)
        bus->pipe.close(bus->pipe.ctx);
    free(bus);
}

int canbus_fd(const canbus_t *bus) { return bus->fd; }
int canbus_fd_capable(const canbus_t *bus) { return bus->fd_capable; }
uint32_t canbus_data_bitrate(const canbus_t *bus) { return bus->dbitrate; }
enum canbus_kind canbus_kind(const canbus_t *bus) { return bus->kind; }
int canbus_is_lockstep(const canbus_t *bus) { return bus->lockstep_bus; }
uint32_t canbus_client_id(const canbus_t *bus) { return bus->client_id; }
const char *canbus_error(const canbus_t *bus) { return bus->err; }
uint64_t canbus_refused(const canbus_t *bus) { return bus->refused; }
void canbus_err_state(const canbus_t *bus, struct canbus_errstate *out) { *out = bus->es; }

const char *canbus_err_state_name(enum canbus_err_state s)
{
    switch (s) {
    case CANBUS_ERR_ACTIVE: return "error active";
    case CANBUS_ERR_PASSIVE: return "error passive";
    case CANBUS_ERR_BUS_OFF: return "bus-off";
    }
    return "unknown";
}

int canbus_err_frame(struct canbus_errstate *st, const struct can_frame *f)
{
    if ((f->can_id & CAN_ERR_FLAG) == 0)
        return 0;
    struct canbus_errstate o = *st;
    canid_t cls = f->can_id & CAN_ERR_MASK;
    if (cls & CAN_ERR_CNT) {
        st->tec = f->data[6];
        st->rec = f->data[7];
    }
    if (cls & CAN_ERR_CRTL) {
        if (f->data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
            st->state = CANBUS_ERR_PASSIVE;
        else if (f->data[1] & CAN_ERR_CRTL_ACTIVE)
            st->state = CANBUS_ERR_ACTIVE;
    }
    if (cls & CAN_ERR_BUSOFF) {
        st->state = CANBUS_ERR_BUS_OFF;
        st->bus_off_count++;
    }
    if (cls & CAN_ERR_RESTARTED) {
        st->state = CANBUS_ERR_ACTIVE;
        st->tec = 0;
        st->rec = 0;
    }
    st->known = 1;
    if (o.state != st->state || o.tec != st->tec || o.rec != st->rec ||
        o.bus_off_count != st->bus_off_count)
        st->changes++;
    return 1;
}

uint64_t canbus_time_ns(const canbus_t *bus)
{
    if (bus->kind == CANBUS_SIM && bus->lockstep_bus)
        return bus->time_ns;
    return realtime_ns();
}

int canbus_send(canbus_t *bus, const void *frame, size_t size)
{
    char why[160];
    if (canbus_check_frame(frame, size, bus->fd_capable, why, sizeof(why)) != 0) {
        seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, why);
        return -EINVAL;
    }
    if (bus->kind == CANBUS_SOCKETCAN) {
        for (;;) {
            ssize_t r = bus->nonblock ? send(bus->fd, frame, size, MSG_DONTWAIT)
                                      : write(bus->fd, frame, size);
            if (r == (ssize_t)size)
                return 0;
            if (r < 0 && errno == EINTR)
                continue;
            int e = r < 0 ? errno : EIO;
            seterr(bus->err, sizeof(bus->err), "%s: write: %s", bus->spec, strerror(e));
            return -e;
        }
    }
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    memcpy(&f, frame, size);
    if (bus->batched) { /* time stands until this participant's DONE: it goes with it */
        int r = hold_msg(bus, SBP_FRAME, size == CANFD_MTU ? SBP_F_FD : 0, 0, &f, size);
        if (r < 0)
            seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, strerror(-r));
        return r;
    }
    int r = bus_msg(bus, bus->nonblock ? MSG_DONTWAIT : 0, SBP_FRAME,
                    size == CANFD_MTU ? SBP_F_FD : 0, 0, &f, size);
    if (r < 0)
        seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, strerror(-r));
    return r;
}

/* SocketCAN: a frame, 0 on timeout, or -errno. */
static int recv_socketcan(canbus_t *bus, struct canfd_frame *out, int64_t timeout_ns,
                          struct canbus_meta *meta)
{
    struct pollfd p = {.fd = bus->fd, .events = POLLIN};
    for (;;) {
        /* timeout 0 (a node's HAL, every tick): one non-blocking read
         * and no poll, one system call when nothing is waiting */
        int r = timeout_ns == 0 ? 1 : poll_ns(&p, timeout_ns);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            int e = errno;
            seterr(bus->err, sizeof(bus->err), "%s: poll: %s", bus->spec, strerror(e));
            return -e;
        }
        if (r == 0)
            return 0;
        memset(out, 0, sizeof(*out));
        struct iovec iov = {.iov_base = out, .iov_len = sizeof(*out)};
        union {
            struct cmsghdr align;
            char buf[CMSG_SPACE(sizeof(struct timespec))];
        } ctl;
        struct msghdr mh = {.msg_iov = &iov, .msg_iovlen = 1};
        if (bus->kstamp) {
            mh.msg_control = ctl.buf;
            mh.msg_controllen = sizeof(ctl.buf);
        }
        ssize_t n = recvmsg(bus->fd, &mh, MSG_DONTWAIT);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            if (timeout_ns == 0)
                return 0;
            continue; /* readable, then taken by no one else: poll again */
        }
        if (n < 0) {
            int e = errno;
            seterr(bus->err, sizeof(bus->err), "%s: read: %s", bus->spec, strerror(e));
            return -e;
        }
        if (n != CAN_MTU && n != CANFD_MTU) {
            seterr(bus->err, sizeof(bus->err), "%s: read: incomplete frame (%zd bytes)",
                   bus->spec, n);
            return -EPROTO;
        }
        if (n == CAN_MTU && canbus_err_frame(&bus->es, (const struct can_frame *)out))
            continue; /* the controller's state, kept (canbus_err_state()) */
        char why[160];
        if (check_kind_len(out, (size_t)n, bus->fd_capable, why, sizeof(why)) != 0) {
            /* refused and counted, never passed on; the reading goes on */
            bus->refused++;
            seterr(bus->err, sizeof(bus->err), "%s: read: frame refused: %s", bus->spec, why);
            continue;
        }
        if (meta) {
            meta->time_ns = 0;
            for (struct cmsghdr *c = CMSG_FIRSTHDR(&mh); c; c = CMSG_NXTHDR(&mh, c))
                if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS &&
                    c->cmsg_len >= CMSG_LEN(sizeof(struct timespec))) {
                    struct timespec ts;
                    memcpy(&ts, CMSG_DATA(c), sizeof(ts));
                    meta->time_ns = ns_of(&ts);
                }
            if (meta->time_ns == 0)
                meta->time_ns = realtime_ns();
            meta->from = 0;
        }
        return (int)n;
    }
}

/* The bus's SBP_ERRSTATE (its size checked): this client's controller state;
 * a state the protocol does not know is refused, the last one kept. */
static void take_errstate(canbus_t *bus, const uint8_t *body)
{
    struct sbp_errstate m;
    memcpy(&m, body, sizeof(m));
    if (m.state > SBP_ERR_BUS_OFF) {
        bus->refused++;
        seterr(bus->err, sizeof(bus->err), "%s: controller state %u from the bus refused "
               "(0 error active, 1 error passive, 2 bus-off)", bus->spec, m.state);
        return;
    }
    struct canbus_errstate *e = &bus->es;
    if (!e->known || (uint32_t)e->state != m.state || e->tec != m.tec || e->rec != m.rec ||
        e->bus_off_count != m.bus_off_count)
        e->changes++;
    e->known = 1;
    e->state = (enum canbus_err_state)m.state;
    e->tec = m.tec;
    e->rec = m.rec;
    e->bus_off_count = m.bus_off_count;
}

/* The simulated bus: a frame, CANBUS_TICK, 0 on timeout, or -errno. */
static int recv_sim(canbus_t *bus, struct canfd_frame *out, int64_t timeout_ns,
                    struct canbus_meta *meta)
{
    uint8_t buf[SBP_MSG_MAX];
    uint64_t deadline = timeout_ns < 0 ? 0 : mono_ns() + (uint64_t)timeout_ns;
    for (;;) {
        int64_t left = -1;
        if (timeout_ns >= 0) {
            uint64_t now = mono_ns();
            left = now >= deadline ? 0 : (int64_t)(deadline - now);
        }
        int r = bus->piped     ? bus->pipe.recv(bus->pipe.ctx, buf, sizeof(buf))
                : bus->batched ? recv_ahead(bus, buf, sizeof(buf), left)
                               : recv_msg_ns(bus->fd, buf, sizeof(buf), left);
        if (r > 0 && (size_t)r < sizeof(struct sbp_hdr))
            r = -EPROTO;
        if (r == 0)
            return 0;
        if (r < 0) {
            seterr(bus->err, sizeof(bus->err), "%s: %s", bus->spec,
                   r == -EPIPE ? "the bus went away" : strerror(-r));
            return r;
        }
        struct sbp_hdr h;
        char why[160];
        if (sbp_check_msg(buf, (size_t)r, bus->fd_capable, &h, why, sizeof(why)) != 0) {
            /* refused and counted, the connection goes on; the reason stays in canbus_error() */
            bus->refused++;
            seterr(bus->err, sizeof(bus->err), "%s: malformed message from the bus refused: %s",
                   bus->spec, why);
            continue;
        }
        if (h.epoch > bus->epoch)
            bus->epoch = h.epoch;
        if (h.type == SBP_FRAME) {
            size_t size = (h.flags & SBP_F_FD) ? CANFD_MTU : CAN_MTU;
            memset(out, 0, sizeof(*out));
            memcpy(out, buf + sizeof(h), size);
            if (bus->lockstep_bus)
                bus->time_ns = h.time_ns;
            if (meta) {
                meta->time_ns = h.time_ns;
                meta->from = h.from;
            }
            return (int)size;
        }
        if (h.type == SBP_TICK) {
            bus->time_ns = h.time_ns;
            if (meta) {
                meta->time_ns = h.time_ns;
                meta->from = 0;
            }
            return CANBUS_TICK;
        }
        if (h.type == SBP_ERROR) {
            seterr(bus->err, sizeof(bus->err), "%s: the bus refused: %.*s", bus->spec,
                   (int)h.len, (const char *)buf + sizeof(h));
            continue;
        }
        if (h.type == SBP_ERRSTATE)
            take_errstate(bus, buf + sizeof(h));
    }
}

static int recv_inner(canbus_t *bus, struct canfd_frame *out, int64_t timeout_ns,
                      struct canbus_meta *meta)
{
    return bus->kind == CANBUS_SOCKETCAN ? recv_socketcan(bus, out, timeout_ns, meta)
                                         : recv_sim(bus, out, timeout_ns, meta);
}

/* The tick of canbus_done() comes from the bus only for lockstep
 * participants; everywhere else this handle keeps it on the local clock. */
static int local_ticks(const canbus_t *bus)
{
    return !(bus->kind == CANBUS_SIM && bus->lockstep_bus && bus->ls != CANBUS_LS_NONE);
}

int canbus_recv(canbus_t *bus, struct canfd_frame *out, int timeout_ms,
                struct canbus_meta *meta)
{
    int64_t tmo = timeout_ms < 0 ? -1 : (int64_t)timeout_ms * 1000000;
    if (!local_ticks(bus) || !bus->tick_pending)
        return recv_inner(bus, out, tmo, meta);
    uint64_t end = tmo < 0 ? 0 : mono_ns() + (uint64_t)tmo;
    for (;;) {
        uint64_t now = realtime_ns();
        if (now >= bus->tick_at) {
            bus->tick_pending = 0;
            if (meta) {
                meta->time_ns = bus->tick_at; /* the time asked for: no drift */
                meta->from = 0;
            }
            return CANBUS_TICK;
        }
        int64_t left = (int64_t)(bus->tick_at - now);
        if (tmo >= 0) {
            uint64_t m = mono_ns();
            if (m >= end)
                return 0;
            if ((int64_t)(end - m) < left)
                left = (int64_t)(end - m);
        }
        int r = recv_inner(bus, out, left, meta);
        if (r != 0)
            return r;
    }
}

int canbus_filter_match(const struct can_filter *f, size_t n, canid_t id)
{
    for (size_t i = 0; i < n; i++) {
        canid_t mask = f[i].can_mask & ~(canid_t)CAN_ERR_FLAG;
        canid_t fid = f[i].can_id & ~(canid_t)CAN_INV_FILTER;
        int m = (id & mask) == (fid & mask);
        if (f[i].can_id & CAN_INV_FILTER)
            m = !m;
        if (m)
            return 1;
    }
    return 0;
}

int canbus_set_filters(canbus_t *bus, const struct can_filter *f, size_t n)
{
    if (n > CANBUS_FILTER_MAX || (n > 0 && !f)) {
        seterr(bus->err, sizeof(bus->err), "%s: %zu filters, at most %d", bus->spec, n,
               CANBUS_FILTER_MAX);
        return -EINVAL;
    }
    if (bus->kind == CANBUS_SOCKETCAN) {
        if (setsockopt(bus->fd, SOL_CAN_RAW, CAN_RAW_FILTER, n ? f : NULL,
                       (socklen_t)(n * sizeof(*f))) < 0) {
            int e = errno;
            seterr(bus->err, sizeof(bus->err), "%s: setsockopt(CAN_RAW_FILTER): %s", bus->spec,
                   strerror(e));
            return -e;
        }
        return 0;
    }
    int r = bus_msg(bus, 0, SBP_FILTER, 0, 0, f, n * sizeof(*f));
    if (r < 0)
        seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, strerror(-r));
    return r;
}

int canbus_set_wake_filters(canbus_t *bus, const struct can_filter *f, size_t n)
{
    if (n > CANBUS_FILTER_MAX || (n > 0 && !f)) {
        seterr(bus->err, sizeof(bus->err), "%s: %zu wake filters, at most %d", bus->spec, n,
               CANBUS_FILTER_MAX);
        return -EINVAL;
    }
    if (bus->kind != CANBUS_SIM || !bus->lockstep_bus || bus->ls != CANBUS_LS_WAKE_ON_RX)
        return 0;
    int r = bus_msg(bus, 0, SBP_WAKE_FILTER, 0, 0, f, n * sizeof(*f));
    if (r < 0)
        seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, strerror(-r));
    return r;
}

int canbus_done(canbus_t *bus, uint64_t until_ns)
{
    if (local_ticks(bus)) {
        bus->tick_at = until_ns;
        bus->tick_pending = 1;
        return 0;
    }
    int r = bus->batched ? hold_msg(bus, SBP_DONE, 0, until_ns, NULL, 0) : 0;
    if (r == 0)
        r = bus->batched ? flush_tx(bus) : bus_msg(bus, 0, SBP_DONE, 0, until_ns, NULL, 0);
    if (r < 0)
        seterr(bus->err, sizeof(bus->err), "%s: send: %s", bus->spec, strerror(-r));
    return r;
}

int canbus_ctl(const char *path, const char *command, char *reply, size_t replylen)
{
    struct canbus_opts o;
    struct sbp_welcome w;
    memset(&o, 0, sizeof(o));
    o.name = "ctl";
    size_t clen = strlen(command);
    if (clen == 0 || clen >= SBP_TEXT_MAX) {
        seterr(reply, replylen, "control command is %s", clen ? "too long" : "empty");
        return -EINVAL;
    }
    int s = sim_connect(path, SBP_ROLE_CTL, &o, &w, reply, replylen);
    if (s < 0)
        return s;
    int r = send_msg(s, SBP_CTL, 0, 0, 0, command, clen);
    if (r < 0) {
        seterr(reply, replylen, "sim:%s: send: %s", path, strerror(-r));
        close(s);
        return r;
    }
    uint8_t buf[SBP_MSG_MAX];
    uint64_t deadline = mono_ms() + CTL_TIMEOUT_MS;
    for (;;) {
        uint64_t now = mono_ms();
        int left = now >= deadline ? 0 : (int)(deadline - now);
        r = recv_msg(s, buf, sizeof(buf), left);
        if (r <= 0) {
            seterr(reply, replylen, "sim:%s: %s", path,
                   r == 0 ? "no answer to the control command" : strerror(-r));
            close(s);
            return r == 0 ? -ETIMEDOUT : r;
        }
        struct sbp_hdr h;
        char why[160];
        if (sbp_check_msg(buf, (size_t)r, 1, &h, why, sizeof(why)) != 0) {
            seterr(reply, replylen, "sim:%s: malformed message from the bus: %s", path, why);
            close(s);
            return -EPROTO;
        }
        if (h.type != SBP_REPLY)
            continue;
        seterr(reply, replylen, "%.*s", (int)h.len, (const char *)buf + sizeof(h));
        close(s);
        return h.len >= 6 && memcmp(buf + sizeof(h), "error:", 6) == 0 ? 1 : 0;
    }
}
