/*
 * co_hb.h -- heartbeat of a CiA 301 node: the producer (0x1017, the boot-up
 * message) and the consumers (0x1016, CO_OD_HB_CONSUMERS slots).
 *
 * One co_hb_t per node, inside its co_node_t (node->hb); it holds only the
 * node's objects (read: 0x1016, 0x1017, the node ID), the node's way out and
 * the slots. It reports what happened and leaves the reactions (EMCY 0x8130,
 * the application's events) to the node: co_hb_rx says whether a watched
 * heartbeat came back, co_hb_timeouts which slots were lost. Not re-entrant;
 * no heap; O(CO_OD_HB_CONSUMERS) per call.
 */
#ifndef CO_HB_H
#define CO_HB_H

#include <stdbool.h>
#include <stdint.h>

#include "co_od.h"
#include "co_types.h"

typedef struct co_hb_consumer {
    uint8_t node_id;       /* 0 = slot unused */
    uint16_t time_ms;
    bool active;           /* a first heartbeat was seen */
    bool lost;
    uint32_t last_us;
} co_hb_consumer_t;

typedef struct co_hb {
    co_od_t *od;
    const co_tx_t *tx;
    co_hb_consumer_t slot[CO_OD_HB_CONSUMERS];
    uint8_t watching;      /* bit i: slot i active (the timeouts look at these only) */
    uint32_t last_tx_us;   /* the producer's last heartbeat */
} co_hb_t;

/* co_hb_rx results (OR-ed). */
#define CO_HB_CONSUMED 0x01u   /* the sender is watched */
#define CO_HB_RESUMED  0x02u   /* ... and its heartbeat came back after a loss */
#define CO_HB_BAD_LEN  0x04u   /* ... but the frame's length is not 1 (ignored) */

/* Binds to the node's objects and way out; every slot unused. */
void co_hb_init(co_hb_t *hb, co_od_t *od, const co_tx_t *tx);

/* Communication reset at now_us: every slot from 0x1016, nothing lost, the
 * producer's timer restarted. */
void co_hb_comm_reset(co_hb_t *hb, uint32_t now_us);

/* Sends the boot-up message (state 0) at now_us. */
void co_hb_bootup(co_hb_t *hb, uint32_t now_us);

/* Slot 0 ... CO_OD_HB_CONSUMERS - 1 from its 0x1016 entry (after a write). */
void co_hb_configure(co_hb_t *hb, unsigned slot);

/* 0 or the SDO abort code of writing v to 0x1016 sub (one node watched twice,
 * an ID outside 1 ... 127, bits 24-31 set). */
uint32_t co_hb_check_write(const co_hb_t *hb, uint8_t sub, uint32_t v);

bool co_hb_any_lost(const co_hb_t *hb);

/* A heartbeat frame of node `from` (1 ... 127) of len bytes at now_us:
 * CO_HB_* bits. */
unsigned co_hb_rx(co_hb_t *hb, uint8_t from, uint8_t len, uint32_t now_us);

/* The consumers' deadlines at now_us: bit i set = slot i lost now (its node
 * ID in hb->slot[i].node_id); monitoring resumes with its next heartbeat. */
unsigned co_hb_timeouts(co_hb_t *hb, uint32_t now_us);

/* The producer at now_us: a heartbeat with state nmt when 0x1017 is due (not
 * in boot-up). Producer's timer restart: hb->last_tx_us = now_us. */
void co_hb_send(co_hb_t *hb, co_nmt_state_t nmt, uint32_t now_us);
static inline void co_hb_produce(co_hb_t *hb, co_nmt_state_t nmt, uint32_t now_us)
{
    uint16_t period = hb->od->ram.producer_hb_ms;
    if (period != 0u && nmt != CO_NMT_BOOTUP &&
        now_us - hb->last_tx_us >= (uint32_t)period * 1000u) {
        co_hb_send(hb, nmt, now_us);
    }
}

#endif /* CO_HB_H */
