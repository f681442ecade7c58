/*
 * simbus_core.c -- arbitration, timing, faults and load of the simulated
 * bus (simbus_core.h).
 */
#include "simbus_core.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define WINDOW_NS 1000000000ull
#define DEFAULT_QUEUE 4096u

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1000000). */
static uint32_t draw_ppm(struct sbc *b)
{
    return (uint32_t)(splitmix64(&b->faults.rng) % 1000000u);
}

void sbc_set_seed(struct sbc *b, uint64_t seed)
{
    b->faults.rng = seed;
}

static uint64_t bit_ns(const struct sbc *b, uint32_t bits)
{
    return canbits_ns(bits, 0, b->cfg.bitrate, b->cfg.dbitrate);
}

/* Client w goes bus-off: its queue is lost; it recovers at `until`
 * (SBC_NEVER: when a stuck bus is released). */
static void go_bus_off(struct sbc *b, struct sbc_client *w, uint64_t until)
{
    w->bus_off = 1;
    w->bus_off_count++;
    b->tot.bus_off++;
    w->bus_off_until = until;
    b->tot.bus_off_discarded += w->q_len;
    w->q_len = 0;
    w->q_head = 0;
    if (w->closing) {
        free(w->q);
        memset(w, 0, sizeof(*w));
    }
}

/* The counters of a stuck-dominant bus up to `now` (sbc_stuck()). */
static void stuck_advance(struct sbc *b, uint64_t now)
{
    struct sbc_faults *f = &b->faults;
    if (!f->stuck || f->stuck_settled || now <= f->stuck_since)
        return;
    uint64_t due = (now - f->stuck_since) / bit_ns(b, SBC_STUCK_PERIOD_BITS);
    while (f->stuck_periods < due) {
        f->stuck_periods++;
        int moved = 0;
        for (int i = 0; i < SBC_MAX_CLIENTS; i++) {
            struct sbc_client *c = &b->clients[i];
            if (!c->used || c->cut || c->bus_off)
                continue;
            if (c->q_len) {
                c->tx_errors++;
                c->tec = (uint16_t)(c->tec + SBC_STUCK_STEP);
                moved = 1;
                if (c->tec > SBC_BUS_OFF_ABOVE)
                    go_bus_off(b, c, SBC_NEVER);
            } else if (c->rec < 255u) {
                c->rx_errors++;
                c->rec = (uint16_t)(c->rec + SBC_STUCK_STEP > 255u ? 255u : c->rec + SBC_STUCK_STEP);
                moved = 1;
            }
        }
        if (!moved) {
            f->stuck_settled = 1;
            f->stuck_periods = due;
        }
    }
}

/* The bus goes dominant at `now`: a frame still on the wire (its end of
 * frame after `now`) is destroyed, as by a bit error: nobody receives it,
 * its transmitter counts the error and it goes back to the head of its
 * queue, to be sent again (a babble frame is simply gone). */
static void destroy_under_way(struct sbc *b, uint64_t now)
{
    uint32_t k = 0;
    for (uint32_t i = 0; i < b->dl_len; i++) {
        const struct sbc_delivery *d = &b->dl[i];
        if (d->t - b->faults.delay_ns <= now) {
            b->dl[k++] = *d;
            continue;
        }
        struct sbc_client *w = &b->clients[d->fr.client];
        b->tot.error_frames++;
        if (!w->used) {
            b->tot.dropped++; /* its client is gone: nothing to send it again */
            continue;
        }
        w->tx_errors++;
        w->tec = (uint16_t)(w->tec + SBC_TEC_ERROR);
        if (!d->fr.babble && w->q_len < w->q_cap) {
            w->q_head = (w->q_head + w->q_cap - 1u) % w->q_cap;
            w->q[w->q_head] = d->fr;
            w->q_len++;
        }
        if (w->tec > SBC_BUS_OFF_ABOVE)
            go_bus_off(b, w, SBC_NEVER);
    }
    b->dl_len = k;
}

void sbc_stuck(struct sbc *b, int id, int on, uint64_t now)
{
    struct sbc_faults *f = &b->faults;
    stuck_advance(b, now);
    if (on) {
        f->stuck_client = id;
        if (f->stuck)
            return;
        destroy_under_way(b, now);
        f->stuck = 1;
        f->stuck_since = now;
        f->stuck_periods = 0;
        f->stuck_settled = 0;
        return;
    }
    if (!f->stuck)
        return;
    f->stuck = 0;
    for (int i = 0; i < SBC_MAX_CLIENTS; i++) {
        struct sbc_client *c = &b->clients[i];
        if (c->used && c->bus_off && c->bus_off_until == SBC_NEVER)
            c->bus_off_until = now + bit_ns(b, SBC_RECOVERY_BITS);
    }
    if (b->busy_until < now)
        b->busy_until = now;
}

/* A bus-off client whose recovery time has passed is error active again. */
static void recover_due(struct sbc_client *c, uint64_t now)
{
    if (c->bus_off && now >= c->bus_off_until) {
        c->bus_off = 0;
        c->tec = 0;
        c->rec = 0;
    }
}

enum sbc_err_state sbc_client_err_state(struct sbc *b, int id, uint64_t now)
{
    if (id < 0 || id >= SBC_MAX_CLIENTS || !b->clients[id].used)
        return SBC_ERROR_ACTIVE;
    stuck_advance(b, now);
    struct sbc_client *c = &b->clients[id];
    recover_due(c, now);
    if (c->bus_off)
        return SBC_BUS_OFF;
    return (c->tec >= SBC_PASSIVE_AT || c->rec >= SBC_PASSIVE_AT) ? SBC_ERROR_PASSIVE
                                                                  : SBC_ERROR_ACTIVE;
}

const char *sbc_err_state_name(enum sbc_err_state st)
{
    switch (st) {
    case SBC_ERROR_ACTIVE: return "error-active";
    case SBC_ERROR_PASSIVE: return "error-passive";
    case SBC_BUS_OFF: return "bus-off";
    }
    return "?";
}

int sbc_init(struct sbc *b, const struct sbc_cfg *cfg, uint64_t t0)
{
    memset(b, 0, sizeof(*b));
    b->cfg = *cfg;
    if (b->cfg.bitrate == 0)
        b->cfg.bitrate = 1000000;
    if (b->cfg.dbitrate == 0)
        b->cfg.dbitrate = b->cfg.bitrate;
    if (b->cfg.queue_max == 0)
        b->cfg.queue_max = DEFAULT_QUEUE;
    if (b->cfg.bitrate > SBC_BITRATE_MAX || b->cfg.dbitrate < b->cfg.bitrate ||
        b->cfg.dbitrate > SBC_DBITRATE_MAX)
        return -EINVAL;
    b->t0 = t0;
    b->busy_until = t0;
    b->cur.index = 0;
    b->last.index = SBC_NEVER;
    return 0;
}

void sbc_free(struct sbc *b)
{
    for (int i = 0; i < SBC_MAX_CLIENTS; i++)
        free(b->clients[i].q);
    free(b->dl);
    memset(b, 0, sizeof(*b));
}

int sbc_client_add(struct sbc *b, const char *name)
{
    for (int i = 0; i < SBC_MAX_CLIENTS; i++) {
        struct sbc_client *c = &b->clients[i];
        if (c->used)
            continue;
        memset(c, 0, sizeof(*c));
        c->used = 1;
        if (i + 1 > b->hi)
            b->hi = i + 1;
        strncpy(c->name, name ? name : "", SBC_NAME_MAX - 1);
        return i;
    }
    return -ENOSPC;
}

void sbc_client_remove(struct sbc *b, int id)
{
    if (id < 0 || id >= SBC_MAX_CLIENTS)
        return;
    struct sbc_client *c = &b->clients[id];
    if (c->used && c->q_len > 0 && !c->cut) {
        /* like a closed SocketCAN socket: what it queued still goes out */
        c->closing = 1;
        return;
    }
    free(c->q);
    memset(c, 0, sizeof(*c));
}

void sbc_client_cut(struct sbc *b, int id, int cut)
{
    if (id < 0 || id >= SBC_MAX_CLIENTS || !b->clients[id].used)
        return;
    struct sbc_client *c = &b->clients[id];
    c->cut = cut != 0;
    if (c->cut) {
        b->tot.cut_discarded += c->q_len;
        c->q_len = 0;
        c->q_head = 0;
    }
}

int sbc_submit(struct sbc *b, int id, const struct canfd_frame *f, int fd,
               uint64_t now)
{
    struct canbits bits;
    if (id < 0 || id >= SBC_MAX_CLIENTS || !b->clients[id].used)
        return -EINVAL;
    if ((fd && !b->cfg.fd) || canbits_frame(f, fd, &bits) != 0) {
        b->tot.invalid++;
        return -EINVAL;
    }
    struct sbc_client *c = &b->clients[id];
    if (c->closing)
        return -EINVAL;
    if (c->cut) {
        b->tot.cut_discarded++;
        return 0;
    }
    stuck_advance(b, now);
    recover_due(c, now);
    if (c->bus_off) {
        /* a controller in bus-off sends nothing until it has recovered */
        b->tot.bus_off_discarded++;
        return 0;
    }
    if (c->q_len >= b->cfg.queue_max) {
        b->tot.queue_full++;
        return -ENOBUFS;
    }
    if (c->q_len == c->q_cap) {
        uint32_t ncap = c->q_cap ? c->q_cap * 2u : 16u;
        struct sbc_frame *nq = malloc(ncap * sizeof(*nq));
        if (!nq)
            return -ENOMEM;
        for (uint32_t i = 0; i < c->q_len; i++)
            nq[i] = c->q[(c->q_head + i) % c->q_cap];
        free(c->q);
        c->q = nq;
        c->q_cap = ncap;
        c->q_head = 0;
    }
    struct sbc_frame *slot = &c->q[(c->q_head + c->q_len) % c->q_cap];
    memset(slot, 0, sizeof(*slot));
    memcpy(&slot->f, f, fd ? sizeof(struct canfd_frame) : sizeof(struct can_frame));
    if (fd) {
        /* only BRS and ESI are on the wire; SocketCAN may add CANFD_FDF */
        slot->f.flags &= (uint8_t)(CANFD_BRS | CANFD_ESI);
    } else {
        /* a classic frame: only can_id, len and 8 data bytes count */
        slot->f.flags = 0;
        slot->f.__res0 = 0;
        slot->f.__res1 = 0;
    }
    slot->fd = (uint8_t)(fd != 0);
    slot->client = (uint8_t)id;
    slot->t_submit = now;
    slot->seq = b->seq++;
    slot->bits = bits;
    c->q_len++;
    if (b->faults.stuck && b->faults.stuck_settled && now > b->faults.stuck_since) {
        /* a new transmitter on the stuck bus: its counter moves from now */
        b->faults.stuck_settled = 0;
        b->faults.stuck_periods = (now - b->faults.stuck_since) / bit_ns(b, SBC_STUCK_PERIOD_BITS);
    }
    return 0;
}

void sbc_babble(struct sbc *b, int id, uint64_t period_ns, uint32_t can_id, uint64_t now)
{
    if (id < 0 || id >= SBC_MAX_CLIENTS || !b->clients[id].used)
        return;
    struct sbc_client *c = &b->clients[id];
    if (period_ns == SBC_NEVER) {
        c->babble_on = 0;
        return;
    }
    c->babble_on = 1;
    c->babble_period_ns = period_ns;
    c->babble_next = now;
    memset(&c->babble_frame, 0, sizeof(c->babble_frame));
    c->babble_frame.f.can_id = can_id & CAN_SFF_MASK;
    c->babble_frame.f.len = 8;
    memset(c->babble_frame.f.data, 0xBB, 8);
    c->babble_frame.client = (uint8_t)id;
    c->babble_frame.babble = 1;
}

/* The frame client i would send at t: its babble frame when one is due
 * (the flood comes before its own frames), else its queue's head if
 * submitted by then; NULL if none. */
static const struct sbc_frame *head_at(const struct sbc *b, int i, uint64_t t)
{
    const struct sbc_client *c = &b->clients[i];
    if (!c->used || c->bus_off)
        return NULL;
    if (c->babble_on && !c->cut && c->babble_next <= t)
        return &c->babble_frame;
    if (c->q_len && c->q[c->q_head].t_submit <= t)
        return &c->q[c->q_head];
    return NULL;
}

uint64_t sbc_arbitration_key(const struct canfd_frame *f, int fd)
{
    uint32_t id = f->can_id;
    uint64_t rtr = (!fd && (id & CAN_RTR_FLAG)) ? 1u : 0u;
    if (id & CAN_EFF_FLAG) {
        uint64_t base = (id >> 18) & 0x7FFu, ext = id & 0x3FFFFu;
        /* base, SRR (1), IDE (1), extension, RTR */
        return base << 21 | 1ull << 20 | 1ull << 19 | ext << 1 | rtr;
    }
    /* base, RTR, IDE (0); nothing after: a base frame has decided by then */
    return (uint64_t)(id & CAN_SFF_MASK) << 21 | rtr << 20;
}

/* Earliest submit time among queue heads, or SBC_NEVER. */
static uint64_t earliest_head(const struct sbc *b)
{
    uint64_t t = SBC_NEVER;
    for (int i = 0; i < b->hi; i++) {
        const struct sbc_client *c = &b->clients[i];
        if (c->used && c->q_len && c->q[c->q_head].t_submit < t)
            t = c->q[c->q_head].t_submit;
        if (c->used && c->babble_on && !c->cut && !c->bus_off && c->babble_next < t)
            t = c->babble_next;
    }
    return t;
}

static uint64_t arbitration_time(const struct sbc *b)
{
    if (b->faults.stuck)
        return SBC_NEVER; /* a dominant bus: nothing gets through */
    uint64_t h = earliest_head(b);
    if (h == SBC_NEVER)
        return SBC_NEVER;
    return h > b->busy_until ? h : b->busy_until;
}

uint64_t sbc_next_event(const struct sbc *b)
{
    uint64_t t = arbitration_time(b);
    if (b->dl_len && b->dl[0].t < t)
        t = b->dl[0].t;
    return t;
}

uint64_t sbc_next_recovery(const struct sbc *b)
{
    uint64_t t = SBC_NEVER;
    const struct sbc_faults *f = &b->faults;
    if (f->stuck && !f->stuck_settled)
        t = f->stuck_since + (f->stuck_periods + 1u) * bit_ns(b, SBC_STUCK_PERIOD_BITS);
    for (int i = 0; i < b->hi; i++) {
        const struct sbc_client *c = &b->clients[i];
        if (c->used && c->bus_off && c->bus_off_until < t)
            t = c->bus_off_until;
    }
    return t;
}

static void window_add(struct sbc *b, uint64_t t, uint64_t bits, uint64_t busy_ns,
                       uint32_t payload, uint32_t frames)
{
    uint64_t w = (t - b->t0) / WINDOW_NS;
    if (w != b->cur.index) {
        if (w == b->cur.index + 1) {
            b->last = b->cur;
        } else {
            memset(&b->last, 0, sizeof(b->last));
            b->last.index = w - 1;
        }
        memset(&b->cur, 0, sizeof(b->cur));
        b->cur.index = w;
    }
    b->cur.frames += frames;
    b->cur.bits += bits;
    b->cur.payload_bits += payload * 8u;
    b->cur.busy_ns += busy_ns;
}

struct sbc_window sbc_load(const struct sbc *b, uint64_t now)
{
    struct sbc_window z;
    uint64_t w = now >= b->t0 ? (now - b->t0) / WINDOW_NS : 0;
    memset(&z, 0, sizeof(z));
    z.index = w ? w - 1 : SBC_NEVER;
    if (w == b->cur.index + 1)
        return b->cur;
    if (w == b->cur.index && b->last.index == w - 1 && w > 0)
        return b->last;
    return z;
}

static int dl_push(struct sbc *b, const struct sbc_delivery *d)
{
    if (b->dl_len == b->dl_cap) {
        uint32_t ncap = b->dl_cap ? b->dl_cap * 2u : 16u;
        struct sbc_delivery *n = realloc(b->dl, ncap * sizeof(*n));
        if (!n)
            return -ENOMEM;
        b->dl = n;
        b->dl_cap = ncap;
    }
    uint32_t i = b->dl_len;
    while (i > 0 && (b->dl[i - 1].t > d->t ||
                     (b->dl[i - 1].t == d->t && b->dl[i - 1].seq > d->seq))) {
        b->dl[i] = b->dl[i - 1];
        i--;
    }
    b->dl[i] = *d;
    b->dl_len++;
    return 0;
}

/* Does client cand's frame x beat client best's frame y? */
static int beats(const struct sbc *b, int cand, const struct sbc_frame *x, int best,
                 const struct sbc_frame *y)
{
    uint64_t kx = sbc_arbitration_key(&x->f, x->fd);
    uint64_t ky = sbc_arbitration_key(&y->f, y->fd);
    if (kx != ky)
        return kx < ky;
    /* the same identifier from two nodes (a fault on a real bus): decide
     * by client name, then slot, so that lockstep runs stay deterministic */
    int n = strcmp(b->clients[cand].name, b->clients[best].name);
    if (n != 0)
        return n < 0;
    return cand < best;
}

static void garble(struct sbc *b, struct canfd_frame *f)
{
    uint64_t r = splitmix64(&b->faults.rng);
    if (f->len > 0) {
        unsigned bit = (unsigned)(r % (f->len * 8u));
        f->data[bit / 8u] ^= (uint8_t)(0x80u >> (bit % 8u));
    } else if (f->can_id & CAN_EFF_FLAG) {
        f->can_id ^= 1u << (r % 29u);
    } else {
        f->can_id ^= 1u << (r % 11u);
    }
}

/* Is this attempt of client w's hit by a bit error? */
static int bit_error(struct sbc *b, const struct sbc_client *w)
{
    int hit = 0;
    if (b->faults.corrupt_ppm && draw_ppm(b) < b->faults.corrupt_ppm)
        hit = 1;
    if (w->tx_error_ppm && draw_ppm(b) < w->tx_error_ppm)
        hit = 1;
    return hit;
}

/* The clients that take part in the bus's traffic besides the transmitter
 * (connected, not cut off, not bus-off) count a receive error (error != 0)
 * or a good frame. */
static void count_receivers(struct sbc *b, int tx, int error)
{
    for (int i = 0; i < b->hi; i++) {
        struct sbc_client *c = &b->clients[i];
        if (i == tx || !c->used || c->cut || c->bus_off)
            continue;
        if (error) {
            c->rx_errors++;
            if (c->rec < 255u)
                c->rec++;
        } else if (c->rec >= SBC_PASSIVE_AT) {
            c->rec = SBC_REC_PASSIVE_BACK;
        } else if (c->rec > 0) {
            c->rec--;
        }
    }
}

/*
 * Client w's attempt started at t is destroyed by a bit error somewhere
 * before its end of frame: an error frame follows, nobody receives it, the
 * frame stays at the head of w's queue to be sent again. Its TEC goes up by
 * 8; past 255 it is bus-off and its queue is lost.
 */
static void error_frame(struct sbc *b, int wi, uint64_t t, const struct canbits *bits,
                        uint64_t dur)
{
    struct sbc_client *w = &b->clients[wi];
    uint64_t tail = canbits_ns(CANBITS_IFS_BITS + SBC_EOF_BITS, 0, b->cfg.bitrate,
                               b->cfg.dbitrate);
    uint64_t span = dur > tail ? dur - tail : 1u;
    uint64_t t_err = t + 1u + splitmix64(&b->faults.rng) % span;
    uint64_t err_bits = SBC_ERROR_FRAME_BITS + CANBITS_IFS_BITS;
    uint64_t end = t_err + canbits_ns((uint32_t)err_bits, 0, b->cfg.bitrate, b->cfg.dbitrate);
    /* the wire time of the broken attempt in nominal bit times */
    uint64_t sent_bits = (t_err - t) * b->cfg.bitrate / 1000000000ull;
    if (sent_bits > bits->total_bits)
        sent_bits = bits->total_bits;
    b->busy_until = end;
    b->tot.bits += sent_bits + err_bits;
    b->tot.busy_ns += end - t;
    b->tot.error_frames++;
    window_add(b, end, sent_bits + err_bits, end - t, 0, 0);

    w->tx_errors++;
    w->tec = (uint16_t)(w->tec + SBC_TEC_ERROR);
    count_receivers(b, wi, 1);
    if (w->tec > SBC_BUS_OFF_ABOVE)
        go_bus_off(b, w, end + bit_ns(b, SBC_RECOVERY_BITS));
}

static void arbitrate(struct sbc *b, uint64_t t)
{
    int best = -1;
    const struct sbc_frame *win = NULL;
    for (int i = 0; i < b->hi; i++) {
        const struct sbc_frame *h = head_at(b, i, t);
        if (h && (best < 0 || beats(b, i, h, best, win))) {
            best = i;
            win = h;
        }
    }
    if (best < 0)
        return;
    for (int i = 0; i < b->hi; i++)
        if (i != best && head_at(b, i, t))
            b->clients[i].lost_arbitration++;
    struct sbc_client *w = &b->clients[best];
    struct canbits bits = win->bits;
    if (win->babble)
        canbits_frame(&win->f, win->fd, &bits);
    uint64_t dur = canbits_ns(bits.nominal_bits, bits.data_bits,
                              b->cfg.bitrate, b->cfg.dbitrate);
    if (bit_error(b, w)) {
        error_frame(b, best, t, &bits, dur);
        return;
    }
    if (w->tec > 0)
        w->tec--;
    count_receivers(b, best, 0);

    struct sbc_delivery d;
    memset(&d, 0, sizeof(d));
    d.fr = *win;
    d.bits = bits;
    if (win->babble) {
        /* the next one at its rate, never a burst to catch up */
        w->babble_next = (w->babble_next > t ? w->babble_next : t) + w->babble_period_ns;
        w->babbled++;
        d.fr.seq = b->seq++;
        d.fr.t_submit = t;
    } else {
        w->q_head = (w->q_head + 1u) % w->q_cap;
        w->q_len--;
    }
    w->tx++;
    if (w->closing && w->q_len == 0) {
        free(w->q);
        memset(w, 0, sizeof(*w));
    }

    uint64_t ifs = canbits_ns(CANBITS_IFS_BITS, 0, b->cfg.bitrate, b->cfg.dbitrate);
    d.t_start = t;
    d.t = t + dur - ifs + b->faults.delay_ns;
    d.seq = d.fr.seq;
    b->busy_until = t + dur;

    b->tot.frames++;
    b->tot.bits += d.bits.total_bits;
    b->tot.payload_bits += d.fr.f.len * 8u;
    b->tot.busy_ns += dur;
    window_add(b, t + dur - ifs, d.bits.total_bits, dur, d.fr.f.len, 1);

    if (b->faults.drop_ppm && draw_ppm(b) < b->faults.drop_ppm) {
        b->tot.dropped++;
        return;
    }
    if (b->faults.garble_ppm && draw_ppm(b) < b->faults.garble_ppm) {
        garble(b, &d.fr.f);
        d.garbled = 1;
        b->tot.garbled++;
    }
    if (dl_push(b, &d) != 0)
        b->tot.dropped++;
}

void sbc_run(struct sbc *b, uint64_t now, int arbitrate_now,
             sbc_deliver_fn deliver, void *ctx)
{
    stuck_advance(b, now);
    for (;;) {
        uint64_t td = b->dl_len ? b->dl[0].t : SBC_NEVER;
        uint64_t ta = arbitration_time(b);
        if (td != SBC_NEVER && td <= ta) {
            if (td > now)
                break;
            struct sbc_delivery d = b->dl[0];
            memmove(&b->dl[0], &b->dl[1], (b->dl_len - 1u) * sizeof(b->dl[0]));
            b->dl_len--;
            b->tot.delivered++;
            if (deliver)
                deliver(ctx, &d);
            continue;
        }
        if (ta == SBC_NEVER || ta > now || (ta == now && !arbitrate_now))
            break;
        arbitrate(b, ta);
    }
}
