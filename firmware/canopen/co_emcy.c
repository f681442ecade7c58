/* co_emcy.c -- the EMCY producer (see co_emcy.h). */
#include "co_emcy.h"

#include <string.h>

void co_emcy_init(co_emcy_t *e, co_od_t *od, const co_tx_t *tx)
{
    memset(e, 0, sizeof *e);
    e->od = od;
    e->tx = tx;
}

void co_emcy_comm_reset(co_emcy_t *e)
{
    e->q_head = 0;
    e->q_len = 0;
    e->sent_once = false;
    e->od->ram.error_register = co_emcy_register(e);
}

void co_emcy_node_reset(co_emcy_t *e) { e->n_active = 0; }

uint8_t co_emcy_register(const co_emcy_t *e)
{
    uint8_t er = 0;
    for (unsigned i = 0; i < e->n_active; i++) {
        er |= e->active[i].er_bits;
    }
    if (e->n_active != 0u) {
        er |= 0x01u;
    }
    return er;
}

static void emcy_queue(co_emcy_t *e, uint16_t code, uint8_t er, uint8_t mfr)
{
    if (e->q_len >= CO_CFG_EMCY_QUEUE) {
        e->dropped++;
        return;
    }
    co_emcy_frame_t *q = &e->queue[(e->q_head + e->q_len) % CO_CFG_EMCY_QUEUE];
    q->code = code;
    q->er = er;
    memset(q->mfr, 0, sizeof q->mfr);
    q->mfr[0] = mfr;
    e->q_len++;
}

void co_emcy_send_queued(co_emcy_t *e)
{
    uint32_t cob = e->od->ram.cob_id_emcy;
    if ((cob & 0x80000000u) != 0u) {
        e->q_len = 0;   /* EMCY not valid: nothing is sent */
        return;
    }
    if (!e->may_send) {
        return;
    }
    uint32_t inhibit_us = (uint32_t)e->od->ram.emcy_inhibit_100us * 100u;
    while (e->q_len != 0u) {
        if (e->sent_once && e->now_us - e->last_tx_us < inhibit_us) {
            return;
        }
        const co_emcy_frame_t *q = &e->queue[e->q_head];
        co_frame_t f = {.id = cob & 0x7FFu, .len = 8,
                        .data = {(uint8_t)q->code, (uint8_t)(q->code >> 8), q->er, q->mfr[0],
                                 q->mfr[1], q->mfr[2], q->mfr[3], q->mfr[4]}};
        co_tx_send(e->tx, &f);
        e->last_tx_us = e->now_us;
        e->sent_once = true;
        e->q_head = (uint8_t)((e->q_head + 1u) % CO_CFG_EMCY_QUEUE);
        e->q_len--;
    }
}

co_err_t co_emcy_raise(co_emcy_t *e, uint16_t code, uint8_t er_bits, uint8_t mfr_code)
{
    if (co_emcy_active(e, code)) {
        return CO_OK;
    }
    co_err_t rc = CO_OK;
    if (e->n_active < CO_CFG_EMCY_ACTIVE) {
        e->active[e->n_active].code = code;
        e->active[e->n_active].er_bits = er_bits;
        e->n_active++;
    } else {
        rc = CO_ERR_FULL;
        e->dropped++;
    }
    /* History 0x1003: newest in sub 1. */
    co_od_ram_t *r = &e->od->ram;
    for (unsigned i = CO_OD_ERROR_HISTORY - 1u; i > 0u; i--) {
        r->error_field[i] = r->error_field[i - 1u];
    }
    r->error_field[0] = (uint32_t)code | ((uint32_t)mfr_code << 16);
    if (r->error_count < CO_OD_ERROR_HISTORY) {
        r->error_count++;
    }
    uint8_t er = co_emcy_register(e);
    if (rc != CO_OK) {
        er |= (uint8_t)(er_bits | 0x01u);
    }
    r->error_register = er;
    emcy_queue(e, code, er, mfr_code);
    co_emcy_process(e);
    return rc;
}

void co_emcy_clear_active(co_emcy_t *e, uint16_t code)
{
    for (unsigned i = 0; i < e->n_active; i++) {
        if (e->active[i].code == code) {
            e->active[i] = e->active[e->n_active - 1u];
            e->n_active--;
            uint8_t er = co_emcy_register(e);
            e->od->ram.error_register = er;
            emcy_queue(e, CO_EMCY_NONE, er, 0);
            co_emcy_process(e);
            return;
        }
    }
}
