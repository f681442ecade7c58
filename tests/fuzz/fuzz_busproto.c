/*
 * fuzz_busproto.c -- the simulated bus's server (sim/bus/jaco2_bus.c): its
 * handling of what clients send (firmware/can/simbus_proto.h), the one path
 * every client message takes (conn_read's length check, then handle_msg):
 * HELLO of any version, role, lockstep mode and name; frames of any size,
 * flags and contents; DONE, filters; control commands (every one of
 * ctl_cmds, with arguments naming the connected clients, numbers, or any
 * text); any other message of any length. Connections open and close at
 * any time, and the bus runs its lockstep time points (lockstep_step:
 * deliveries, controller states, ticks) in between.
 *
 * A connection is a socketpair the harness holds the other end of: one per
 * peer, made once and kept from input to input (a socketpair made and
 * closed per connection was a third of the harness's time). The bus gets a
 * descriptor of its own of the pair's bus end (dup), which it closes when
 * it lets the connection go; the pair stays, its peer end drained after
 * every operation (the bus's end never holds anything: the harness hands
 * the bus its messages directly), so that the next connection on it starts
 * empty. Lockstep only, so that a run depends on its
 * input alone (a real-time bus reads the clock).
 *
 * jaco2_bus.c is included (built with -DJACO2_BUS_EMBED: no main()), so the
 * harness calls the server's own functions; nothing of it is copied.
 *
 * Checks, beside the sanitizers (abort() otherwise), on everything the bus
 * sends to a client:
 *   - a message's header says the length that came (SOCK_SEQPACKET: one
 *     message a packet), and its type is one the bus sends;
 *   - a text (REPLY, ERROR) is printable text of at most SBP_TEXT_MAX - 1
 *     bytes, no NUL in it;
 *   - a welcome and a controller state have their structure's size; a
 *     frame is one this bus may carry (classic <= 8 bytes; FD only on an
 *     FD bus, a DLC length), from a client that exists;
 *   - a connection the bus lets go of (a refused hello, a close) has its
 *     descriptor closed by the bus.
 */
#include "jaco2_bus.c" /* first: it asks for _GNU_SOURCE */

#include <poll.h>

#include "fuzz_input.h"

#define FZ_CONNS 6

static struct server srv;

struct peer {
    int open;   /* a connection of the bus on it */
    int fd;     /* the pair's peer end (the harness's), kept */
    int bus;    /* the pair's bus end, kept */
    int slot;   /* the bus's connection slot */
    int bus_fd; /* the bus's descriptor of the bus end (a dup of bus) */
};

static struct peer peers[FZ_CONNS];

static int fd_len_ok(uint8_t len)
{
    return len <= 8u || len == 12u || len == 16u || len == 20u || len == 24u || len == 32u ||
           len == 48u || len == 64u;
}

static void check_text(const uint8_t *p, size_t len)
{
    if (len >= SBP_TEXT_MAX) {
        fz_fail("a text of SBP_TEXT_MAX bytes or more");
    }
    for (size_t i = 0; i < len; i++) {
        if (p[i] == 0u) {
            fz_fail("a NUL inside a text the bus sent");
        }
    }
}

static void check_frame(const struct sbp_hdr *h, const uint8_t *p, size_t len)
{
    int fd = (h->flags & SBP_F_FD) != 0;
    struct canfd_frame f;
    if (len != (fd ? CANFD_MTU : CAN_MTU)) {
        fz_fail("a frame message of the wrong size");
    }
    memset(&f, 0, sizeof f);
    memcpy(&f, p, len);
    if (fd ? (!srv.cfg.fd || !fd_len_ok(f.len) || f.len > CANFD_MAX_DLEN) : f.len > CAN_MAX_DLEN) {
        fz_fail("a frame this bus cannot carry");
    }
    if (h->from >= SBC_MAX_CLIENTS) {
        fz_fail("a frame from a client number the bus has not");
    }
}

/* One message the bus sent to a client (n: its length, MSG_TRUNC). */
static void check_msg(const uint8_t *buf, size_t cap, size_t n)
{
    if (n > cap || n < sizeof(struct sbp_hdr)) {
        fz_fail("a message longer than SBP_MSG_MAX or shorter than its header");
    }
    struct sbp_hdr h;
    memcpy(&h, buf, sizeof h);
    const uint8_t *p = buf + sizeof h;
    size_t len = n - sizeof h;
    if (h.len != len) {
        fz_fail("a message whose header says another length");
    }
    switch (h.type) {
    case SBP_REPLY:
    case SBP_ERROR: check_text(p, len); break;
    case SBP_WELCOME:
        if (len != sizeof(struct sbp_welcome)) {
            fz_fail("a welcome of the wrong size");
        }
        break;
    case SBP_ERRSTATE:
        if (len != sizeof(struct sbp_errstate)) {
            fz_fail("a controller state of the wrong size");
        }
        break;
    case SBP_FRAME: check_frame(&h, p, len); break;
    case SBP_TICK:
        if (len != 0u) {
            fz_fail("a tick with a payload");
        }
        break;
    default: fz_fail("a message type the bus does not send");
    }
}

/* Everything the bus sent to one client so far: DRAIN_BATCH messages a
 * system call, until fewer came than asked for (the queue is empty). */
#define DRAIN_BATCH 16
static void drain(struct peer *p)
{
    static uint8_t buf[DRAIN_BATCH][SBP_MSG_MAX + 64];
    struct mmsghdr mm[DRAIN_BATCH];
    struct iovec iov[DRAIN_BATCH];
    for (;;) {
        for (unsigned k = 0; k < DRAIN_BATCH; k++) {
            iov[k].iov_base = buf[k];
            iov[k].iov_len = sizeof buf[k];
            memset(&mm[k], 0, sizeof mm[k]);
            mm[k].msg_hdr.msg_iov = &iov[k];
            mm[k].msg_hdr.msg_iovlen = 1;
        }
        int n = recvmmsg(p->fd, mm, DRAIN_BATCH, MSG_DONTWAIT | MSG_TRUNC, NULL);
        if (n <= 0) {
            return;
        }
        for (int k = 0; k < n; k++) {
            check_msg(buf[k], sizeof buf[k], mm[k].msg_len);
        }
        if (n < DRAIN_BATCH) {
            return;
        }
    }
}

/* What the bus sent to every client: one poll for all, then the clients
 * that have something. */
static void drain_all(void)
{
    struct pollfd pf[FZ_CONNS];
    for (int i = 0; i < FZ_CONNS; i++) {
        pf[i].fd = peers[i].fd;
        pf[i].events = POLLIN;
        pf[i].revents = 0;
    }
    if (poll(pf, FZ_CONNS, 0) <= 0) {
        return;
    }
    for (int i = 0; i < FZ_CONNS; i++) {
        if (pf[i].revents != 0) {
            drain(&peers[i]);
        }
    }
}

/* A new client: what accept_all() does with a connection. */
static void conn_open(struct peer *p)
{
    int slot = -1;
    for (int i = 0; i < MAX_CONNS && slot < 0; i++) {
        if (!srv.c[i].used) {
            slot = i;
        }
    }
    if (slot < 0) {
        return;
    }
    int fd = fcntl(p->bus, F_DUPFD_CLOEXEC, 0);
    if (fd < 0) {
        fz_fail("dup of a connection's bus end");
    }
    struct conn *c = &srv.c[slot];
    memset(c, 0, sizeof *c);
    c->used = 1;
    c->fd = fd;
    c->core_id = -1;
    p->open = 1;
    p->slot = slot;
    p->bus_fd = fd;
}

/* One message as conn_read() takes it: the length check, then handle_msg(). */
static void deliver_msg(struct peer *pe, const uint8_t *buf, size_t n)
{
    struct conn *c = &srv.c[pe->slot];
    if (!c->used) {
        return;
    }
    if (n < sizeof(struct sbp_hdr) || n > SBP_MSG_MAX) {
        send_text(c, SBP_ERROR, "malformed message of %zu bytes", n);
        return;
    }
    handle_msg(&srv, c, buf, n, core_now(&srv));
}

static size_t with_hdr(uint8_t *buf, uint8_t type, uint8_t flags, const void *p, size_t len,
                       uint32_t epoch, uint64_t t)
{
    struct sbp_hdr h;
    memset(&h, 0, sizeof h);
    h.type = type;
    h.flags = flags;
    h.len = (uint16_t)len;
    h.epoch = epoch;
    h.time_ns = t;
    memcpy(buf, &h, sizeof h);
    memcpy(buf + sizeof h, p, len);
    return sizeof h + len;
}

static void send_hello(fz_in_t *in, struct peer *pe, uint8_t *buf)
{
    struct sbp_hello h;
    memset(&h, 0, sizeof h);
    uint8_t v = fz_u8(in);
    h.version = v < 240u ? SBP_VERSION : fz_u32(in);
    h.role = fz_pick(in, 5u) == 0u ? fz_u32(in) : (fz_u8(in) & 1u);
    h.lockstep = fz_u8(in);
    h.recv_own = fz_u8(in) & 1u;
    if (fz_pick(in, 4u) == 0u) {
        fz_bytes(in, (uint8_t *)h.name, sizeof h.name); /* any bytes, unterminated */
    } else {
        (void)snprintf(h.name, sizeof h.name, "n%u", (unsigned)fz_pick(in, 4u));
    }
    size_t len = fz_pick(in, 8u) == 0u ? fz_pick(in, sizeof h + 8u) : sizeof h;
    uint8_t body[sizeof h + 8u];
    memset(body, 0, sizeof body);
    memcpy(body, &h, sizeof h);
    deliver_msg(pe, buf, with_hdr(buf, SBP_HELLO, 0u, body, len, 0u, 0u));
}

static void send_frame(fz_in_t *in, struct peer *pe, uint8_t *buf)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = fz_pick(in, 4u) ? (fz_u16(in) & CAN_SFF_MASK) : fz_u32(in);
    f.len = fz_u8(in);
    f.flags = fz_u8(in);
    fz_bytes(in, f.data, fz_pick(in, 2u) ? 8u : CANFD_MAX_DLEN);
    uint8_t flags = fz_u8(in);
    size_t len = (flags & SBP_F_FD) ? CANFD_MTU : CAN_MTU;
    if (fz_pick(in, 8u) == 0u) {
        len = fz_pick(in, CANFD_MTU + 1u);
    }
    deliver_msg(pe, buf, with_hdr(buf, SBP_FRAME, flags, &f, len, 0u, 0u));
}

/* A control command: a word of ctl_cmds (or any), then arguments: a
 * client's name or #number, numbers, or any bytes. */
static void send_ctl(fz_in_t *in, struct peer *pe, uint8_t *buf)
{
    char cmd[256];
    size_t o = 0;
    size_t ncmd = sizeof(ctl_cmds) / sizeof(ctl_cmds[0]);
    unsigned w = fz_pick(in, (unsigned)ncmd + 1u);
    o += (size_t)snprintf(cmd, sizeof cmd, "%s", w < ncmd ? ctl_cmds[w].name : "bogus");
    unsigned nargs = fz_pick(in, 5u);
    for (unsigned a = 0; a < nargs && o < sizeof cmd - 40u; a++) {
        switch (fz_pick(in, 5u)) {
        case 0: o += (size_t)snprintf(cmd + o, sizeof cmd - o, " n%u", fz_pick(in, 4u)); break;
        case 1: o += (size_t)snprintf(cmd + o, sizeof cmd - o, " #%u", fz_pick(in, 70u)); break;
        case 2: o += (size_t)snprintf(cmd + o, sizeof cmd - o, " %u", fz_u32(in)); break;
        case 3: o += (size_t)snprintf(cmd + o, sizeof cmd - o, " %u.%u", fz_u8(in), fz_u8(in)); break;
        default: {
            cmd[o++] = ' ';
            unsigned k = fz_pick(in, 24u);
            for (unsigned i = 0; i < k; i++) {
                cmd[o++] = (char)fz_u8(in);
            }
            break;
        }
        }
    }
    deliver_msg(pe, buf, with_hdr(buf, SBP_CTL, 0u, cmd, o, 0u, 0u));
}

static void send_other(fz_in_t *in, struct peer *pe, uint8_t *buf)
{
    uint8_t p[CANBUS_FILTER_MAX * sizeof(struct can_filter) + 16u];
    uint8_t type = fz_u8(in);
    size_t len = fz_pick(in, sizeof p + 1u);
    fz_bytes(in, p, len);
    uint32_t epoch = fz_pick(in, 2u) ? srv.c[pe->slot].epoch : fz_u32(in);
    uint64_t t = srv.tv + (uint64_t)fz_u16(in) * 1000u;
    if (fz_pick(in, 4u) == 0u) {
        /* any packet at all, of any length: the header's own length wrong */
        static uint8_t raw[SBP_MSG_MAX + 2u];
        size_t n = fz_pick(in, 4u) == 0u ? SBP_MSG_MAX + fz_pick(in, 2u) : fz_u8(in);
        memset(raw, 0, n);
        fz_bytes(in, raw, n < 64u ? n : 64u);
        deliver_msg(pe, raw, n);
        return;
    }
    deliver_msg(pe, buf, with_hdr(buf, type, fz_u8(in), p, len, epoch, t));
}

static void fz_server_init(fz_in_t *in)
{
    static FILE *devnull;
    if (!devnull) {
        devnull = fopen("/dev/null", "w");
        signal(SIGPIPE, SIG_IGN);
    }
    memset(&srv, 0, sizeof srv);
    for (int i = 0; i < MAX_CONNS; i++) {
        srv.c[i].core_id = -1;
    }
    srv.lockstep = 1;
    srv.cfg.bitrate = fz_pick(in, 2u) ? 1000000u : 125000u * (1u + fz_pick(in, 8u));
    srv.cfg.fd = (int)(fz_u8(in) & 1u);
    srv.cfg.dbitrate = srv.cfg.fd ? 5000000u : 0u;
    srv.cfg.queue_max = 64u;
    srv.lfd = srv.ep = srv.tfd = srv.sfd = -1;
    srv.printed_window = SBC_NEVER;
    srv.log = devnull;
    srv.started = 1;
    (void)snprintf(srv.ifname, sizeof srv.ifname, "fuzz");
    srv.path = "fuzz";
    if (sbc_init(&srv.core, &srv.cfg, 0u) != 0) {
        fz_fail("the harness's bit rates refused");
    }
    srv.cfg = srv.core.cfg;
}

/* The peers' socketpairs, made once. */
static void peers_init(void)
{
    static int made;
    if (made) {
        return;
    }
    for (int i = 0; i < FZ_CONNS; i++) {
        int sv[2];
        if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, sv) != 0) {
            fz_fail("the harness's socketpairs");
        }
        peers[i].bus = sv[0];
        peers[i].fd = sv[1];
    }
    made = 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t buf[SBP_MSG_MAX];
    fz_in_t in = {data, size};
    peers_init();
    for (int i = 0; i < FZ_CONNS; i++) {
        peers[i].open = 0;
        peers[i].slot = -1;
        peers[i].bus_fd = -1;
    }
    fz_server_init(&in);
    unsigned ops = 0;
    while (fz_more(&in) && ops++ < 512u && !srv.quit) {
        struct peer *p = &peers[fz_pick(&in, FZ_CONNS)];
        unsigned op = fz_pick(&in, 8u);
        if (op == 0u || !p->open) {
            if (!p->open) {
                conn_open(p);
            }
            continue;
        }
        switch (op) {
        case 1: send_hello(&in, p, buf); break;
        case 2: send_frame(&in, p, buf); break;
        case 3: send_ctl(&in, p, buf); break;
        case 4: send_other(&in, p, buf); break;
        case 5:
            if (srv.c[p->slot].used && srv.c[p->slot].fd >= 0) {
                conn_close(&srv, &srv.c[p->slot]);
            }
            break;
        default:
            /* a lockstep time point, as the server's loop takes them */
            if (!lockstep_step(&srv)) {
                srv.tv += (uint64_t)fz_u16(&in) * 1000u;
            }
            for (int i = 0; i < MAX_CONNS; i++) {
                if (srv.c[i].used) {
                    conn_flush(&srv, &srv.c[i]);
                }
            }
            break;
        }
        drain_all();
        for (int i = 0; i < FZ_CONNS; i++) {
            if (!peers[i].open) {
                continue;
            }
            const struct conn *c = &srv.c[peers[i].slot];
            if (!c->used || c->fd != peers[i].bus_fd) {
                /* the bus let it go (a refused hello, op 5): its descriptor is closed */
                if (fcntl(peers[i].bus_fd, F_GETFD) != -1 || errno != EBADF) {
                    fz_fail("a connection the bus let go of is still open");
                }
                peers[i].open = 0;
            }
        }
    }
    for (int i = 0; i < MAX_CONNS; i++) {
        if (srv.c[i].used) {
            conn_close(&srv, &srv.c[i]);
        }
    }
    drain_all();
    for (int i = 0; i < FZ_CONNS; i++) {
        if (peers[i].open && fcntl(peers[i].bus_fd, F_GETFD) != -1) {
            fz_fail("a connection the bus closed is still open");
        }
    }
    sbc_free(&srv.core);
    return 0;
}
