/*
 * jaco2-bus -- the simulated CAN bus: a server on a Unix SOCK_SEQPACKET
 * socket that carries SocketCAN frames between its clients with the timing
 * of a real bus (simbus_core.h), a real-time or lockstep clock, fault
 * injection on command, load figures and a candump-format log.
 *
 *   jaco2-bus [options] PATH          serve the bus at PATH
 *   jaco2-bus ctl PATH COMMAND...     send one control command
 *
 * docs/simbus.md describes the design, the protocol and the commands.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <inttypes.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/timerfd.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "canbus.h"
#include "canlog.h"
#include "simbus_core.h"
#include "simbus_embed.h"
#include "simbus_proto.h"

#define MAX_CONNS (SBC_MAX_CLIENTS + 16)
#define SLOT_BYTES (sizeof(struct sbp_hdr) + sizeof(struct canfd_frame))
#define OUTQ_MAX_RT (1u << 16)
#define OUTQ_MAX_LS (1u << 20)
#define NS 1000000000ull
#define FLUSH_BATCH 64u /* messages per sendmmsg() */
#define SPIN_NS 50000ull /* lockstep: yield-spin this long before sleeping */

static const char *prg = "jaco2-bus";

struct slot {
    uint16_t len;
    uint8_t buf[SLOT_BYTES];
};

struct conn {
    int used;
    int fd;
    int hello;
    uint32_t role;
    int core_id;      /* slot in the core (node role), -1 otherwise */
    uint32_t lockstep;/* enum canbus_lockstep */
    int recv_own;
    int cut;
    int waiting;      /* lockstep: done until `until` */
    uint64_t until;
    uint32_t epoch;
    char name[SBC_NAME_MAX];
    struct slot *q;
    uint32_t q_head, q_len, q_cap;
    int want_out;
    int throttled;    /* not read while its transmit queue is full */
    int filtered;     /* receive filters set (else: everything) */
    uint32_t nfilters;
    struct can_filter filters[CANBUS_FILTER_MAX];
    int wake_filtered; /* lockstep WAKE_ON_RX: only frames passing wake[] wake it */
    uint32_t nwake;
    struct can_filter wake[CANBUS_FILTER_MAX];
    uint64_t rx, rx_overflow;
    int local;        /* an in-process client (simbus_embed.h): no socket */
    int told;         /* an SBP_ERRSTATE was sent: the last one in `said` */
    struct sbp_errstate said;
};

struct server {
    struct sbc core;
    struct sbc_cfg cfg;
    int lockstep;
    unsigned wait_clients;
    unsigned participants_seen;
    int started;
    uint64_t tv;        /* lockstep virtual time, ns */
    uint64_t mono0, real0;
    uint64_t wall_start;
    int lfd, ep, tfd, sfd;
    struct conn c[MAX_CONNS];
    FILE *log;
    char ifname[CANBUS_IFNAME_MAX];
    int print_load;
    uint64_t printed_window;
    int exit_idle;
    int had_node;
    uint64_t stop_at;
    int quit;
    const char *path;
    uint64_t seed;
    const struct jaco2_bus_hooks *hooks; /* in-process clients (simbus_embed.h) */
};

static uint64_t clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (uint64_t)ts.tv_sec * NS + (uint64_t)ts.tv_nsec;
}

/* Bus time of the core (mono ns in real time, virtual ns in lockstep). */
static uint64_t core_now(const struct server *s)
{
    return s->lockstep ? s->tv : clock_ns(CLOCK_MONOTONIC);
}

/* What clients and the log see: virtual ns, or CLOCK_REALTIME ns. */
static uint64_t shown_time(const struct server *s, uint64_t t)
{
    return s->lockstep ? t : s->real0 + (t - s->mono0);
}

/* ---- output to clients -------------------------------------------------- */

static void conn_epoll(struct server *s, struct conn *c)
{
    struct epoll_event ev = {.events = (c->throttled ? 0u : (uint32_t)EPOLLIN) |
                                       (c->want_out ? (uint32_t)EPOLLOUT : 0u)};
    ev.data.u32 = (uint32_t)(c - s->c);
    epoll_ctl(s->ep, EPOLL_CTL_MOD, c->fd, &ev);
}

static void conn_watch(struct server *s, struct conn *c, int out)
{
    if (c->want_out == out)
        return;
    c->want_out = out;
    conn_epoll(s, c);
}

/* Real time: a client whose transmit queue is full is not read until it
 * has room again, so its sends block like a blocking SocketCAN write. */
static int queue_full(const struct server *s, const struct conn *c)
{
    if (s->lockstep || c->core_id < 0)
        return 0;
    return s->core.clients[c->core_id].q_len >= s->core.cfg.queue_max;
}

static void conn_throttle(struct server *s, struct conn *c, int on)
{
    if (c->throttled == on)
        return;
    c->throttled = on;
    conn_epoll(s, c);
}

static int is_participant(const struct conn *c);

static void conn_flush(struct server *s, struct conn *c)
{
    if (c->local)
        return; /* its client takes the queue itself (local_recv) */
    if (s->lockstep && c->waiting && is_participant(c)) {
        /* a participant waiting for its wake-up reads nothing before it:
         * its messages go out with the wake-up, in one go, instead of
         * waking its process once per frame for nothing */
        conn_watch(s, c, 0);
        return;
    }
    /* up to FLUSH_BATCH messages a system call (a lockstep wake-up sends
     * the frames of a whole step at once) */
    struct mmsghdr mm[FLUSH_BATCH];
    struct iovec iov[FLUSH_BATCH];
    while (c->q_len) {
        unsigned n = 0;
        for (; n < FLUSH_BATCH && n < c->q_len; n++) {
            struct slot *sl = &c->q[(c->q_head + n) % c->q_cap];
            iov[n].iov_base = sl->buf;
            iov[n].iov_len = sl->len;
            memset(&mm[n], 0, sizeof(mm[n]));
            mm[n].msg_hdr.msg_iov = &iov[n];
            mm[n].msg_hdr.msg_iovlen = 1;
        }
        int r = sendmmsg(c->fd, mm, n, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK)
                break;
            c->q_len = 0; /* gone; the hang-up is handled by the poll loop */
            break;
        }
        c->q_head = (c->q_head + (uint32_t)r) % c->q_cap;
        c->q_len -= (uint32_t)r;
        if ((unsigned)r < n)
            break; /* the socket is full: the rest when it has room */
    }
    conn_watch(s, c, c->q_len != 0);
}

static void conn_queue(struct server *s, struct conn *c, const struct sbp_hdr *h,
                       const void *payload)
{
    uint32_t max = s->lockstep ? OUTQ_MAX_LS : OUTQ_MAX_RT;
    if (c->q_len >= max) {
        c->rx_overflow++;
        return;
    }
    if (c->q_len == c->q_cap) {
        uint32_t ncap = c->q_cap ? c->q_cap * 2u : 64u;
        struct slot *n = malloc(ncap * sizeof(*n));
        if (!n) {
            c->rx_overflow++;
            return;
        }
        for (uint32_t i = 0; i < c->q_len; i++)
            n[i] = c->q[(c->q_head + i) % c->q_cap];
        free(c->q);
        c->q = n;
        c->q_cap = ncap;
        c->q_head = 0;
    }
    struct slot *sl = &c->q[(c->q_head + c->q_len) % c->q_cap];
    memcpy(sl->buf, h, sizeof(*h));
    if (h->len)
        memcpy(sl->buf + sizeof(*h), payload, h->len);
    sl->len = (uint16_t)(sizeof(*h) + h->len);
    c->q_len++;
}

/* Text answers (ctl, errors) go out at once; a full socket loses them. */
static void send_text(struct conn *c, uint8_t type, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void send_text(struct conn *c, uint8_t type, const char *fmt, ...)
{
    uint8_t buf[SBP_MSG_MAX];
    struct sbp_hdr h;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf((char *)buf + sizeof(h), SBP_TEXT_MAX, fmt, ap);
    va_end(ap);
    if (n < 0)
        n = 0;
    if (n >= (int)SBP_TEXT_MAX)
        n = SBP_TEXT_MAX - 1;
    memset(&h, 0, sizeof(h));
    h.type = type;
    h.len = (uint16_t)n;
    memcpy(buf, &h, sizeof(h));
    (void)send(c->fd, buf, sizeof(h) + (size_t)n, MSG_DONTWAIT | MSG_NOSIGNAL);
}

static int is_participant(const struct conn *c)
{
    return c->used && c->hello && c->role == SBP_ROLE_NODE &&
           c->lockstep != CANBUS_LS_NONE;
}

static void wake(struct conn *c, struct sbp_hdr *h)
{
    c->epoch++;
    c->waiting = 0;
    h->epoch = c->epoch;
}

/* ---- the core's deliveries ---------------------------------------------- */

static void on_deliver(void *ctx, const struct sbc_delivery *d)
{
    struct server *s = ctx;
    uint64_t t = shown_time(s, d->t);
    if (s->log) {
        char line[CANLOG_LINE_MAX];
        canlog_line(line, sizeof(line), t, s->ifname, &d->fr.f, d->fr.fd);
        fputs(line, s->log);
    }
    size_t size = d->fr.fd ? CANFD_MTU : CAN_MTU;
    for (int i = 0; i < MAX_CONNS; i++) {
        struct conn *c = &s->c[i];
        if (!c->used || !c->hello || c->role != SBP_ROLE_NODE || c->cut)
            continue;
        if (sbc_client_err_state(&s->core, c->core_id, d->t) == SBC_BUS_OFF)
            continue; /* a controller in bus-off takes no part in the traffic */
        if (c->core_id == d->fr.client && !c->recv_own)
            continue;
        if (c->filtered && !canbus_filter_match(c->filters, c->nfilters, d->fr.f.can_id))
            continue;
        struct sbp_hdr h;
        memset(&h, 0, sizeof(h));
        h.type = SBP_FRAME;
        h.flags = d->fr.fd ? SBP_F_FD : 0;
        h.len = (uint16_t)size;
        h.time_ns = t;
        h.from = d->fr.client;
        h.epoch = c->epoch;
        if (s->lockstep && c->lockstep == CANBUS_LS_WAKE_ON_RX &&
            (!c->wake_filtered || canbus_filter_match(c->wake, c->nwake, d->fr.f.can_id)))
            wake(c, &h);
        c->rx++;
        conn_queue(s, c, &h, &d->fr.f);
    }
}

/* ---- controller states ------------------------------------------------------ */

static uint32_t moved(uint32_t a, uint32_t b) { return a > b ? a - b : b - a; }

/* Tells each node client its controller state (SBP_ERRSTATE) when it has
 * changed as simbus_proto.h says; queued after the deliveries up to `now`
 * and before a lockstep tick of `now`, so a node reads it in order. */
static void tell_err_states(struct server *s, uint64_t now)
{
    for (int i = 0; i < MAX_CONNS; i++) {
        struct conn *c = &s->c[i];
        if (!c->used || !c->hello || c->role != SBP_ROLE_NODE || c->core_id < 0)
            continue;
        const struct sbc_client *k = &s->core.clients[c->core_id];
        /* the common case, every step: counters as told, no bus-off to end
         * and no stuck bus to count, so the state is as told too */
        if (c->told && !k->bus_off && !s->core.faults.stuck && c->said.state != SBP_ERR_BUS_OFF &&
            k->tec == c->said.tec && k->rec == c->said.rec &&
            (uint32_t)k->bus_off_count == c->said.bus_off_count)
            continue;
        struct sbp_errstate e;
        memset(&e, 0, sizeof(e));
        e.state = (uint32_t)sbc_client_err_state(&s->core, c->core_id, now);
        e.tec = k->tec;
        e.rec = k->rec;
        e.bus_off_count = (uint32_t)k->bus_off_count;
        const struct sbp_errstate *o = &c->said;
        if (c->told && e.state == o->state && e.bus_off_count == o->bus_off_count &&
            moved(e.tec, o->tec) < SBP_ERRSTATE_STEP && moved(e.rec, o->rec) < SBP_ERRSTATE_STEP &&
            (e.tec != 0 || o->tec == 0) && (e.rec != 0 || o->rec == 0))
            continue;
        struct sbp_hdr h;
        memset(&h, 0, sizeof(h));
        h.type = SBP_ERRSTATE;
        h.len = sizeof(e);
        h.time_ns = shown_time(s, now);
        h.epoch = c->epoch;
        conn_queue(s, c, &h, &e);
        c->said = e;
        c->told = 1;
    }
}

/* ---- load figures -------------------------------------------------------- */

static double load_pct(const struct sbc_window *w)
{
    return (double)w->busy_ns * 100.0 / (double)NS;
}

static void print_load_lines(struct server *s, uint64_t now)
{
    if (!s->print_load)
        return;
    uint64_t w = (now - s->core.t0) / NS;
    if (w == 0 || (s->printed_window != SBC_NEVER && w - 1 <= s->printed_window))
        return;
    struct sbc_window l = sbc_load(&s->core, now);
    printf(" %s@%-7" PRIu32 " %6" PRIu64 " %8" PRIu64 " %7" PRIu64 " %6.2f%%  (second %" PRIu64 ")\n",
           s->ifname, s->cfg.bitrate, l.frames, l.bits, l.payload_bits, load_pct(&l), w - 1);
    fflush(stdout);
    s->printed_window = w - 1;
    if (s->log)
        fflush(s->log);
}

/* ---- control commands ----------------------------------------------------- */

static int parse_u64(const char *t, uint64_t *v)
{
    char *e;
    errno = 0;
    if (!t || !*t || *t == '-')
        return -1;
    unsigned long long x = strtoull(t, &e, 0);
    if (errno || *e)
        return -1;
    *v = x;
    return 0;
}

/* "12.5" -> 125000 ppm; 0..100 */
static int parse_pct(const char *t, uint32_t *ppm)
{
    char *e;
    errno = 0;
    if (!t || !*t)
        return -1;
    double x = strtod(t, &e);
    if (errno || *e || !(x >= 0.0) || x > 100.0)
        return -1;
    *ppm = (uint32_t)(x * 10000.0 + 0.5);
    return 0;
}

static int find_clients(struct server *s, const char *who, int *out, int max)
{
    int n = 0;
    uint64_t id;
    int by_id = who[0] == '#' && parse_u64(who + 1, &id) == 0;
    for (int i = 0; i < MAX_CONNS && n < max; i++) {
        struct conn *c = &s->c[i];
        if (!c->used || !c->hello || c->role != SBP_ROLE_NODE)
            continue;
        if (by_id ? (uint64_t)c->core_id == id : strcmp(c->name, who) == 0)
            out[n++] = i;
    }
    return n;
}

/* The control commands (jaco2-bus ctl): one function each, answered with
 * one SBP_REPLY text; argv[0] is the command's name. */
typedef void ctl_fn(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now);

static ctl_fn ctl_help;

static void ctl_load(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    struct sbc_window l = sbc_load(&s->core, now);
    send_text(cc, SBP_REPLY,
              "load %.2f%% frames %" PRIu64 " bits %" PRIu64 " payload_bits %" PRIu64
              " second %" PRId64 " bitrate %" PRIu32,
              load_pct(&l), l.frames, l.bits, l.payload_bits,
              l.index == SBC_NEVER ? (int64_t)-1 : (int64_t)l.index, s->cfg.bitrate);
}

static void ctl_stats(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    char buf[SBP_TEXT_MAX];
    const struct sbc_totals *t = &s->core.tot;
    double el = (double)(now - s->core.t0) / (double)NS;
    int o = snprintf(buf, sizeof(buf),
                     "frames %" PRIu64 " bits %" PRIu64 " payload_bits %" PRIu64
                     " busy_ns %" PRIu64 " elapsed_s %.6f mean_load %.2f%%\n"
                     "delivered %" PRIu64 " dropped %" PRIu64 " garbled %" PRIu64
                     " error_frames %" PRIu64 " bus_off %" PRIu64 " bus_off_discarded %" PRIu64
                     " cut_discarded %" PRIu64 " invalid %" PRIu64 " queue_full %" PRIu64,
                     t->frames, t->bits, t->payload_bits, t->busy_ns, el,
                     el > 0 ? (double)t->busy_ns * 100.0 / (double)(now - s->core.t0) : 0.0,
                     t->delivered, t->dropped, t->garbled, t->error_frames, t->bus_off,
                     t->bus_off_discarded, t->cut_discarded, t->invalid, t->queue_full);
    for (int i = 0; i < MAX_CONNS && o < (int)sizeof(buf) - 260; i++) {
        struct conn *c = &s->c[i];
        if (!c->used || !c->hello || c->role != SBP_ROLE_NODE)
            continue;
        enum sbc_err_state st = sbc_client_err_state(&s->core, c->core_id, now);
        const struct sbc_client *k = &s->core.clients[c->core_id];
        o += snprintf(buf + o, sizeof(buf) - (size_t)o,
                      "\nclient #%d %s tx %" PRIu64 " rx %" PRIu64 " lost_arbitration %" PRIu64
                      " rx_overflow %" PRIu64 " %s tec %u rec %u tx_errors %" PRIu64
                      " rx_errors %" PRIu64 " bus_off %" PRIu64 "%s",
                      c->core_id, c->name, k->tx, c->rx, k->lost_arbitration,
                      c->rx_overflow, sbc_err_state_name(st), (unsigned)k->tec,
                      (unsigned)k->rec, k->tx_errors, k->rx_errors, k->bus_off_count,
                      c->cut ? " CUT" : "");
    }
    send_text(cc, SBP_REPLY, "%s", buf);
}

static void ctl_clients(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    (void)now;
    char buf[SBP_TEXT_MAX];
    int o = 0;
    buf[0] = '\0';
    for (int i = 0; i < MAX_CONNS && o < (int)sizeof(buf) - 100; i++) {
        struct conn *c = &s->c[i];
        if (!c->used || !c->hello || c->role != SBP_ROLE_NODE)
            continue;
        o += snprintf(buf + o, sizeof(buf) - (size_t)o, "%s#%d %s%s%s", o ? "\n" : "",
                      c->core_id, c->name,
                      c->lockstep == CANBUS_LS_NONE ? "" :
                      c->waiting ? " waiting" : " running",
                      c->cut ? " cut" : "");
    }
    send_text(cc, SBP_REPLY, "%s", o ? buf : "no clients");
}

static void ctl_time(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    send_text(cc, SBP_REPLY, "time_ns %" PRIu64 " %s", shown_time(s, now),
              s->lockstep ? "lockstep" : "realtime");
}

/* drop, corrupt, garble */
static void ctl_rate(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)now;
    const char *c0 = argv[0];
    struct sbc_faults *f = &s->core.faults;
    uint32_t ppm;
    uint64_t seed = 0;
    if (argc < 2 || argc > 3 || parse_pct(argv[1], &ppm) != 0 ||
        (argc == 3 && parse_u64(argv[2], &seed) != 0)) {
        send_text(cc, SBP_REPLY, "error: usage: %s PERCENT [SEED] (PERCENT 0..100)", c0);
        return;
    }
    if (c0[0] == 'd')
        f->drop_ppm = ppm;
    else if (c0[0] == 'c')
        f->corrupt_ppm = ppm;
    else
        f->garble_ppm = ppm;
    if (argc == 3)
        sbc_set_seed(&s->core, seed);
    send_text(cc, SBP_REPLY, "ok %s %.4f%%", c0, (double)ppm / 10000.0);
}

/* The clients argv[1] names (NAME or #ID) into ids: their count, or 0 with
 * the error sent. */
static int named_clients(struct server *s, struct conn *cc, const char *who, int ids[MAX_CONNS])
{
    int n = find_clients(s, who, ids, MAX_CONNS);
    if (n == 0)
        send_text(cc, SBP_REPLY, "error: no client '%s' (see: clients)", who);
    return n;
}

static void ctl_txerr(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)now;
    int ids[MAX_CONNS];
    uint32_t ppm;
    if (argc != 3 || parse_pct(argv[2], &ppm) != 0) {
        send_text(cc, SBP_REPLY, "error: usage: txerr NAME|#ID PERCENT (PERCENT 0..100)");
        return;
    }
    int n = named_clients(s, cc, argv[1], ids);
    if (n == 0)
        return;
    for (int i = 0; i < n; i++)
        s->core.clients[s->c[ids[i]].core_id].tx_error_ppm = ppm;
    send_text(cc, SBP_REPLY, "ok txerr %d client%s %.4f%%", n, n == 1 ? "" : "s",
              (double)ppm / 10000.0);
}

/* A command of one argument, NAME|#ID: the clients it names into ids, or 0
 * with the usage or the error sent. */
static int one_named(struct server *s, struct conn *cc, int argc, char **argv,
                     int ids[MAX_CONNS])
{
    if (argc != 2) {
        send_text(cc, SBP_REPLY, "error: usage: %s NAME|#ID", argv[0]);
        return 0;
    }
    return named_clients(s, cc, argv[1], ids);
}

/* stuck, unstuck */
static void ctl_stuck(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    const char *c0 = argv[0];
    int ids[MAX_CONNS];
    if (one_named(s, cc, argc, argv, ids) == 0)
        return;
    int on = c0[0] == 's';
    sbc_stuck(&s->core, s->c[ids[0]].core_id, on, now);
    send_text(cc, SBP_REPLY, "ok %s %s%s", c0, s->c[ids[0]].name,
              on ? ": the bus reads dominant, no frame gets through" : "");
}

static void ctl_babble(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    int ids[MAX_CONNS];
    uint64_t hz = 0, id = 0x001;
    if ((argc != 3 && argc != 4) || parse_u64(argv[2], &hz) != 0 || hz > 100000u ||
        (argc == 4 && (parse_u64(argv[3], &id) != 0 || id > CAN_SFF_MASK))) {
        send_text(cc, SBP_REPLY, "error: usage: babble NAME|#ID HZ [CAN_ID] (HZ 0..100000, "
                                 "0 stops it; 100000 or more: back to back; CAN_ID 0..0x7FF, "
                                 "default 0x001)");
        return;
    }
    int n = named_clients(s, cc, argv[1], ids);
    if (n == 0)
        return;
    uint64_t period = hz == 0 ? SBC_NEVER : hz >= 100000u ? 0 : NS / hz;
    for (int i = 0; i < n; i++)
        sbc_babble(&s->core, s->c[ids[i]].core_id, period, (uint32_t)id, now);
    if (hz == 0)
        send_text(cc, SBP_REPLY, "ok babble %d client%s stopped", n, n == 1 ? "" : "s");
    else
        send_text(cc, SBP_REPLY, "ok babble %d client%s 0x%03" PRIX64 " at %" PRIu64 " Hz%s", n,
                  n == 1 ? "" : "s", id, hz, period == 0 ? " (back to back)" : "");
}

static void ctl_delay(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)now;
    uint64_t us;
    if (argc != 2 || parse_u64(argv[1], &us) != 0 || us > 10000000u) {
        send_text(cc, SBP_REPLY, "error: usage: delay MICROSECONDS (0..10000000)");
        return;
    }
    s->core.faults.delay_ns = us * 1000u;
    send_text(cc, SBP_REPLY, "ok delay %" PRIu64 " us", us);
}

/* cut, uncut */
static void ctl_cut(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)now;
    const char *c0 = argv[0];
    int ids[MAX_CONNS];
    int n = one_named(s, cc, argc, argv, ids);
    if (n == 0)
        return;
    int cut = c0[0] == 'c';
    for (int i = 0; i < n; i++) {
        s->c[ids[i]].cut = cut;
        sbc_client_cut(&s->core, s->c[ids[i]].core_id, cut);
    }
    send_text(cc, SBP_REPLY, "ok %s %d client%s", c0, n, n == 1 ? "" : "s");
}

static void ctl_seed(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)now;
    uint64_t seed;
    if (argc != 2 || parse_u64(argv[1], &seed) != 0) {
        send_text(cc, SBP_REPLY, "error: usage: seed N");
        return;
    }
    sbc_set_seed(&s->core, seed);
    send_text(cc, SBP_REPLY, "ok seed %" PRIu64, seed);
}

static void ctl_clear(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    struct sbc_faults *f = &s->core.faults;
    f->drop_ppm = 0;
    f->corrupt_ppm = 0;
    f->garble_ppm = 0;
    f->delay_ns = 0;
    for (int i = 0; i < SBC_MAX_CLIENTS; i++) {
        s->core.clients[i].tx_error_ppm = 0;
        sbc_babble(&s->core, i, SBC_NEVER, 0, now);
    }
    sbc_stuck(&s->core, s->core.faults.stuck_client, 0, now);
    for (int i = 0; i < MAX_CONNS; i++)
        if (s->c[i].used && s->c[i].cut) {
            s->c[i].cut = 0;
            sbc_client_cut(&s->core, s->c[i].core_id, 0);
        }
    send_text(cc, SBP_REPLY, "ok clear");
}

static void ctl_quit(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)argc;
    (void)argv;
    (void)now;
    send_text(cc, SBP_REPLY, "ok quit");
    s->quit = 1;
}

static const struct ctl_cmd {
    const char *name, *args, *what;
    ctl_fn *fn;
} ctl_cmds[] = {
    {"help", "", "this list", ctl_help},
    {"load", "", "load of the last complete second", ctl_load},
    {"stats", "", "totals and per-client counters", ctl_stats},
    {"clients", "", "connected clients", ctl_clients},
    {"time", "", "bus time", ctl_time},
    {"drop", "PCT [SEED]", "lose PCT % of frames", ctl_rate},
    {"corrupt", "PCT [SEED]", "a bit error in PCT % of frames: error frame, sent again", ctl_rate},
    {"garble", "PCT [SEED]", "flip one bit in PCT % of frames, the CRC missing it", ctl_rate},
    {"txerr", "NAME|#ID PCT", "a bit error in PCT % of that client's frames", ctl_txerr},
    {"stuck", "NAME|#ID", "its transceiver stuck dominant: no frame gets through", ctl_stuck},
    {"unstuck", "NAME|#ID", "release it", ctl_stuck},
    {"babble", "NAME|#ID HZ [ID]", "it floods the bus with ID (0x001) at HZ (0: stop)", ctl_babble},
    {"delay", "US", "deliver every frame US microseconds late", ctl_delay},
    {"cut", "NAME|#ID", "cut a client off the bus", ctl_cut},
    {"uncut", "NAME|#ID", "reconnect it", ctl_cut},
    {"seed", "N", "reseed the fault generator", ctl_seed},
    {"clear", "", "no faults", ctl_clear},
    {"quit", "", "stop the bus", ctl_quit},
};

static void ctl_help(struct server *s, struct conn *cc, int argc, char **argv, uint64_t now)
{
    (void)s;
    (void)argc;
    (void)argv;
    (void)now;
    char buf[SBP_TEXT_MAX];
    int o = snprintf(buf, sizeof(buf), "commands:");
    for (size_t i = 0; i < sizeof(ctl_cmds) / sizeof(ctl_cmds[0]) && o < (int)sizeof(buf); i++) {
        char head[40];
        snprintf(head, sizeof(head), "%s %s", ctl_cmds[i].name, ctl_cmds[i].args);
        o += snprintf(buf + o, sizeof(buf) - (size_t)o, "\n  %-20s %s", head, ctl_cmds[i].what);
    }
    send_text(cc, SBP_REPLY, "%s", buf);
}

static void ctl_command(struct server *s, struct conn *cc, char *cmd)
{
    char *argv[8];
    int argc = 0;
    for (char *tok = strtok(cmd, " \t\n"); tok && argc < 8; tok = strtok(NULL, " \t\n"))
        argv[argc++] = tok;
    if (argc == 0) {
        send_text(cc, SBP_REPLY, "error: empty command (try: help)");
        return;
    }
    for (size_t i = 0; i < sizeof(ctl_cmds) / sizeof(ctl_cmds[0]); i++)
        if (!strcmp(argv[0], ctl_cmds[i].name)) {
            ctl_cmds[i].fn(s, cc, argc, argv, core_now(s));
            return;
        }
    send_text(cc, SBP_REPLY, "error: unknown command '%s' (try: help)", argv[0]);
}

/* ---- connections ------------------------------------------------------------ */

static void conn_close(struct server *s, struct conn *c)
{
    if (c->core_id >= 0)
        sbc_client_remove(&s->core, c->core_id);
    epoll_ctl(s->ep, EPOLL_CTL_DEL, c->fd, NULL);
    close(c->fd);
    free(c->q);
    memset(c, 0, sizeof(*c));
    c->core_id = -1;
    if (s->exit_idle && s->had_node) {
        for (int i = 0; i < MAX_CONNS; i++)
            if (s->c[i].used && s->c[i].role == SBP_ROLE_NODE)
                return;
        s->quit = 1;
    }
}

static void accept_all(struct server *s)
{
    for (;;) {
        int fd = accept4(s->lfd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0)
            return;
        int slot = -1;
        for (int i = 0; i < MAX_CONNS; i++)
            if (!s->c[i].used) {
                slot = i;
                break;
            }
        if (slot < 0) {
            struct conn tmp = {.fd = fd};
            send_text(&tmp, SBP_ERROR, "bus full (%d connections)", MAX_CONNS);
            close(fd);
            continue;
        }
        struct conn *c = &s->c[slot];
        memset(c, 0, sizeof(*c));
        c->used = 1;
        c->fd = fd;
        c->core_id = -1;
        struct epoll_event ev = {.events = EPOLLIN};
        ev.data.u32 = (uint32_t)slot;
        epoll_ctl(s->ep, EPOLL_CTL_ADD, fd, &ev);
    }
}

static void handle_hello(struct server *s, struct conn *c, const uint8_t *p, size_t len)
{
    struct sbp_hello h;
    if (len < sizeof(h)) {
        send_text(c, SBP_ERROR, "hello of %zu bytes, expected %zu", len, sizeof(h));
        conn_close(s, c);
        return;
    }
    memcpy(&h, p, sizeof(h));
    h.name[sizeof(h.name) - 1] = '\0';
    if (h.version != SBP_VERSION) {
        send_text(c, SBP_ERROR, "protocol version %u, this bus speaks %u", h.version, SBP_VERSION);
        conn_close(s, c);
        return;
    }
    if (h.role != SBP_ROLE_NODE && h.role != SBP_ROLE_CTL) {
        send_text(c, SBP_ERROR, "unknown role %u", h.role);
        conn_close(s, c);
        return;
    }
    if (h.role == SBP_ROLE_CTL) {
        /* control (quit, cut, drop, corrupt ...) only from the bus's own user */
        struct ucred cr;
        socklen_t crl = sizeof(cr);
        if (getsockopt(c->fd, SOL_SOCKET, SO_PEERCRED, &cr, &crl) != 0 ||
            (cr.uid != geteuid() && cr.uid != 0)) {
            send_text(c, SBP_ERROR, "control refused: uid %ld is not the bus's user (uid %ld)",
                      crl == sizeof(cr) ? (long)cr.uid : -1L, (long)geteuid());
            conn_close(s, c);
            return;
        }
    }
    c->role = h.role;
    c->lockstep = h.role == SBP_ROLE_NODE && h.lockstep <= CANBUS_LS_WAKE_AT_T ? h.lockstep : 0;
    if (!s->lockstep)
        c->lockstep = CANBUS_LS_NONE;
    c->recv_own = h.recv_own != 0;
    memcpy(c->name, h.name, sizeof(c->name));
    if (h.role == SBP_ROLE_NODE) {
        c->core_id = sbc_client_add(&s->core, c->name);
        if (c->core_id < 0) {
            send_text(c, SBP_ERROR, "bus full (%d clients)", SBC_MAX_CLIENTS);
            conn_close(s, c);
            return;
        }
        s->had_node = 1;
        if (c->lockstep != CANBUS_LS_NONE)
            s->participants_seen++;
    }
    c->hello = 1;
    struct sbp_welcome w;
    memset(&w, 0, sizeof(w));
    w.version = SBP_VERSION;
    w.client_id = c->core_id < 0 ? 0u : (uint32_t)c->core_id;
    w.lockstep = (uint32_t)s->lockstep;
    w.fd = (uint32_t)s->cfg.fd;
    w.bitrate = s->cfg.bitrate;
    w.dbitrate = s->cfg.dbitrate;
    w.time_ns = shown_time(s, core_now(s));
    struct sbp_hdr hd;
    memset(&hd, 0, sizeof(hd));
    hd.type = SBP_WELCOME;
    hd.len = sizeof(w);
    hd.time_ns = w.time_ns;
    conn_queue(s, c, &hd, &w);
    conn_flush(s, c);
}

/* SBP_FILTER, SBP_WAKE_FILTER: n x struct can_filter into f, *n, *set. */
static void take_filters(struct conn *c, const uint8_t *p, size_t len, const char *what,
                         struct can_filter *f, uint32_t *n, int *set)
{
    if (c->role != SBP_ROLE_NODE || len % sizeof(struct can_filter) != 0 ||
        len / sizeof(struct can_filter) > CANBUS_FILTER_MAX) {
        send_text(c, SBP_ERROR, "%s message of %zu bytes: up to %d struct can_filter", what, len,
                  CANBUS_FILTER_MAX);
        return;
    }
    *n = (uint32_t)(len / sizeof(struct can_filter));
    memcpy(f, p, len);
    *set = 1;
}

static void handle_msg(struct server *s, struct conn *c, const uint8_t *buf, size_t n,
                       uint64_t now)
{
    struct sbp_hdr h;
    memcpy(&h, buf, sizeof(h));
    const uint8_t *p = buf + sizeof(h);
    size_t len = n - sizeof(h);
    if (h.len != len) {
        send_text(c, SBP_ERROR, "message length %u in a %zu-byte packet", h.len, n);
        return;
    }
    if (!c->hello) {
        if (h.type != SBP_HELLO) {
            send_text(c, SBP_ERROR, "the first message must be a hello");
            conn_close(s, c);
            return;
        }
        handle_hello(s, c, p, len);
        return;
    }
    switch (h.type) {
    case SBP_FRAME: {
        int fd = (h.flags & SBP_F_FD) != 0;
        struct canfd_frame f;
        size_t size = fd ? CANFD_MTU : CAN_MTU;
        if (c->role != SBP_ROLE_NODE || len != size) {
            send_text(c, SBP_ERROR, "frame message of %zu bytes, expected %zu", len, size);
            return;
        }
        memset(&f, 0, sizeof(f));
        memcpy(&f, p, size);
        char why[160];
        if (canbus_check_frame(&f, size, s->cfg.fd, why, sizeof(why)) != 0) {
            s->core.tot.invalid++;
            send_text(c, SBP_ERROR, "frame refused: %s", why);
            return;
        }
        int r = sbc_submit(&s->core, c->core_id, &f, fd, now);
        if (r == -ENOBUFS)
            send_text(c, SBP_ERROR, "transmit queue full (%u frames)", s->core.cfg.queue_max);
        else if (r < 0)
            send_text(c, SBP_ERROR, "frame refused: %s", strerror(-r));
        break;
    }
    case SBP_DONE:
        if (is_participant(c) && h.epoch == c->epoch) {
            c->waiting = 1;
            c->until = h.time_ns;
        }
        break;
    case SBP_FILTER:
        take_filters(c, p, len, "filter", c->filters, &c->nfilters, &c->filtered);
        break;
    case SBP_WAKE_FILTER:
        take_filters(c, p, len, "wake filter", c->wake, &c->nwake, &c->wake_filtered);
        break;
    case SBP_CTL: {
        if (c->role != SBP_ROLE_CTL) {
            /* a node's connection carries frames, never control */
            send_text(c, SBP_ERROR, "control command refused: this connection is a node's; "
                                    "control comes from a control client (jaco2-bus ctl PATH COMMAND)");
            return;
        }
        char cmd[SBP_TEXT_MAX + 1];
        memcpy(cmd, p, len);
        cmd[len] = '\0';
        ctl_command(s, c, cmd);
        break;
    }
    default:
        send_text(c, SBP_ERROR, "unknown message type %u", h.type);
        break;
    }
}

#define READ_BATCH 16

/* Lockstep: conn_read() with recvmmsg(), READ_BATCH messages a call, and
 * no call that finds nothing when a batch came short (epoll is
 * level-triggered: what comes later is reported again). A participant's
 * turn is a frame or two and its DONE: one system call instead of three.
 * (No throttle: lockstep never holds a client back.) */
static void conn_read_batch(struct server *s, struct conn *c, uint64_t now)
{
    static uint8_t buf[READ_BATCH][SBP_MSG_MAX + 1];
    struct mmsghdr mm[READ_BATCH];
    struct iovec iov[READ_BATCH];
    for (int k = 0; k < 256 / READ_BATCH && c->used; k++) {
        memset(mm, 0, sizeof(mm));
        for (int i = 0; i < READ_BATCH; i++) {
            iov[i].iov_base = buf[i];
            iov[i].iov_len = sizeof(buf[i]);
            mm[i].msg_hdr.msg_iov = &iov[i];
            mm[i].msg_hdr.msg_iovlen = 1;
        }
        int n = recvmmsg(c->fd, mm, READ_BATCH, MSG_DONTWAIT, NULL);
        if (n < 0 && (errno == EINTR || errno == ECONNRESET))
            continue; /* as in conn_read() */
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return;
        if (n <= 0) {
            conn_close(s, c);
            return;
        }
        for (int i = 0; i < n && c->used; i++) {
            size_t len = mm[i].msg_len;
            if (len == 0) { /* end of the connection */
                conn_close(s, c);
                return;
            }
            if (len < sizeof(struct sbp_hdr) || len > SBP_MSG_MAX) {
                send_text(c, SBP_ERROR, "malformed message of %zu bytes", len);
                continue;
            }
            handle_msg(s, c, buf[i], len, now);
        }
        if (n < READ_BATCH)
            return;
    }
}

static void conn_read(struct server *s, struct conn *c, uint64_t now)
{
    if (s->lockstep) {
        conn_read_batch(s, c, now);
        return;
    }
    uint8_t buf[SBP_MSG_MAX + 1];
    for (int k = 0; k < 256 && c->used; k++) {
        if (queue_full(s, c)) {
            conn_throttle(s, c, 1);
            return;
        }
        ssize_t n = recv(c->fd, buf, sizeof(buf), MSG_DONTWAIT);
        /* A client that closed with deliveries unread in its socket resets
         * the connection; the messages it sent before are still queued here:
         * the error is reported once, read on (EOF follows them). */
        if (n < 0 && (errno == EINTR || errno == ECONNRESET))
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return;
        if (n <= 0) {
            conn_close(s, c);
            return;
        }
        if ((size_t)n < sizeof(struct sbp_hdr) || (size_t)n > SBP_MSG_MAX) {
            send_text(c, SBP_ERROR, "malformed message of %zd bytes", n);
            continue;
        }
        handle_msg(s, c, buf, (size_t)n, now);
    }
}

/* ---- lockstep ------------------------------------------------------------------ */

static int all_waiting(const struct server *s)
{
    if (!s->started)
        return 0;
    for (int i = 0; i < MAX_CONNS; i++)
        if (is_participant(&s->c[i]) && !s->c[i].waiting)
            return 0;
    return 1;
}

/* Everyone is waiting and there is a time to advance to. */
static int can_advance(const struct server *s)
{
    if (!all_waiting(s))
        return 0;
    if (sbc_next_event(&s->core) != SBC_NEVER)
        return 1;
    for (int i = 0; i < MAX_CONNS; i++)
        if (is_participant(&s->c[i]))
            return 1;
    return 0;
}

/* One lockstep time point; 0 when there is nothing to advance to. */
static int lockstep_step(struct server *s)
{
    sbc_run(&s->core, s->tv, 1, on_deliver, s);
    tell_err_states(s, s->tv);
    uint64_t next = sbc_next_event(&s->core);
    uint64_t rec = sbc_next_recovery(&s->core);
    if (rec < next)
        next = rec;
    for (int i = 0; i < MAX_CONNS; i++)
        if (is_participant(&s->c[i]) && s->c[i].until < next)
            next = s->c[i].until;
    if (next == SBC_NEVER)
        return 0;
    if (next < s->tv)
        next = s->tv;
    if (s->stop_at && next >= s->stop_at) {
        s->tv = s->stop_at;
        print_load_lines(s, s->tv);
        s->quit = 1;
        return 0;
    }
    s->tv = next;
    sbc_run(&s->core, s->tv, 0, on_deliver, s);
    tell_err_states(s, s->tv);
    for (int i = 0; i < MAX_CONNS; i++) {
        struct conn *c = &s->c[i];
        if (is_participant(c) && c->waiting && c->until <= s->tv) {
            struct sbp_hdr h;
            memset(&h, 0, sizeof(h));
            h.type = SBP_TICK;
            h.time_ns = s->tv;
            wake(c, &h);
            conn_queue(s, c, &h, NULL);
        }
    }
    print_load_lines(s, s->tv);
    return 1;
}

/* ---- setup ----------------------------------------------------------------------- */

static int listen_at(const char *path)
{
    struct sockaddr_un a;
    if (strlen(path) >= sizeof(a.sun_path)) {
        fprintf(stderr, "%s: %s: socket path too long (at most %zu bytes)\n", prg, path,
                sizeof(a.sun_path) - 1);
        return -1;
    }
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    strcpy(a.sun_path, path);
    struct stat st;
    if (lstat(path, &st) == 0) {
        if (!S_ISSOCK(st.st_mode)) {
            fprintf(stderr, "%s: %s exists and is not a socket\n", prg, path);
            return -1;
        }
        int t = socket(AF_UNIX, SOCK_SEQPACKET, 0);
        if (t >= 0 && connect(t, (struct sockaddr *)&a, sizeof(a)) == 0) {
            fprintf(stderr, "%s: %s: a bus is already running there\n", prg, path);
            close(t);
            return -1;
        }
        if (t >= 0)
            close(t);
        unlink(path); /* stale socket of a bus that is gone */
    }
    int s = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (s < 0) {
        perror("socket");
        return -1;
    }
    if (bind(s, (struct sockaddr *)&a, sizeof(a)) < 0) {
        fprintf(stderr, "%s: bind %s: %s\n", prg, path, strerror(errno));
        close(s);
        return -1;
    }
    if (listen(s, 64) < 0) {
        perror("listen");
        close(s);
        return -1;
    }
    return s;
}

static void usage(void)
{
    fprintf(stderr,
            "%s - the simulated CAN bus of the JACO2 project.\n\n"
            "Usage: %s [options] PATH\n"
            "       %s ctl PATH COMMAND [ARGS...]\n\n"
            "Serves a CAN bus on the Unix socket PATH; clients open it as sim:PATH.\n\n"
            "Options:\n"
            "  -b, --bitrate <bps>     nominal bitrate in bit/s (default 1000000)\n"
            "  -D, --dbitrate <bps>    CAN FD with this data bitrate (default: classic only)\n"
            "  -F, --fd                CAN FD without a faster data phase (dbitrate = bitrate)\n"
            "  -l, --lockstep          lockstep clock: virtual time advances when every\n"
            "                          participant is done (default: real time)\n"
            "  -n, --clients <count>   lockstep: hold time at 0 until <count> participants joined\n"
            "  -u, --until <seconds>   lockstep: stop when virtual time reaches <seconds>\n"
            "  -L, --log <file>        candump-format log of every delivered frame\n"
            "  -i, --ifname <name>     interface name written in the log (default sim0)\n"
            "  -S, --load              print the load of every second (canbusload style)\n"
            "  -s, --seed <seed>       seed of the fault generator (default 1)\n"
            "  -d, --drop <percent>    drop this share of frames from the start\n"
            "  -c, --corrupt <percent> bit errors in this share of frames from the start\n"
            "                          (error frame, retransmission; ctl help: garble)\n"
            "  -x, --exit-idle         exit when the last client has left\n"
            "  -h, --help              this text\n\n"
            "Control commands (%s ctl PATH help): load, stats, clients, time,\n"
            "drop, corrupt, garble, txerr, stuck, unstuck, babble, delay, cut, uncut, seed, clear,\n"
            "quit.\n\n"
            "Examples:\n\n"
            "  %s /tmp/jaco2.bus &\n"
            "  %s --lockstep --clients 10 --log run.log --until 5 /tmp/jaco2.bus\n"
            "  %s -D 5000000 -S /tmp/jaco2.bus\n"
            "  %s ctl /tmp/jaco2.bus drop 5 42\n"
            "  jaco2-bus-bridge sim:/tmp/jaco2.bus socketcan:vcan0 & candump vcan0\n",
            prg, prg, prg, prg, prg, prg, prg, prg);
}

static int ctl_main(int argc, char **argv)
{
    if (argc < 2) {
        usage();
        return 1;
    }
    char cmd[SBP_TEXT_MAX];
    size_t o = 0;
    for (int i = 1; i < argc; i++) {
        int r = snprintf(cmd + o, sizeof(cmd) - o, "%s%s", i > 1 ? " " : "", argv[i]);
        if (r < 0 || (size_t)r >= sizeof(cmd) - o) {
            fprintf(stderr, "%s ctl: command too long\n", prg);
            return 1;
        }
        o += (size_t)r;
    }
    char reply[SBP_TEXT_MAX];
    int r = canbus_ctl(argv[0], cmd, reply, sizeof(reply));
    if (r < 0) {
        fprintf(stderr, "%s ctl: %s\n", prg, reply);
        return 1;
    }
    if (r > 0) {
        fprintf(stderr, "%s ctl: %s\n", prg, reply);
        return 1;
    }
    printf("%s\n", reply);
    return 0;
}

static int parse_u32_opt(const char *name, const char *t, uint32_t *v)
{
    uint64_t x;
    if (parse_u64(t, &x) != 0 || x > UINT32_MAX) {
        fprintf(stderr, "%s: bad %s '%s'\n", prg, name, t);
        return -1;
    }
    *v = (uint32_t)x;
    return 0;
}

/* Options that do not live in the server: the fault rates and the log. */
struct bus_opts {
    uint32_t drop, corr;
    const char *logpath;
    double until_s;
};

/* -b and -D: a rate of 0 would be taken for the default: refused, as is one
 * past the bus's range. */
static int parse_rate(struct server *s, int opt, const char *arg)
{
    uint32_t hi = opt == 'b' ? SBC_BITRATE_MAX : SBC_DBITRATE_MAX;
    uint64_t x;
    if (parse_u64(arg, &x) != 0 || x == 0 || x > hi) {
        fprintf(stderr, "%s: --%s '%s': expected 1..%" PRIu32 " bit/s\n", prg,
                opt == 'b' ? "bitrate" : "dbitrate", arg, hi);
        return -1;
    }
    if (opt == 'b') {
        s->cfg.bitrate = (uint32_t)x;
    } else {
        s->cfg.dbitrate = (uint32_t)x;
        s->cfg.fd = 1;
    }
    return 0;
}

/* One option into s or o: 0, or the exit status (1 on bad input, 0 after
 * --help) with 'done' set. */
static int parse_one(struct server *s, struct bus_opts *o, int opt, const char *arg, int *done)
{
    *done = 1;
    switch (opt) {
    case 'b':
    case 'D':
        if (parse_rate(s, opt, arg) != 0)
            return 1;
        break;
    case 'F':
        s->cfg.fd = 1;
        break;
    case 'l':
        s->lockstep = 1;
        break;
    case 'n': {
        uint32_t n;
        if (parse_u32_opt("client count", arg, &n) != 0 || n > SBC_MAX_CLIENTS) {
            fprintf(stderr, "%s: -n: at most %d clients\n", prg, SBC_MAX_CLIENTS);
            return 1;
        }
        s->wait_clients = n;
        break;
    }
    case 'u': {
        char *e;
        o->until_s = strtod(arg, &e);
        if (*e || !(o->until_s > 0.0) || o->until_s > 1e6) {
            fprintf(stderr, "%s: bad stop time '%s' (seconds > 0)\n", prg, arg);
            return 1;
        }
        break;
    }
    case 'L':
        o->logpath = arg;
        break;
    case 'i':
        if (strlen(arg) == 0 || strlen(arg) >= CANBUS_IFNAME_MAX || strchr(arg, ' ')) {
            fprintf(stderr, "%s: bad interface name '%s'\n", prg, arg);
            return 1;
        }
        strcpy(s->ifname, arg);
        break;
    case 'S':
        s->print_load = 1;
        break;
    case 's':
        if (parse_u64(arg, &s->seed) != 0) {
            fprintf(stderr, "%s: bad seed '%s'\n", prg, arg);
            return 1;
        }
        break;
    case 'd':
    case 'c':
        if (parse_pct(arg, opt == 'd' ? &o->drop : &o->corr) != 0) {
            fprintf(stderr, "%s: bad percentage '%s' (0..100)\n", prg, arg);
            return 1;
        }
        break;
    case 'x':
        s->exit_idle = 1;
        break;
    case 'h':
        usage();
        return 0;
    default:
        usage();
        return 1;
    }
    *done = 0;
    return 0;
}

/* The command line into s and o: -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, struct server *s, struct bus_opts *o)
{
    static const struct option longopts[] = {
        {"bitrate", required_argument, NULL, 'b'}, {"dbitrate", required_argument, NULL, 'D'},
        {"fd", no_argument, NULL, 'F'},            {"lockstep", no_argument, NULL, 'l'},
        {"clients", required_argument, NULL, 'n'}, {"until", required_argument, NULL, 'u'},
        {"log", required_argument, NULL, 'L'},     {"ifname", required_argument, NULL, 'i'},
        {"load", no_argument, NULL, 'S'},          {"seed", required_argument, NULL, 's'},
        {"drop", required_argument, NULL, 'd'},    {"corrupt", required_argument, NULL, 'c'},
        {"exit-idle", no_argument, NULL, 'x'},     {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int opt;
    while ((opt = getopt_long(argc, argv, "b:D:Fln:u:L:i:Ss:d:c:xh", longopts, NULL)) != -1) {
        int done;
        int rc = parse_one(s, o, opt, optarg, &done);
        if (done)
            return rc;
    }
    if (optind != argc - 1) {
        usage();
        return 1;
    }
    s->path = argv[optind];
    if ((s->wait_clients || o->until_s > 0.0) && !s->lockstep) {
        fprintf(stderr, "%s: -n and -u need the lockstep clock (-l)\n", prg);
        return 1;
    }
    s->stop_at = (uint64_t)(o->until_s * 1e9 + 0.5);
    return -1;
}

/* The bus core, the log, the listening socket, signals, the timer and epoll:
 * 0, or -1 with the problem printed. */
static int setup(struct server *s, const struct bus_opts *o)
{
    s->mono0 = clock_ns(CLOCK_MONOTONIC);
    s->real0 = clock_ns(CLOCK_REALTIME);
    s->wall_start = s->mono0;
    /* lockstep cannot hold a client back (it would never say DONE) */
    s->cfg.queue_max = s->lockstep ? (1u << 20) : 4096u;
    if (sbc_init(&s->core, &s->cfg, s->lockstep ? 0 : s->mono0) != 0) {
        fprintf(stderr, "%s: bad bitrates: nominal %" PRIu32 " (1..1000000), data %" PRIu32
                        " (nominal..15000000)\n", prg, s->cfg.bitrate, s->cfg.dbitrate);
        return -1;
    }
    s->cfg = s->core.cfg;
    sbc_set_seed(&s->core, s->seed);
    s->core.faults.drop_ppm = o->drop;
    s->core.faults.corrupt_ppm = o->corr;
    s->started = s->participants_seen >= s->wait_clients;

    if (o->logpath) {
        s->log = fopen(o->logpath, "w");
        if (!s->log) {
            fprintf(stderr, "%s: %s: %s\n", prg, o->logpath, strerror(errno));
            return -1;
        }
    }
    s->lfd = listen_at(s->path);
    if (s->lfd < 0)
        return -1;

    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGHUP);
    sigprocmask(SIG_BLOCK, &mask, NULL);
    signal(SIGPIPE, SIG_IGN);
    s->sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
    s->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
    s->ep = epoll_create1(EPOLL_CLOEXEC);
    if (s->sfd < 0 || s->tfd < 0 || s->ep < 0) {
        perror("signalfd/timerfd/epoll");
        return -1;
    }
    struct epoll_event ev = {.events = EPOLLIN};
    ev.data.u32 = MAX_CONNS;
    epoll_ctl(s->ep, EPOLL_CTL_ADD, s->lfd, &ev);
    ev.data.u32 = MAX_CONNS + 1;
    epoll_ctl(s->ep, EPOLL_CTL_ADD, s->sfd, &ev);
    ev.data.u32 = MAX_CONNS + 2;
    epoll_ctl(s->ep, EPOLL_CTL_ADD, s->tfd, &ev);
    return 0;
}

/* Waits for the next events (lockstep: a short yield-spin first) and
 * handles them: new clients, signals, the timer, client sockets. -1 when
 * epoll failed. */
static int handle_events(struct server *s)
{
    int timeout = -1;
    if (s->lockstep && can_advance(s))
        timeout = 0;
    struct epoll_event evs[64];
    int n = 0;
    if (s->lockstep && timeout < 0) {
        /* lockstep hands the turn back and forth: a short yield-spin
         * before sleeping saves the wake-up latency of an idle CPU,
         * which otherwise dominates a step (docs/simbus.md) */
        uint64_t until = clock_ns(CLOCK_MONOTONIC) + SPIN_NS;
        while ((n = epoll_wait(s->ep, evs, 64, 0)) == 0 && clock_ns(CLOCK_MONOTONIC) < until)
            sched_yield();
    }
    if (n == 0)
        n = epoll_wait(s->ep, evs, 64, timeout);
    if (n < 0 && errno != EINTR) {
        perror("epoll_wait");
        return -1;
    }
    uint64_t now = core_now(s);
    for (int i = 0; i < n; i++) {
        uint32_t k = evs[i].data.u32;
        if (k == MAX_CONNS) {
            accept_all(s);
        } else if (k == MAX_CONNS + 1) {
            struct signalfd_siginfo si;
            while (read(s->sfd, &si, sizeof(si)) == (ssize_t)sizeof(si))
                s->quit = 1;
        } else if (k == MAX_CONNS + 2) {
            uint64_t x;
            while (read(s->tfd, &x, sizeof(x)) == (ssize_t)sizeof(x))
                ;
        } else if (k < MAX_CONNS && s->c[k].used) {
            struct conn *c = &s->c[k];
            if (evs[i].events & EPOLLOUT)
                conn_flush(s, c);
            if (evs[i].events & (EPOLLIN | EPOLLHUP | EPOLLERR))
                conn_read(s, c, now);
        }
    }
    return 0;
}

/* Real time: runs the bus up to now, lets throttled clients go on, prints
 * the load, and sets the timer to the bus's next event. */
static void realtime_step(struct server *s)
{
    uint64_t now = core_now(s);
    sbc_run(&s->core, now, 1, on_deliver, s);
    tell_err_states(s, now);
    for (int i = 0; i < MAX_CONNS; i++)
        if (s->c[i].used && s->c[i].throttled && !queue_full(s, &s->c[i]))
            conn_throttle(s, &s->c[i], 0);
    print_load_lines(s, now);
    uint64_t next = sbc_next_event(&s->core);
    uint64_t rec = sbc_next_recovery(&s->core);
    if (rec < next)
        next = rec;
    if (s->print_load) {
        uint64_t w = (now - s->core.t0) / NS + 1;
        uint64_t tb = s->core.t0 + w * NS;
        if (tb < next)
            next = tb;
    }
    struct itimerspec its;
    memset(&its, 0, sizeof(its));
    if (next != SBC_NEVER) {
        if (next <= now)
            next = now + 1;
        its.it_value.tv_sec = (time_t)(next / NS);
        its.it_value.tv_nsec = (long)(next % NS);
    }
    timerfd_settime(s->tfd, TFD_TIMER_ABSTIME, &its, NULL);
}

static void serve(struct server *s)
{
    while (!s->quit) {
        if (handle_events(s) != 0)
            break;
        if (s->lockstep) {
            if (!s->started && s->participants_seen >= s->wait_clients)
                s->started = 1;
            for (int k = 0; k < 4096 && !s->quit && all_waiting(s); k++) {
                if (!lockstep_step(s))
                    break;
                if (s->hooks)
                    s->hooks->run(s->hooks->ctx); /* the in-process clients' turn */
            }
        } else {
            realtime_step(s);
        }
        for (int i = 0; i < MAX_CONNS; i++)
            if (s->c[i].used && s->c[i].q_len)
                conn_flush(s, &s->c[i]);
        /* real time: the log follows the bus (tail -f, tests); lockstep
         * flushes once per second of virtual time and at the end */
        if (s->log && !s->lockstep)
            fflush(s->log);
    }
}

/* The closing line (frames, bits, load, speed), then everything closed. */
static void finish(struct server *s)
{
    uint64_t end = core_now(s);
    double wall = (double)(clock_ns(CLOCK_MONOTONIC) - s->wall_start) / 1e9;
    const struct sbc_totals *t = &s->core.tot;
    double el = (double)(end - s->core.t0) / 1e9;
    fprintf(stderr, "%s: %" PRIu64 " frames, %" PRIu64 " bits, mean load %.2f%% over %.3f s of bus time",
            prg, t->frames, t->bits, el > 0 ? (double)t->busy_ns / (el * 1e7) : 0.0, el);
    if (s->lockstep)
        fprintf(stderr, " in %.3f s of real time (%.1fx real time)", wall,
                wall > 0 ? el / wall : 0.0);
    fprintf(stderr, "\n");
    if (s->log)
        fclose(s->log);
    for (int i = 0; i < MAX_CONNS; i++)
        if (s->c[i].used)
            conn_close(s, &s->c[i]);
    unlink(s->path);
    sbc_free(&s->core);
}

/* ---- in-process clients (simbus_embed.h) ------------------------------------------ */

struct local_end {
    struct server *s;
    int slot;
};

static int local_send(void *ctx, const void *msg, size_t n)
{
    struct local_end *e = ctx;
    struct conn *c = &e->s->c[e->slot];
    if (!c->used)
        return -EPIPE;
    if (n < sizeof(struct sbp_hdr) || n > SBP_MSG_MAX)
        return -EINVAL;
    handle_msg(e->s, c, msg, n, core_now(e->s));
    return 0;
}

static int local_recv(void *ctx, void *buf, size_t cap)
{
    struct local_end *e = ctx;
    struct conn *c = &e->s->c[e->slot];
    if (!c->used)
        return -EPIPE;
    if (c->q_len == 0)
        return 0;
    const struct slot *sl = &c->q[c->q_head];
    size_t n = sl->len < cap ? sl->len : cap;
    memcpy(buf, sl->buf, n);
    c->q_head = (c->q_head + 1u) % c->q_cap;
    c->q_len--;
    return (int)n;
}

static void local_close(void *ctx)
{
    struct local_end *e = ctx;
    if (e->s->c[e->slot].used)
        conn_close(e->s, &e->s->c[e->slot]);
    free(e);
}

int jaco2_bus_local(struct server *s, struct canbus_pipe *out)
{
    int slot = -1;
    for (int i = 0; i < MAX_CONNS && slot < 0; i++)
        if (!s->c[i].used)
            slot = i;
    struct local_end *e = slot < 0 ? NULL : malloc(sizeof(*e));
    if (!e)
        return -ENOSPC;
    struct conn *c = &s->c[slot];
    memset(c, 0, sizeof(*c));
    c->used = 1;
    c->local = 1;
    c->fd = -1;
    c->core_id = -1;
    e->s = s;
    e->slot = slot;
    out->ctx = e;
    out->send = local_send;
    out->recv = local_recv;
    out->close = local_close;
    return 0;
}

/* The bus's program: options, setup, serving, the closing line. */
int jaco2_bus_main(int argc, char **argv, const struct jaco2_bus_hooks *hooks)
{
    static struct server srv;
    struct server *s = &srv;
    struct bus_opts o = {0};

    if (argc >= 2 && !strcmp(argv[1], "ctl"))
        return ctl_main(argc - 2, argv + 2);

    memset(s, 0, sizeof(*s));
    s->cfg.bitrate = 1000000;
    s->seed = 1;
    s->printed_window = SBC_NEVER;
    strcpy(s->ifname, "sim0");
    for (int i = 0; i < MAX_CONNS; i++)
        s->c[i].core_id = -1;

    int rc = parse_args(argc, argv, s, &o);
    if (rc >= 0)
        return rc;
    if (setup(s, &o) != 0)
        return 1;
    fprintf(stderr, "%s: serving sim:%s, %s, %" PRIu32 " bit/s%s, %s clock\n", prg, s->path,
            s->cfg.fd ? "CAN FD" : "classic CAN", s->cfg.bitrate,
            s->cfg.fd ? (s->cfg.dbitrate != s->cfg.bitrate ? " (data phase faster)" : " (no BRS speed-up)") : "",
            s->lockstep ? "lockstep" : "real-time");
    if (hooks && hooks->start(hooks->ctx, s) != 0) {
        finish(s);
        return 1;
    }
    s->hooks = hooks;
    if (!s->started && s->participants_seen >= s->wait_clients)
        s->started = 1;
    if (hooks)
        hooks->run(hooks->ctx); /* their first step, before any tick */
    serve(s);
    if (hooks)
        hooks->stop(hooks->ctx);
    finish(s);
    return 0;
}

#ifndef JACO2_BUS_EMBED
int main(int argc, char **argv) { return jaco2_bus_main(argc, argv, NULL); }
#endif
