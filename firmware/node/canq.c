/* canq.c -- single-producer single-consumer frame queue (see canq.h). */
#include "canq.h"

#include <stddef.h>

fw_err_t canq_init(canq_t *q, fw_can_frame_t *buf, uint32_t cap)
{
    if (q == NULL || buf == NULL || cap == 0u || cap > CANQ_MAX_CAP || (cap & (cap - 1u)) != 0u) {
        return FW_ERR_INVALID;
    }
    q->buf = buf;
    q->mask = cap - 1u;
    atomic_init(&q->head, 0u);
    atomic_init(&q->tail, 0u);
    atomic_init(&q->lost, 0u);
    return FW_OK;
}

bool canq_push(canq_t *q, const fw_can_frame_t *frame)
{
    uint32_t head = (uint32_t)atomic_load_explicit(&q->head, memory_order_relaxed);
    uint32_t tail = (uint32_t)atomic_load_explicit(&q->tail, memory_order_acquire);
    if (head - tail > q->mask) {
        /* Full. The producer is the only writer of lost: no read-modify-write. */
        uint32_t lost = (uint32_t)atomic_load_explicit(&q->lost, memory_order_relaxed);
        atomic_store_explicit(&q->lost, lost + 1u, memory_order_relaxed);
        return false;
    }
    q->buf[head & q->mask] = *frame;
    atomic_store_explicit(&q->head, head + 1u, memory_order_release);
    return true;
}

const fw_can_frame_t *canq_peek(const canq_t *q)
{
    uint32_t tail = (uint32_t)atomic_load_explicit(&q->tail, memory_order_relaxed);
    uint32_t head = (uint32_t)atomic_load_explicit(&q->head, memory_order_acquire);
    return head == tail ? NULL : &q->buf[tail & q->mask];
}

void canq_drop(canq_t *q)
{
    uint32_t tail = (uint32_t)atomic_load_explicit(&q->tail, memory_order_relaxed);
    uint32_t head = (uint32_t)atomic_load_explicit(&q->head, memory_order_acquire);
    if (head != tail) {
        atomic_store_explicit(&q->tail, tail + 1u, memory_order_release);
    }
}

bool canq_pop(canq_t *q, fw_can_frame_t *frame)
{
    const fw_can_frame_t *f = canq_peek(q);
    if (f == NULL) {
        return false;
    }
    *frame = *f;
    canq_drop(q);
    return true;
}

void canq_flush(canq_t *q)
{
    uint32_t head = (uint32_t)atomic_load_explicit(&q->head, memory_order_acquire);
    atomic_store_explicit(&q->tail, head, memory_order_release);
}

uint32_t canq_count(const canq_t *q)
{
    uint32_t tail = (uint32_t)atomic_load_explicit(&q->tail, memory_order_acquire);
    uint32_t head = (uint32_t)atomic_load_explicit(&q->head, memory_order_acquire);
    return head - tail;
}

uint32_t canq_lost(const canq_t *q)
{
    return (uint32_t)atomic_load_explicit(&q->lost, memory_order_relaxed);
}

uint32_t canq_cap(const canq_t *q) { return q->mask + 1u; }
