/* byteq.c -- see byteq.h. */
#include "byteq.h"

void byteq_init(byteq_t *q, uint8_t *buf, uint32_t cap)
{
    q->buf = buf;
    q->mask = cap - 1u;
    atomic_init(&q->head, 0u);
    atomic_init(&q->tail, 0u);
}

bool byteq_put_all(byteq_t *q, const void *bytes, size_t n)
{
    const uint32_t head = atomic_load_explicit(&q->head, memory_order_relaxed);
    const uint32_t tail = atomic_load_explicit(&q->tail, memory_order_acquire);
    if ((uint32_t)(q->mask + 1u) - (uint32_t)(head - tail) < n) {
        return false;
    }
    const uint8_t *b = bytes;
    for (size_t i = 0; i < n; i++) {
        q->buf[(head + (uint32_t)i) & q->mask] = b[i];
    }
    atomic_store_explicit(&q->head, head + (uint32_t)n, memory_order_release);
    return true;
}

bool byteq_peek(byteq_t *q, uint8_t *byte)
{
    const uint32_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
    if (atomic_load_explicit(&q->head, memory_order_acquire) == tail) {
        return false;
    }
    *byte = q->buf[tail & q->mask];
    return true;
}

void byteq_drop(byteq_t *q)
{
    const uint32_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
    atomic_store_explicit(&q->tail, tail + 1u, memory_order_release);
}
