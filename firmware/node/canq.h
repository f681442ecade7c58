/*
 * canq.h -- a queue of CAN frames between two contexts: one producer, one
 * consumer, lock-free (C11 atomics), fixed capacity, no heap.
 *
 * A node has two (node_loop.h): the RX queue, filled by the board's receive
 * interrupt or socket reader and emptied by the node loop; the TX queue,
 * filled by the CANopen stack inside the node loop and drained by the node
 * loop into the board's transmit function.
 *
 *   static fw_can_frame_t rx_buf[64];         // storage: the caller's
 *   canq_t q;
 *   canq_init(&q, rx_buf, 64);                // capacity a power of two
 *   producer (interrupt):  canq_push(&q, &frame);   // false: full, counted
 *   consumer (main loop):  while (canq_pop(&q, &frame)) { ... }
 *
 * Contract. Exactly one context calls the producer functions (canq_push) and
 * exactly one the consumer functions (canq_pop, canq_peek, canq_drop,
 * canq_flush); they may be different contexts (an interrupt and the main
 * loop, a thread and another) and need no lock and no critical section: the
 * producer alone writes `head` and `lost`, the consumer alone writes `tail`;
 * a frame is published by a release store of `head` after it was copied
 * into its slot, and its slot freed by a release store of `tail` after it
 * was copied out. The accessors (canq_count, canq_lost) may be called from
 * either side; their answer may be stale by the frames moving meanwhile.
 * A board with two producers (two receive interrupts of different
 * priorities) gives each its own queue, or serialises its pushes itself.
 * canq_init runs before either side starts. Every function is O(1) but for
 * the copy of one frame (sizeof(fw_can_frame_t) bytes), never blocks, and
 * needs only 32-bit atomic loads and stores (lock-free on a Cortex-M4F: no
 * library call, no interrupt masking).
 *
 * Overflow is never silent: a push into a full queue refuses the frame (the
 * queue keeps the older ones) and counts it in canq_lost().
 */
#ifndef CANQ_H
#define CANQ_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "fw_hal.h"

/* Largest capacity (frames); a capacity must be a power of two up to it. */
#define CANQ_MAX_CAP 0x8000u

typedef struct canq {
    fw_can_frame_t *buf;   /* cap slots, the caller's storage */
    uint32_t mask;         /* cap - 1 */
    atomic_uint_least32_t head;  /* frames pushed (free-running); producer writes */
    atomic_uint_least32_t tail;  /* frames popped (free-running); consumer writes */
    atomic_uint_least32_t lost;  /* pushes refused because full; producer writes */
} canq_t;

/* Binds the queue to buf (cap slots), empty, nothing lost. FW_ERR_INVALID
 * (queue untouched) for a NULL argument or a cap that is not a power of two
 * within 1 ... CANQ_MAX_CAP. */
fw_err_t canq_init(canq_t *q, fw_can_frame_t *buf, uint32_t cap);

/* Producer. Copies the frame in: true, or false when the queue is full (the
 * frame is refused and counted in canq_lost). May run in an interrupt. */
bool canq_push(canq_t *q, const fw_can_frame_t *frame);

/* Consumer. Copies the oldest frame out and removes it: true, or false when
 * the queue is empty (*frame untouched). */
bool canq_pop(canq_t *q, fw_can_frame_t *frame);

/* Consumer. The oldest frame in place (valid until canq_drop), or NULL when
 * empty; canq_drop removes it (no-op when empty). For a consumer that keeps
 * a frame queued when it cannot pass it on. */
const fw_can_frame_t *canq_peek(const canq_t *q);
void canq_drop(canq_t *q);

/* Consumer. Removes every frame (a transceiver cut off the bus). */
void canq_flush(canq_t *q);

/* Either side. Frames queued now; frames refused since canq_init (wraps at
 * 2^32). */
uint32_t canq_count(const canq_t *q);
uint32_t canq_lost(const canq_t *q);
/* The capacity given to canq_init. */
uint32_t canq_cap(const canq_t *q);

#endif /* CANQ_H */
