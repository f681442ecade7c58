/*
 * fuzz_sbc.c -- the simulated bus's core (sim/bus/simbus_core.h): a bus of
 * the input's bit rates, classic or FD, with up to eight clients that the
 * input adds, removes, cuts off and reconnects, submitting any frame (any
 * identifier, flags and length) at any time, with frame loss, bit errors
 * (error frames, retransmission, error counters, bus-off) and garbling at
 * the input's rates, a transceiver stuck dominant and released (`stuck`,
 * `unstuck`), clients babbling any identifier at any period or stopping,
 * run forward in steps the input chooses.
 *
 * Checks, beside the sanitizers (abort() otherwise):
 *   - a delivery is one this bus can carry (classic: <= 8 bytes, no FD;
 *     an FD length is a valid DLC length), it started before it ended, and
 *     deliveries come in time order;
 *   - the bus never delivers more frames than it accepted (a babble frame
 *     is not one accepted: it comes only from a client told to babble,
 *     with the identifier it was given);
 *   - nothing gets through while the bus is stuck dominant;
 *   - a client's error counters keep to ISO 11898-1 (REC <= 255 + its
 *     passive step; bus-off only after its TEC passed 255).
 */
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_input.h"
#include "simbus_core.h"

#define MAX_CLIENTS 8

typedef struct run {
    uint64_t last_t;
    uint64_t delivered;
    int fd_bus;
    uint64_t stuck_from, stuck_to;          /* the last stuck episode (to: SBC_NEVER while on) */
    /* every identifier a client was told to babble (a frame of an earlier
     * one may still be on its way): a bit per 11-bit identifier */
    uint8_t babble_ids[SBC_MAX_CLIENTS][(CAN_SFF_MASK + 1u) / 8u];
} run_t;

static int fd_len_ok(uint8_t len)
{
    return len <= 8u || len == 12u || len == 16u || len == 20u || len == 24u || len == 32u ||
           len == 48u || len == 64u;
}

static void deliver(void *ctx, const struct sbc_delivery *d)
{
    run_t *r = ctx;
    if (d->t < r->last_t || d->t_start > d->t) {
        fz_fail("out of order, or ended before it started");
    }
    r->last_t = d->t;
    if (d->t > r->stuck_from && d->t_start < r->stuck_to) {
        fz_fail("a frame got through a bus stuck dominant");
    }
    if (d->fr.babble) {
        uint32_t id = d->fr.f.can_id;
        if (id > CAN_SFF_MASK || !(r->babble_ids[d->fr.client][id / 8u] & (1u << (id % 8u)))) {
            fz_fail("a babble frame from a client not babbling, or not its identifier");
        }
    } else {
        r->delivered++;
    }
    if (d->fr.fd ? (!r->fd_bus || d->fr.f.len > CANFD_MAX_DLEN || !fd_len_ok(d->fr.f.len))
                 : d->fr.f.len > CAN_MAX_DLEN) {
        fz_fail("a frame this bus cannot carry");
    }
}

static void submit(struct sbc *b, fz_in_t *in, const int *ids, int n, uint64_t now,
                   uint64_t *accepted)
{
    if (n == 0) {
        return;
    }
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    int who = ids[fz_pick(in, (unsigned)n)];
    f.can_id = fz_pick(in, 4u) ? (fz_u16(in) & CAN_SFF_MASK) : fz_u32(in);
    f.len = fz_u8(in);
    f.flags = fz_u8(in);
    fz_bytes(in, f.data, 8u);
    int fd = (int)(fz_u8(in) & 1u);
    if (sbc_submit(b, who, &f, fd, now) == 0) {
        (*accepted)++;
    }
}

/* The simulated bus's fault commands: stuck NODE / unstuck NODE, babble NODE HZ ID. */
static void bus_fault(struct sbc *b, fz_in_t *in, const int *ids, int n, uint64_t now, run_t *r)
{
    if (n == 0) {
        return;
    }
    int who = ids[fz_pick(in, (unsigned)n)];
    switch (fz_pick(in, 3u)) {
    case 0:
        if (r->stuck_to != SBC_NEVER || r->stuck_from == SBC_NEVER) {
            r->stuck_from = now;
        }
        r->stuck_to = SBC_NEVER;
        sbc_stuck(b, who, 1, now);
        break;
    case 1:
        if (r->stuck_to == SBC_NEVER) {
            r->stuck_to = now;
        }
        sbc_stuck(b, who, 0, now);
        break;
    default: {
        uint8_t p = fz_u8(in);
        uint32_t id = fz_u32(in);
        /* 255: stop; 0: back to back; else p x 10 us */
        sbc_babble(b, who, p == 255u ? SBC_NEVER : (uint64_t)p * 10000u, id, now);
        if (p != 255u) {
            uint32_t sff = id & CAN_SFF_MASK;
            r->babble_ids[who][sff / 8u] |= (uint8_t)(1u << (sff % 8u));
        }
        break;
    }
    }
}

static void check_clients(struct sbc *b, const int *ids, int n, uint64_t now)
{
    for (int k = 0; k < n; k++) {
        enum sbc_err_state s = sbc_client_err_state(b, ids[k], now);
        const struct sbc_client *c = &b->clients[ids[k]];
        if (c->rec > 255u + 8u || (s == SBC_ERROR_ACTIVE && (c->tec >= SBC_PASSIVE_AT ||
                                                            c->rec >= SBC_PASSIVE_AT))) {
            fz_fail("error counters out of ISO 11898-1's rules");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in_t in = {data, size};
    struct sbc_cfg cfg = {.bitrate = fz_u32(&in) % (SBC_BITRATE_MAX + 1u),
                          .dbitrate = fz_u32(&in) % (SBC_DBITRATE_MAX + 1u),
                          .fd = (int)(fz_u8(&in) & 1u),
                          .queue_max = fz_u8(&in)};
    struct sbc b;
    if (sbc_init(&b, &cfg, 0u) != 0) {
        return 0; /* refused: a bit rate out of range */
    }
    sbc_set_seed(&b, fz_u32(&in));
    b.faults.drop_ppm = fz_u8(&in) < 32u ? fz_u32(&in) % 1000001u : 0u;
    b.faults.corrupt_ppm = fz_u8(&in) < 32u ? fz_u32(&in) % 1000001u : 0u;
    b.faults.garble_ppm = fz_u8(&in) < 32u ? fz_u32(&in) % 1000001u : 0u;
    static run_t r; /* (16 kB: not on the stack) */
    memset(&r, 0, sizeof r);
    r.fd_bus = cfg.fd;
    r.stuck_from = SBC_NEVER;
    r.stuck_to = SBC_NEVER;
    int ids[MAX_CLIENTS];
    int n = 0;
    uint64_t now = 0u, accepted = 0u;
    unsigned ops = 0;
    while (fz_more(&in) && ops++ < 2048u) {
        switch (fz_pick(&in, 10u)) {
        case 0:
            if (n < MAX_CLIENTS) {
                int id = sbc_client_add(&b, "fuzz");
                if (id >= 0) {
                    ids[n++] = id;
                }
            }
            break;
        case 1:
            if (n > 0) {
                unsigned k = fz_pick(&in, (unsigned)n);
                sbc_client_remove(&b, ids[k]);
                ids[k] = ids[--n];
            }
            break;
        case 2:
            if (n > 0) {
                sbc_client_cut(&b, ids[fz_pick(&in, (unsigned)n)], (int)(fz_u8(&in) & 1u));
            }
            break;
        case 3:
            if (n > 0) {
                b.clients[ids[fz_pick(&in, (unsigned)n)]].tx_error_ppm = fz_u32(&in) % 1000001u;
            }
            break;
        case 4: {
            now += (uint64_t)fz_u16(&in) * 1000u;
            sbc_run(&b, now, (int)(fz_u8(&in) & 1u), deliver, &r);
            break;
        }
        case 5: bus_fault(&b, &in, ids, n, now, &r); break;
        default: submit(&b, &in, ids, n, now, &accepted); break;
        }
        check_clients(&b, ids, n, now);
        if (r.delivered > accepted) {
            fz_fail("more deliveries than frames accepted");
        }
    }
    /* what is still queued goes out (or is lost to the faults) */
    for (int k = 0; k < 64 && sbc_next_event(&b) != SBC_NEVER; k++) {
        uint64_t t = sbc_next_event(&b);
        sbc_run(&b, t > now ? t : now, 1, deliver, &r);
        now = t > now ? t : now;
    }
    if (r.delivered > accepted) {
        fz_fail("more deliveries than frames accepted, after the queues emptied");
    }
    sbc_free(&b);
    return 0;
}
