/*
 * canbits.c -- exact on-wire length of CAN and CAN FD frames (canbits.h).
 */
#include "canbits.h"

#include <errno.h>
#include <string.h>

/* Longest stuffed region: FD extended, 64 bytes: 1+11+1+1+18+1+1+1+1+1+4+512. */
#define MAX_REGION 600u
#define WORDS ((MAX_REGION + 63u) / 64u + 1u)

/*
 * The stuffed region as it is sent, packed 64 bits a word, first bit the
 * highest.
 */
struct wire {
    uint64_t w[WORDS];
    uint32_t n;     /* bits put */
};

static uint16_t crc15_step(uint16_t crc, unsigned bit)
{
    unsigned top = (((unsigned)crc >> 14) ^ bit) & 1u;
    return (uint16_t)((((unsigned)crc << 1) & 0x7FFFu) ^ ((0u - top) & 0x4599u));
}

/* CRC-15/CAN a byte at a time: crc15_byte[n] is the register after eight
 * steps from n in its top 8 bits, computed by the compiler from the
 * polynomial (0x4599, as in crc15_step). The steps are linear over GF(2):
 * the entry of n is the XOR of the entries of its set bits, so only those
 * eight are shifted through (CRC15_BIT). (Eight nested shifts written out for
 * every entry made a 256-fold expression of each: clang-tidy spent minutes
 * on that table alone.) */
#define CRC15_SHIFT(c) ((((c) << 1) ^ ((((c) >> 14) & 1u) ? 0x4599u : 0u)) & 0x7FFFu)
#define CRC15_SHIFT8(c)                                                                  \
    CRC15_SHIFT(CRC15_SHIFT(CRC15_SHIFT(CRC15_SHIFT(                                     \
        CRC15_SHIFT(CRC15_SHIFT(CRC15_SHIFT(CRC15_SHIFT((unsigned)(c) << 7))))))))
enum {
    CRC15_BIT0 = CRC15_SHIFT8(1u),
    CRC15_BIT1 = CRC15_SHIFT8(2u),
    CRC15_BIT2 = CRC15_SHIFT8(4u),
    CRC15_BIT3 = CRC15_SHIFT8(8u),
    CRC15_BIT4 = CRC15_SHIFT8(16u),
    CRC15_BIT5 = CRC15_SHIFT8(32u),
    CRC15_BIT6 = CRC15_SHIFT8(64u),
    CRC15_BIT7 = CRC15_SHIFT8(128u)
};
#define CRC15_IF(n, b) ((((unsigned)(n) >> (b)) & 1u) * (unsigned)CRC15_BIT##b)
#define CRC15_BYTE(n)                                                                    \
    (CRC15_IF(n, 0) ^ CRC15_IF(n, 1) ^ CRC15_IF(n, 2) ^ CRC15_IF(n, 3) ^ CRC15_IF(n, 4) ^ \
     CRC15_IF(n, 5) ^ CRC15_IF(n, 6) ^ CRC15_IF(n, 7))
#define CRC15_2(n) CRC15_BYTE(n), CRC15_BYTE((n) + 1)
#define CRC15_8(n) CRC15_2(n), CRC15_2((n) + 2), CRC15_2((n) + 4), CRC15_2((n) + 6)
#define CRC15_32(n) CRC15_8(n), CRC15_8((n) + 8), CRC15_8((n) + 16), CRC15_8((n) + 24)
static const uint16_t crc15_byte[256] = {CRC15_32(0),   CRC15_32(32),  CRC15_32(64),
                                         CRC15_32(96),  CRC15_32(128), CRC15_32(160),
                                         CRC15_32(192), CRC15_32(224)};

/* The nbits (1..18) low bits of value, first the highest. */
static void put(struct wire *w, uint32_t value, unsigned nbits)
{
    uint64_t v = (uint64_t)value << (64u - nbits); /* left-aligned */
    unsigned at = w->n % 64u;
    w->w[w->n / 64u] |= v >> at;
    if (at + nbits > 64u)
        w->w[w->n / 64u + 1u] |= v << (64u - at);
    w->n += nbits;
}

/* The 64 bits of the region from bit i on (zeros past its end). */
static uint64_t bits_at(const struct wire *w, uint32_t i)
{
    unsigned at = i % 64u;
    uint64_t hi = w->w[i / 64u] << at;
    return at ? hi | w->w[i / 64u + 1u] >> (64u - at) : hi;
}

/* CRC-15/CAN of the region's bits so far: the odd bits one at a time, then
 * whole bytes. */
static uint16_t region_crc(const struct wire *w)
{
    uint16_t crc = 0;
    uint32_t i = 0;
    for (; i < w->n % 8u; i++)
        crc = crc15_step(crc, (unsigned)(bits_at(w, i) >> 63));
    for (; i < w->n; i += 8u) {
        unsigned byte = (unsigned)(bits_at(w, i) >> 56);
        crc = (uint16_t)(((unsigned)crc << 8 & 0x7FFFu) ^ crc15_byte[(crc >> 7 ^ byte) & 0xFFu]);
    }
    return crc;
}

/*
 * Counts the dynamic stuff bits of the region: after five consecutive equal
 * bits (stuff bits included in the count) the complement is inserted, and
 * starts a run of its own. With `after_last`, a stuff bit due right after
 * the last bit is counted too (classic frames: the CRC sequence is the end
 * of the stuffed region); FD frames replace it by the fixed stuff bit that
 * precedes the stuff count. Stuff bits inserted after bit `split` (an index
 * into the region) are counted in *late, those up to and including it in
 * *early. Works on 64 bits at a time: the first five equal bits of a window
 * are found with shifts, so a frame costs a step per stuff bit, not per bit.
 */
static void count_stuff(const struct wire *w, int after_last, uint32_t split, uint32_t *early,
                        uint32_t *late)
{
    *early = 0;
    *late = 0;
    uint32_t p = 0;     /* the next bit of the region to look at */
    unsigned lead = 0;  /* 1: a stuff bit of value `stuff` comes first (before bit p) */
    unsigned stuff = 0;
    while (p < w->n) {
        /* the window: the stuff bit, if any, then 63 or 64 bits of the region */
        uint64_t x = bits_at(w, p);
        if (lead)
            x = (uint64_t)stuff << 63 | x >> 1;
        uint32_t real = w->n - p + lead; /* bits of the window that are the region's */
        /* the runs of five that end inside the window begin at bit 0 .. starts-1 */
        uint32_t starts = real >= 64u ? 60u : real > 4u ? real - 4u : 0u;
        uint64_t same = ~(x ^ (x << 1));                      /* bits k, k+1 equal */
        uint64_t five = same & same << 1 & same << 2 & same << 3; /* k .. k+4 equal */
        five &= starts ? ~0ull << (64u - starts) : 0u;
        if (five == 0) {
            if (real <= 64u)
                return; /* the region's end: no more */
            /* none here: the next window overlaps this one by 4 bits */
            p += 60u - lead;
            lead = 0;
            continue;
        }
        unsigned k = (unsigned)__builtin_clzll(five);  /* first run of five begins at k */
        uint32_t last = p + k + 4u - lead; /* the region's index of its fifth bit */
        if (last + 1u == w->n && !after_last)
            return;
        if (last < split)
            (*early)++;
        else
            (*late)++;
        stuff = (unsigned)((x >> (63u - k)) & 1u) ^ 1u;
        lead = 1;
        p = last + 1u;
    }
}

uint16_t canbits_crc15(const uint8_t *bits, size_t n)
{
    uint16_t crc = 0;
    for (size_t i = 0; i < n; i++)
        crc = crc15_step(crc, bits[i] != 0u);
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

/* One pass over the frame's fields in the order they go on the wire (ISO
 * 11898-1): kept in one piece so that it reads like the frame format. */
int canbits_frame(const struct canfd_frame *f, int is_fd, struct canbits *out)
{
    struct wire w;
    uint32_t id = f->can_id;
    int eff = (id & CAN_EFF_FLAG) != 0;
    int rtr = (id & CAN_RTR_FLAG) != 0;
    uint8_t len = f->len;
    unsigned dlc;

    memset(out, 0, sizeof(*out));
    memset(&w, 0, sizeof(w));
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

    put(&w, 0, 1); /* SOF, dominant */
    if (eff) {
        put(&w, (id >> 18) & 0x7FFu, 11); /* base identifier */
        put(&w, 1, 1);                    /* SRR, recessive */
        put(&w, 1, 1);                    /* IDE, recessive */
        put(&w, id & 0x3FFFFu, 18);       /* identifier extension */
    } else {
        put(&w, id & CAN_SFF_MASK, 11);
    }

    if (!is_fd) {
        put(&w, rtr ? 1u : 0u, 1);   /* RTR */
        put(&w, 0, 2);               /* extended: r1, r0; base: IDE (dominant), r0 */
        put(&w, dlc, 4);
        if (!rtr)
            for (unsigned i = 0; i < len; i++)
                put(&w, f->data[i], 8);
        uint16_t crc = region_crc(&w);
        put(&w, crc, 15);
        uint32_t st, unused;
        count_stuff(&w, 1, w.n, &st, &unused);
        out->crc = crc;
        out->stuff_bits = st;
        out->nominal_bits = w.n + st + CANBITS_TAIL_BITS;
        out->total_bits = out->nominal_bits;
        return 0;
    }

    int brs = (f->flags & CANFD_BRS) != 0;
    put(&w, 0, 1);                /* RRS, dominant */
    if (!eff)
        put(&w, 0, 1);            /* IDE, dominant */
    put(&w, 1, 1);                /* FDF, recessive */
    put(&w, 0, 1);                /* res, dominant */
    put(&w, brs ? 1u : 0u, 1);    /* BRS */
    uint32_t brs_at = w.n - 1;
    put(&w, (f->flags & CANFD_ESI) ? 1u : 0u, 1);
    put(&w, dlc, 4);
    for (unsigned i = 0; i < len; i++)
        put(&w, f->data[i], 8);

    uint32_t st_arb, st_data;
    count_stuff(&w, 0, brs_at, &st_arb, &st_data);
    /* stuff count (4) + CRC, with a fixed stuff bit before and every 4 bits */
    uint32_t crc_bits = len > 16 ? 21u : 17u;
    uint32_t fixed = 1u + (4u + crc_bits - 1u) / 4u;
    uint32_t crc_field = 4u + crc_bits + fixed;
    uint32_t arb_bits = brs_at + 1u + st_arb;           /* SOF .. BRS */
    uint32_t dat_bits = w.n - brs_at - 1u + st_data + crc_field;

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
