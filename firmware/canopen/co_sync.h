/*
 * co_sync.h -- the SYNC consumer of a CiA 301 node: frames on the COB-ID of
 * 0x1005 (no data or a counter byte) tell the PDOs (co_pdo_sync) and, through
 * the node, the application (CO_EV_SYNC).
 *
 * One co_sync_t per node, inside its co_node_t (node->sync); it holds only
 * the node's objects (read: 0x1005), the PDOs it tells and its counter. Not
 * re-entrant; no heap.
 */
#ifndef CO_SYNC_H
#define CO_SYNC_H

#include <stdbool.h>
#include <stdint.h>

#include "co_od.h"
#include "co_pdo.h"
#include "co_types.h"

typedef struct co_sync {
    const co_od_t *od;
    co_pdo_t *pdo;
    uint32_t bad_len;      /* longer than the counter byte: ignored */
} co_sync_t;

void co_sync_init(co_sync_t *s, const co_od_t *od, co_pdo_t *pdo);

/* Whether identifier id is the SYNC's (0x1005 bits 0-10). */
static inline bool co_sync_is(const co_sync_t *s, uint32_t id)
{
    return id == (s->od->ram.cob_id_sync & 0x7FFu);
}

/* A frame on the SYNC's identifier at now_us. When operational, the PDOs
 * are told and true is returned (the node then tells the application); a
 * frame of more than one byte is counted and ignored. Its counter byte goes
 * to the PDOs when 0x1019 is 2..240 (else a SYNC with or without one is the
 * same SYNC: a master that sends counters nobody configured loses nothing). */
static inline bool co_sync_rx(co_sync_t *s, const co_frame_t *frame, bool operational,
                              uint32_t now_us)
{
    if (frame->len > 1u) {
        s->bad_len++;
        return false;
    }
    if (!operational) {
        return false;
    }
    /* the counter, when the node expects one (0x1019 2..240) and it came */
    uint8_t counter = (frame->len == 1u && s->od->ram.sync_overflow >= 2u) ? frame->data[0] : 0u;
    co_pdo_sync(s->pdo, counter, now_us);
    return true;
}

#endif /* CO_SYNC_H */
