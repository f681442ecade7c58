/*
 * canbits.c -- exact on-wire length of CAN and CAN FD frames (canbits.h).
 */
#include "canbits.h"

#include <errno.h>
#include <string.h>

/* Longest stuffed region: FD extended, 64 bytes: 1+11+1+1+18+1+1+1+1+1+4+512. */
#define MAX_REGION 600u

struct bitbuf {
    uint8_t b[MAX_REGION];
    uint32_t n;
};

static void put(struct bitbuf *bb, uint32_t value, unsigned nbits)
{
    for (unsigned i = nbits; i-- > 0;)
        bb->b[bb->n++] = (uint8_t)((value >> i) & 1u);
}

uint16_t canbits_crc15(const uint8_t *bits, size_t n)
{
    uint16_t crc = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned top = ((unsigned)crc >> 14) & 1u;
        crc = (uint16_t)(((unsigned)crc << 1) & 0x7FFFu);
        if ((top ^ bits[i]) != 0u)
            crc ^= 0x4599u;
    }
    return crc;
}

int canbits_fd_dlc(uint8_t len)
{
    static const uint8_t lens[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8,
                                     12, 16, 20, 24, 32, 48, 64};
    for (int i = 0; i < 16; i++)
        if (lens[i] == len)
            return i;
    return -1;
}

/*
 * Counts the dynamic stuff bits of bits[0..n): after five consecutive equal
 * bits (stuff bits included in the count) the complement is inserted. With
 * `after_last`, a stuff bit due right after the last bit is counted too
 * (classic frames: the CRC sequence is the end of the stuffed region); FD
 * frames replace it by the fixed stuff bit that precedes the stuff count.
 * `split` is an index into bits: stuff bits inserted after bits[split] are
 * counted in *late (bits up to and including bits[split] -> *early).
 */
static void count_stuff(const uint8_t *bits, uint32_t n, int after_last,
                        uint32_t split, uint32_t *early, uint32_t *late)
{
    unsigned run_val = 2; /* none yet */
    unsigned run_len = 0;
    *early = 0;
    *late = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (bits[i] == run_val) {
            run_len++;
        } else {
            run_val = bits[i];
            run_len = 1;
        }
        if (run_len == 5) {
            if (i + 1 == n && !after_last)
                break;
            if (i < split)
                (*early)++;
            else
                (*late)++;
            run_val ^= 1u; /* the stuff bit starts a run of its own */
            run_len = 1;
        }
    }
}

/* One pass over the frame's fields in the order they go on the wire (ISO
 * 11898-1): kept in one piece so that it reads like the frame format. */
int canbits_frame(const struct canfd_frame *f, int is_fd, struct canbits *out)
{
    struct bitbuf bb;
    uint32_t id = f->can_id;
    int eff = (id & CAN_EFF_FLAG) != 0;
    int rtr = (id & CAN_RTR_FLAG) != 0;
    uint8_t len = f->len;
    unsigned dlc;

    memset(out, 0, sizeof(*out));
    bb.n = 0;
    if (id & CAN_ERR_FLAG)
        return -EINVAL;
    if (!eff && (id & CAN_EFF_MASK) > CAN_SFF_MASK)
        return -EINVAL;
    if (is_fd) {
        int d = canbits_fd_dlc(len);
        if (d < 0 || rtr)
            return -EINVAL;
        dlc = (unsigned)d;
    } else {
        if (len > CAN_MAX_DLEN)
            return -EINVAL;
        dlc = len;
    }

    put(&bb, 0, 1); /* SOF, dominant */
    if (eff) {
        put(&bb, (id >> 18) & 0x7FFu, 11); /* base identifier */
        put(&bb, 1, 1);                    /* SRR, recessive */
        put(&bb, 1, 1);                    /* IDE, recessive */
        put(&bb, id & 0x3FFFFu, 18);       /* identifier extension */
    } else {
        put(&bb, id & CAN_SFF_MASK, 11);
    }

    if (!is_fd) {
        put(&bb, rtr ? 1u : 0u, 1);   /* RTR */
        put(&bb, 0, 2);               /* extended: r1, r0; base: IDE (dominant), r0 */
        put(&bb, dlc, 4);
        if (!rtr)
            for (unsigned i = 0; i < len; i++)
                put(&bb, f->data[i], 8);
        uint16_t crc = canbits_crc15(bb.b, bb.n);
        put(&bb, crc, 15);
        uint32_t st, unused;
        count_stuff(bb.b, bb.n, 1, bb.n, &st, &unused);
        out->crc = crc;
        out->stuff_bits = st;
        out->nominal_bits = bb.n + st + CANBITS_TAIL_BITS;
        out->total_bits = out->nominal_bits;
        return 0;
    }

    int brs = (f->flags & CANFD_BRS) != 0;
    put(&bb, 0, 1);                /* RRS, dominant */
    if (!eff)
        put(&bb, 0, 1);            /* IDE, dominant */
    put(&bb, 1, 1);                /* FDF, recessive */
    put(&bb, 0, 1);                /* res, dominant */
    put(&bb, brs ? 1u : 0u, 1);    /* BRS */
    uint32_t brs_at = bb.n - 1;
    put(&bb, (f->flags & CANFD_ESI) ? 1u : 0u, 1);
    put(&bb, dlc, 4);
    for (unsigned i = 0; i < len; i++)
        put(&bb, f->data[i], 8);

    uint32_t st_arb, st_data;
    count_stuff(bb.b, bb.n, 0, brs_at, &st_arb, &st_data);
    /* stuff count (4) + CRC, with a fixed stuff bit before and every 4 bits */
    uint32_t crc_bits = len > 16 ? 21u : 17u;
    uint32_t fixed = 1u + (4u + crc_bits - 1u) / 4u;
    uint32_t crc_field = 4u + crc_bits + fixed;
    uint32_t arb_bits = brs_at + 1u + st_arb;           /* SOF .. BRS */
    uint32_t dat_bits = bb.n - brs_at - 1u + st_data + crc_field;

    out->stuff_bits = st_arb + st_data;
    out->fixed_stuff_bits = fixed;
    if (brs) {
        out->nominal_bits = arb_bits + CANBITS_TAIL_BITS;
        out->data_bits = dat_bits;
    } else {
        out->nominal_bits = arb_bits + dat_bits + CANBITS_TAIL_BITS;
        out->data_bits = 0;
    }
    out->total_bits = out->nominal_bits + out->data_bits;
    return 0;
}

uint32_t canbits_worst_bits(uint8_t len, int extended)
{
    if (len > CAN_MAX_DLEN)
        return 0;
    uint32_t stuffed = (extended ? 54u : 34u) + 8u * len;
    return stuffed + (stuffed - 1u) / 4u + CANBITS_TAIL_BITS;
}

int canbits_fd_worst_bits(uint8_t len, uint32_t *nominal, uint32_t *data)
{
    if (canbits_fd_dlc(len) < 0)
        return -EINVAL;
    uint32_t crc_bits = len > 16 ? 21u : 17u;
    uint32_t crc_field = 4u + crc_bits + 1u + (4u + crc_bits - 1u) / 4u;
    *nominal = 17u + 3u + CANBITS_TAIL_BITS;
    *data = 7u + 10u * len + crc_field;
    return 0;
}

uint64_t canbits_ns(uint32_t nbits, uint32_t dbits, uint32_t nominal_bps,
                    uint32_t data_bps)
{
    /* in units of 1/(nominal*data) s to keep one rounding step */
    unsigned __int128 num = (unsigned __int128)nbits * data_bps +
                            (unsigned __int128)dbits * nominal_bps;
    unsigned __int128 den = (unsigned __int128)nominal_bps * data_bps;
    num *= 1000000000u;
    return (uint64_t)((num + den / 2u) / den);
}
