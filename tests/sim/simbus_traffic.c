/*
 * simbus_traffic -- a traffic generator and responder on any bus spec, for
 * the simulated bus's suites and benchmark.
 *
 *   simbus_traffic -b SPEC [-n NAME] [-c COUNT] [-p PERIOD_US] [-i ID] [-k IDS]
 *                  [-l LEN|r] [-f] [-B] [-e] [-s SEED] [-L] [-r IN:OUT]
 *                  [-w LINGER_MS] [-P] [-x PING_COUNT] [-q]
 *
 * Sends COUNT frames, one every PERIOD_US (0: back to back), identifiers
 * ID .. ID+IDS-1 in turn, LEN data bytes (r: 0..8 at random) from a PRNG
 * seeded with SEED; -f FD frames (-B with BRS), -e extended identifiers.
 * -L joins the lockstep clock as a participant (a frame every PERIOD_US of
 * virtual time; on a real-time bus the same loop runs on canbus_done()'s
 * local ticks); -A the same, woken only at its period (frames wait in
 * its socket until then). -r IN:OUT answers each frame IN with a frame OUT carrying
 * the same data. -w keeps receiving LINGER_MS after the last frame. -P
 * prints received frames (candump log lines) on stdout. -x N: ping mode:
 * N round trips ID -> (responder) -> ID+1, round-trip times on stdout.
 * -F ID:MASK (hex, repeatable) receives only matching frames (canbus_set_filters).
 * -W ID:MASK (hex, repeatable; with -L) is woken only by matching frames
 * (canbus_set_wake_filters); the others are read at its next wake-up.
 * Closing line on stderr: "sent N received M replied R", then, where the bus
 * has told it, "controller STATE tec T rec R bus-offs N".
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "canbus.h"
#include "canbits.h"
#include "canlog.h"

static uint64_t rng;
static uint64_t next_rand(void)
{
    uint64_t z = (rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

struct cfg {
    const char *spec, *name;
    long count, period_us, ids, len, linger_ms, ping;
    uint32_t id, reply_in, reply_out;
    int fd, brs, ext, lockstep, print, quiet, reply, wake_at_t;
    struct can_filter filt[8], wake[8];
    size_t nfilt, nwake;
};

static long sent, received, replied;

static size_t make_frame(const struct cfg *c, long k, struct canfd_frame *f)
{
    static const uint8_t fdlens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    memset(f, 0, sizeof(*f));
    f->can_id = c->id + (uint32_t)(k % c->ids);
    if (c->ext)
        f->can_id = (f->can_id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    long len = c->len;
    if (len < 0)
        len = c->fd ? fdlens[next_rand() % 16u] : (long)(next_rand() % 9u);
    f->len = (uint8_t)len;
    for (long i = 0; i < len; i++)
        f->data[i] = (uint8_t)next_rand();
    if (c->fd && c->brs)
        f->flags = CANFD_BRS;
    return c->fd ? CANFD_MTU : CAN_MTU;
}

static int xsend(canbus_t *b, const void *f, size_t size)
{
    int r = canbus_send(b, f, size);
    if (r != 0)
        fprintf(stderr, "simbus_traffic: %s\n", canbus_error(b));
    return r;
}

/* Handles one received frame; returns <0 on a send failure. */
static int on_frame(const struct cfg *c, canbus_t *b, struct canfd_frame *f, int size,
                    const struct canbus_meta *m)
{
    received++;
    if (c->print) {
        char line[CANLOG_LINE_MAX];
        canlog_line(line, sizeof(line), m->time_ns, "sim0", f, size == CANFD_MTU);
        fputs(line, stdout);
    }
    if (c->reply && (f->can_id & ~(uint32_t)CAN_RTR_FLAG) == c->reply_in) {
        f->can_id = c->reply_out;
        if (xsend(b, f, (size_t)size) != 0)
            return -1;
        replied++;
    }
    return 0;
}

static int run_lockstep(const struct cfg *c, canbus_t *b)
{
    uint64_t t0 = canbus_time_ns(b);
    uint64_t period = (uint64_t)(c->period_us > 0 ? c->period_us : 1) * 1000u;
    for (long k = 0; k <= c->count; k++) {
        uint64_t until;
        if (k < c->count) {
            struct canfd_frame f;
            size_t size = make_frame(c, k, &f);
            if (xsend(b, &f, size) != 0)
                return 1;
            sent++;
            until = t0 + (uint64_t)(k + 1) * period;
        } else {
            until = t0 + (uint64_t)c->count * period + (uint64_t)c->linger_ms * 1000000u;
        }
        if (canbus_done(b, until) != 0)
            return 1;
        for (;;) {
            struct canfd_frame f;
            struct canbus_meta m;
            int r = canbus_recv(b, &f, 30000, &m);
            if (r == CANBUS_TICK)
                break;
            if (r <= 0) {
                fprintf(stderr, "simbus_traffic: %s\n",
                        r == 0 ? "no tick within 30 s" : canbus_error(b));
                return 1;
            }
            if (on_frame(c, b, &f, r, &m) != 0)
                return 1;
            /* a frame woke us (WAKE_ON_RX): done again; frames read while
             * running (WAKE_AT_T) need no answer */
            if (!c->wake_at_t && canbus_done(b, until) != 0)
                return 1;
        }
    }
    return 0;
}

static int drain(const struct cfg *c, canbus_t *b, int timeout_ms)
{
    struct canfd_frame f;
    struct canbus_meta m;
    int r = canbus_recv(b, &f, timeout_ms, &m);
    if (r < 0) {
        fprintf(stderr, "simbus_traffic: %s\n", canbus_error(b));
        return -1;
    }
    if (r > CANBUS_TICK)
        return on_frame(c, b, &f, r, &m) == 0 ? 1 : -1;
    return 0;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static int run_ping(const struct cfg *c, canbus_t *b)
{
    uint64_t *rtt = calloc((size_t)c->ping, sizeof(*rtt));
    if (!rtt)
        return 1;
    long got = 0;
    for (long k = 0; k < c->ping; k++) {
        struct canfd_frame f;
        size_t size = make_frame(c, 0, &f);
        uint64_t t = mono_ns();
        if (xsend(b, &f, size) != 0)
            return 1;
        sent++;
        for (;;) {
            struct canfd_frame g;
            struct canbus_meta m;
            int r = canbus_recv(b, &g, 2000, &m);
            if (r <= 0)
                break;
            if (r > CANBUS_TICK && g.can_id == c->id + 1u) {
                rtt[got++] = mono_ns() - t;
                received++;
                break;
            }
        }
    }
    qsort(rtt, (size_t)got, sizeof(*rtt), cmp_u64);
    {
        /* wire time of the ping and its answer at 1 Mbit/s (classic) */
        struct canfd_frame f;
        struct canbits b1, b2;
        rng = 1;
        make_frame(c, 0, &f);
        canbits_frame(&f, c->fd, &b1);
        f.can_id += 1;
        canbits_frame(&f, c->fd, &b2);
        printf("wire_us_at_1M ping %u reply %u\n", b1.total_bits - 3u, b2.total_bits - 3u);
    }
    if (got)
        printf("rtt_us n %ld min %.1f median %.1f p99 %.1f\n", got, (double)rtt[0] / 1e3,
               (double)rtt[got / 2] / 1e3, (double)rtt[(got * 99) / 100] / 1e3);
    free(rtt);
    return got == c->ping ? 0 : 1;
}

static int run_realtime(const struct cfg *c, canbus_t *b)
{
    uint64_t next = mono_ns();
    for (long k = 0; k < c->count; k++) {
        struct canfd_frame f;
        size_t size = make_frame(c, k, &f);
        if (xsend(b, &f, size) != 0)
            return 1;
        sent++;
        if (c->period_us > 0) {
            next += (uint64_t)c->period_us * 1000u;
            for (;;) {
                uint64_t now = mono_ns();
                if (now >= next)
                    break;
                int ms = (int)((next - now) / 1000000u);
                if (drain(c, b, ms) < 0)
                    return 1;
            }
        }
        while (drain(c, b, 0) > 0)
            ;
    }
    uint64_t end = mono_ns() + (uint64_t)c->linger_ms * 1000000u;
    for (;;) {
        uint64_t now = mono_ns();
        if (now >= end)
            break;
        if (drain(c, b, (int)((end - now) / 1000000u) + 1) < 0)
            return 1;
    }
    return 0;
}

static long num(const char *s, const char *what)
{
    char *e;
    long v = strtol(s, &e, 0);
    if (*e || v < 0) {
        fprintf(stderr, "simbus_traffic: bad %s '%s'\n", what, s);
        exit(1);
    }
    return v;
}

/* -F and -W: one ID:MASK (hex) more into f[*n], at most 8. */
static int add_filter(struct can_filter *f, size_t *n, char opt, const char *arg)
{
    if (*n >= 8 || sscanf(arg, "%" SCNx32 ":%" SCNx32, &f[*n].can_id, &f[*n].can_mask) != 2) {
        fprintf(stderr, "simbus_traffic: bad -%c '%s' (ID:MASK in hex, at most 8)\n", opt, arg);
        return -1;
    }
    (*n)++;
    return 0;
}

int main(int argc, char **argv)
{
    struct cfg c;
    memset(&c, 0, sizeof(c));
    c.count = 10;
    c.ids = 1;
    c.len = 8;
    c.id = 0x100;
    c.name = "traffic";
    uint64_t seed = 1;
    int opt;
    while ((opt = getopt(argc, argv, "b:n:c:p:i:k:l:fBes:LAr:w:Px:qF:W:")) != -1) {
        switch (opt) {
        case 'b': c.spec = optarg; break;
        case 'n': c.name = optarg; break;
        case 'c': c.count = num(optarg, "count"); break;
        case 'p': c.period_us = num(optarg, "period"); break;
        case 'i': c.id = (uint32_t)num(optarg, "id"); break;
        case 'k': c.ids = num(optarg, "id count"); if (!c.ids) c.ids = 1; break;
        case 'l': c.len = !strcmp(optarg, "r") ? -1 : num(optarg, "length"); break;
        case 'f': c.fd = 1; break;
        case 'B': c.brs = 1; break;
        case 'e': c.ext = 1; break;
        case 's': seed = (uint64_t)num(optarg, "seed"); break;
        case 'L': c.lockstep = 1; break;
        case 'A': c.lockstep = 1; c.wake_at_t = 1; break;
        case 'r':
            if (sscanf(optarg, "%" SCNx32 ":%" SCNx32, &c.reply_in, &c.reply_out) != 2) {
                fprintf(stderr, "simbus_traffic: bad -r '%s' (IN:OUT in hex)\n", optarg);
                return 1;
            }
            c.reply = 1;
            break;
        case 'w': c.linger_ms = num(optarg, "linger"); break;
        case 'P': c.print = 1; break;
        case 'x': c.ping = num(optarg, "ping count"); break;
        case 'q': c.quiet = 1; break;
        case 'F':
            if (add_filter(c.filt, &c.nfilt, 'F', optarg) != 0)
                return 1;
            break;
        case 'W':
            if (add_filter(c.wake, &c.nwake, 'W', optarg) != 0)
                return 1;
            break;
        default:
            fprintf(stderr, "simbus_traffic: see the comment at the top of tests/sim/simbus_traffic.c\n");
            return 1;
        }
    }
    if (!c.spec) {
        fprintf(stderr, "simbus_traffic: -b SPEC is needed\n");
        return 1;
    }
    rng = seed;
    struct canbus_opts o;
    memset(&o, 0, sizeof(o));
    o.name = c.name;
    o.lockstep = !c.lockstep ? CANBUS_LS_NONE
                 : c.wake_at_t ? CANBUS_LS_WAKE_AT_T : CANBUS_LS_WAKE_ON_RX;
    char err[256];
    canbus_t *b = canbus_open(c.spec, &o, err, sizeof(err));
    if (!b) {
        fprintf(stderr, "simbus_traffic: %s\n", err);
        return 1;
    }
    if (c.nfilt && canbus_set_filters(b, c.filt, c.nfilt) != 0) {
        fprintf(stderr, "simbus_traffic: %s\n", canbus_error(b));
        return 1;
    }
    if (c.nwake && canbus_set_wake_filters(b, c.wake, c.nwake) != 0) {
        fprintf(stderr, "simbus_traffic: %s\n", canbus_error(b));
        return 1;
    }
    int rc;
    if (c.ping)
        rc = run_ping(&c, b);
    else if (c.lockstep)
        rc = run_lockstep(&c, b); /* on a real-time bus too: local ticks */
    else
        rc = run_realtime(&c, b);
    fflush(stdout);
    if (!c.quiet)
        fprintf(stderr, "%s: sent %ld received %ld replied %ld\n", c.name, sent, received, replied);
    struct canbus_errstate es;
    canbus_err_state(b, &es);
    if (!c.quiet && es.known)
        fprintf(stderr, "%s: controller %s tec %u rec %u bus-offs %u\n", c.name,
                canbus_err_state_name(es.state), es.tec, es.rec, es.bus_off_count);
    canbus_close(b);
    return rc;
}
