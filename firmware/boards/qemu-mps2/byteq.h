/*
 * byteq.h -- a queue of bytes between two contexts of the qemu board: one
 * producer, one consumer, lock-free (C11 atomics, 32-bit loads and stores:
 * no interrupt masking on a Cortex-M4F), the caller's storage, a power of
 * two. The producer publishes whole lines at once (byteq_put_all), so the
 * consumer never sees half a line.
 */
#ifndef QEMU_MPS2_BYTEQ_H
#define QEMU_MPS2_BYTEQ_H

#include <stdint.h> /* before stdatomic.h: newlib's needs its types */
#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>

typedef struct byteq {
    uint8_t *buf;
    uint32_t mask;               /* capacity - 1 */
    atomic_uint_least32_t head;  /* bytes put (free-running); producer writes */
    atomic_uint_least32_t tail;  /* bytes taken (free-running); consumer writes */
} byteq_t;

/* cap a power of two; before either side starts. */
void byteq_init(byteq_t *q, uint8_t *buf, uint32_t cap);

/* Producer: all n bytes, or none when they do not fit (false). */
bool byteq_put_all(byteq_t *q, const void *bytes, size_t n);

/* Consumer: the next byte without taking it; false when empty. */
bool byteq_peek(byteq_t *q, uint8_t *byte);
/* Consumer: takes the byte byteq_peek showed. */
void byteq_drop(byteq_t *q);

#endif
