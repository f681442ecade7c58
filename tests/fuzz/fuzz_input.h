/*
 * fuzz_input.h -- reading a fuzzer's input as a sequence of choices.
 *
 * Every harness of tests/fuzz takes its bytes through a cursor: each read
 * takes what it needs and yields 0 once the input is used up, so any input,
 * however short, is a complete, valid run (the harness decides what the
 * bytes mean; the fuzzer learns which bytes matter). Header only.
 */
#ifndef TESTS_FUZZ_INPUT_H
#define TESTS_FUZZ_INPUT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A broken invariant: says which, then aborts (the fuzzer keeps the input). */
static inline void fz_fail(const char *why)
{
    (void)fprintf(stderr, "fuzz: invariant broken: %s\n", why);
    abort();
}

typedef struct fz_in {
    const uint8_t *p;
    size_t n;
} fz_in_t;

static inline int fz_more(const fz_in_t *in) { return in->n > 0u; }

static inline uint8_t fz_u8(fz_in_t *in)
{
    if (in->n == 0u) {
        return 0u;
    }
    in->n--;
    return *in->p++;
}

static inline uint16_t fz_u16(fz_in_t *in)
{
    uint16_t lo = fz_u8(in);
    return (uint16_t)(lo | (uint16_t)(fz_u8(in) << 8));
}

static inline uint32_t fz_u32(fz_in_t *in)
{
    uint32_t lo = fz_u16(in);
    return lo | ((uint32_t)fz_u16(in) << 16);
}

/* Up to cap bytes into out (zeros past the end of the input). One copy, not
 * a read per byte: the fuzzer traces every comparison of the harness too, and
 * a harness that sends messages of hundreds of bytes spent a quarter of its
 * time in the per-byte end-of-input test. */
static inline void fz_bytes(fz_in_t *in, uint8_t *out, size_t cap)
{
    size_t n = cap < in->n ? cap : in->n;
    if (n != 0u) {
        memcpy(out, in->p, n);
        in->p += n;
        in->n -= n;
    }
    if (n < cap) {
        memset(out + n, 0, cap - n);
    }
}

/* One of n choices (n >= 1). */
static inline unsigned fz_pick(fz_in_t *in, unsigned n) { return (unsigned)fz_u8(in) % n; }

#endif /* TESTS_FUZZ_INPUT_H */
