/* co_hb.c -- heartbeat producer and consumers (see co_hb.h). */
#include "co_hb.h"

#include <string.h>

#define COB_HB_BASE 0x700u
_Static_assert(CO_OD_HB_CONSUMERS <= 8u, "co_hb_t.watching holds a bit per slot");

void co_hb_init(co_hb_t *hb, co_od_t *od, const co_tx_t *tx)
{
    memset(hb, 0, sizeof *hb);
    hb->od = od;
    hb->tx = tx;
}

void co_hb_configure(co_hb_t *hb, unsigned slot)
{
    uint32_t v = co_od_get_at(hb->od, 0x1016, (uint8_t)(slot + 1u));
    co_hb_consumer_t *c = &hb->slot[slot];
    c->node_id = (uint8_t)(v >> 16);
    c->time_ms = (uint16_t)v;
    c->active = false;
    c->lost = false;
    hb->watching &= (uint8_t)~(1u << slot);
}

void co_hb_comm_reset(co_hb_t *hb, uint32_t now_us)
{
    for (unsigned i = 0; i < CO_OD_HB_CONSUMERS; i++) {
        co_hb_configure(hb, i);
    }
    hb->last_tx_us = now_us;
}

void co_hb_bootup(co_hb_t *hb, uint32_t now_us)
{
    co_frame_t f = {.id = COB_HB_BASE + hb->od->node_id, .len = 1, .data = {0}};
    co_tx_send(hb->tx, &f);
    hb->last_tx_us = now_us;
}

uint32_t co_hb_check_write(const co_hb_t *hb, uint8_t sub, uint32_t v)
{
    uint8_t id = (uint8_t)(v >> 16);
    uint16_t t = (uint16_t)v;
    if ((v >> 24) != 0u || id > 127u) {
        return CO_SDO_AB_VALUE_RANGE;
    }
    if (id == 0u || t == 0u) {
        return 0;
    }
    for (unsigned i = 0; i < CO_OD_HB_CONSUMERS; i++) {
        if (i + 1u != sub && hb->slot[i].node_id == id && hb->slot[i].time_ms != 0u) {
            return CO_SDO_AB_PARAM_INCOMPAT;  /* one node watched twice */
        }
    }
    return 0;
}

bool co_hb_any_lost(const co_hb_t *hb)
{
    for (unsigned i = 0; i < CO_OD_HB_CONSUMERS; i++) {
        if (hb->slot[i].lost) {
            return true;
        }
    }
    return false;
}

unsigned co_hb_rx(co_hb_t *hb, uint8_t from, uint8_t len, uint32_t now_us)
{
    unsigned r = 0;
    for (unsigned i = 0; i < CO_OD_HB_CONSUMERS; i++) {
        co_hb_consumer_t *c = &hb->slot[i];
        if (c->node_id != from || c->time_ms == 0u) {
            continue;
        }
        r |= CO_HB_CONSUMED;
        if (len != 1u) {
            r |= CO_HB_BAD_LEN;
            continue;
        }
        c->active = true;
        hb->watching |= (uint8_t)(1u << i);
        c->last_us = now_us;
        if (c->lost) {
            c->lost = false;
            r |= CO_HB_RESUMED;
        }
    }
    return r;
}

unsigned co_hb_timeouts(co_hb_t *hb, uint32_t now_us)
{
    unsigned lost = 0;
    for (unsigned i = 0, m = hb->watching; m != 0u; i++, m >>= 1) {
        co_hb_consumer_t *c = &hb->slot[i];
        if ((m & 1u) == 0u || c->time_ms == 0u) {
            continue;   /* not active (m: the slots whose c->active is set) */
        }
        if (now_us - c->last_us > (uint32_t)c->time_ms * 1000u) {
            c->active = false;   /* monitoring resumes with the next heartbeat */
            hb->watching &= (uint8_t)~(1u << i);
            c->lost = true;
            lost |= 1u << i;
        }
    }
    return lost;
}

/* The heartbeat co_hb_produce found due. */
void co_hb_send(co_hb_t *hb, co_nmt_state_t nmt, uint32_t now_us)
{
    co_frame_t f = {.id = COB_HB_BASE + hb->od->node_id, .len = 1, .data = {(uint8_t)nmt}};
    co_tx_send(hb->tx, &f);
    hb->last_tx_us = now_us;
}
