/*
 * co_emcy.h -- the EMCY producer of a CiA 301 node: the list of active errors,
 * the error register 0x1001, the history 0x1003 and the EMCY frames, queued
 * for the inhibit time 0x1015 and sent on the COB-ID 0x1014.
 *
 * One co_emcy_t per node, inside its co_node_t (node->emcy); it holds only
 * what EMCY needs: the node's objects (read: 0x1014, 0x1015; written: 0x1001,
 * 0x1003), the node's way out, and whether the NMT state lets it send (not in
 * stopped nor boot-up; the node sets may_send and now_us with every change
 * and call). Not re-entrant; no heap; O(CO_CFG_EMCY_ACTIVE) per call.
 */
#ifndef CO_EMCY_H
#define CO_EMCY_H

#include <stdbool.h>
#include <stdint.h>

#include "co_od.h"
#include "co_types.h"

#ifndef CO_CFG_EMCY_ACTIVE
#define CO_CFG_EMCY_ACTIVE 8u           /* errors active at once */
#endif
#ifndef CO_CFG_EMCY_QUEUE
#define CO_CFG_EMCY_QUEUE 8u            /* EMCY frames waiting for the inhibit time */
#endif

typedef struct co_emcy_error {
    uint16_t code;
    uint8_t er_bits;
} co_emcy_error_t;

typedef struct co_emcy_frame {
    uint16_t code;
    uint8_t er;
    uint8_t mfr[5];
} co_emcy_frame_t;

typedef struct co_emcy {
    co_od_t *od;
    const co_tx_t *tx;
    bool may_send;          /* the NMT state allows EMCY (set by the node) */
    uint32_t now_us;        /* time of the node's last call (set by the node) */
    co_emcy_error_t active[CO_CFG_EMCY_ACTIVE];
    uint8_t n_active;
    co_emcy_frame_t queue[CO_CFG_EMCY_QUEUE];
    uint8_t q_head, q_len;
    uint32_t last_tx_us;
    bool sent_once;
    uint32_t dropped;       /* errors or frames with no room (never silent) */
} co_emcy_t;

/* Binds the producer to the node's objects and way out; nothing active,
 * nothing queued. */
void co_emcy_init(co_emcy_t *e, co_od_t *od, const co_tx_t *tx);

/* Communication reset: the queue emptied, the inhibit time restarted, 0x1001
 * from the errors still active. */
void co_emcy_comm_reset(co_emcy_t *e);

/* Node reset: the active errors forgotten (before the objects' reset). */
void co_emcy_node_reset(co_emcy_t *e);

/* Sends what the queue holds and the inhibit time allows (at e->now_us). */
void co_emcy_send_queued(co_emcy_t *e);
static inline void co_emcy_process(co_emcy_t *e)
{
    if (e->q_len != 0u) {   /* nothing queued: the usual tick, no call */
        co_emcy_send_queued(e);
    }
}

/* An error appears: when not already active, it is added to the active list
 * and to 0x1003, the error register is updated and an EMCY frame
 * [code, 0x1001, mfr_code, 0, 0, 0, 0] is queued. CO_ERR_FULL when the active
 * list is full (the EMCY is still sent; the error register still shows it). */
co_err_t co_emcy_raise(co_emcy_t *e, uint16_t code, uint8_t er_bits, uint8_t mfr_code);
/* An error disappears: removed from the active list, the error register
 * recomputed and EMCY 0x0000 queued with it. No-op when it was not active. */
void co_emcy_clear_active(co_emcy_t *e, uint16_t code);
static inline void co_emcy_clear(co_emcy_t *e, uint16_t code)
{
    if (e->n_active != 0u) {   /* none active: the usual case, no call */
        co_emcy_clear_active(e, code);
    }
}
/* Whether any error is active (none: co_emcy_clear has nothing to do). */
static inline bool co_emcy_any(const co_emcy_t *e) { return e->n_active != 0u; }
static inline bool co_emcy_active(const co_emcy_t *e, uint16_t code)
{
    for (unsigned i = 0; i < e->n_active; i++) {   /* none active: the usual case */
        if (e->active[i].code == code) {
            return true;
        }
    }
    return false;
}
/* The error register: OR of the active errors' bits, bit 0 when any. */
uint8_t co_emcy_register(const co_emcy_t *e);

#endif /* CO_EMCY_H */
