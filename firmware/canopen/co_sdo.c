/* co_sdo.c -- SDO server: expedited and segmented upload and download, every
 * error answered with its CiA 301 abort code (see co_sdo.h). */
#include "co_sdo.h"

#include <string.h>

_Static_assert(CO_OD_MAX_STRING <= CO_CFG_SDO_BUF, "CO_CFG_SDO_BUF must hold the longest string");

/* Command specifiers (bits 5-7 of byte 0). */
#define CCS_DL_SEGMENT   0u
#define CCS_DL_INITIATE  1u
#define CCS_UL_INITIATE  2u
#define CCS_UL_SEGMENT   3u
#define CCS_ABORT        4u

void co_sdo_init(co_sdo_t *s, co_access_t *access, const co_tx_t *tx, uint8_t node_id)
{
    memset(s, 0, sizeof *s);
    s->access = access;
    s->tx = tx;
    s->cob_tx = 0x580u + node_id;
}

void co_sdo_set_node_id(co_sdo_t *s, uint8_t node_id) { s->cob_tx = 0x580u + node_id; }

void co_sdo_reset(co_sdo_t *s) { s->state = CO_SDO_IDLE; }

static void sdo_send(co_sdo_t *s, const uint8_t d[8])
{
    co_frame_t f = {.id = s->cob_tx, .len = 8};
    memcpy(f.data, d, 8);
    co_tx_send(s->tx, &f);
}

static void sdo_abort(co_sdo_t *s, uint16_t index, uint8_t sub, uint32_t code)
{
    uint8_t d[8] = {0x80, (uint8_t)index, (uint8_t)(index >> 8), sub,
                    (uint8_t)code, (uint8_t)(code >> 8), (uint8_t)(code >> 16),
                    (uint8_t)(code >> 24)};
    sdo_send(s, d);
    s->cnt.aborts++;
    s->state = CO_SDO_IDLE;
}

static const co_od_entry_t *lookup(co_sdo_t *s, uint16_t index, uint8_t sub)
{
    uint32_t ab = 0;
    const co_od_entry_t *e = co_od_find(index, sub, &ab);
    if (e == NULL) {
        sdo_abort(s, index, sub, ab);
    }
    return e;
}

static void download_initiate(co_sdo_t *s, const uint8_t *d, uint16_t index, uint8_t sub,
                              uint32_t now_us)
{
    const co_od_entry_t *e = lookup(s, index, sub);
    if (e == NULL) {
        return;
    }
    if ((e->attr & CO_OD_ATTR_W) == 0u) {
        sdo_abort(s, index, sub, CO_SDO_AB_READ_ONLY);
        return;
    }
    bool expedited = (d[0] & 0x02u) != 0u;
    bool size_given = (d[0] & 0x01u) != 0u;
    if (expedited) {
        size_t len = size_given ? 4u - ((d[0] >> 2) & 0x03u) : e->size;
        if (!size_given && len > 4u) {
            len = 4u;
        }
        uint32_t ab = co_access_write(s->access, e, &d[4], len);
        if (ab != 0u) {
            sdo_abort(s, index, sub, ab);
            return;
        }
        uint8_t r[8] = {0x60, (uint8_t)index, (uint8_t)(index >> 8), sub, 0, 0, 0, 0};
        sdo_send(s, r);
        return;
    }
    /* Segmented: the size, when given, must fit the object now. */
    uint32_t size = size_given ? co_od_decode(&d[4], 4) : 0u;
    if (size_given && size > e->size) {
        sdo_abort(s, index, sub, CO_SDO_AB_LEN_HIGH);
        return;
    }
    if (size_given && size < e->size) {
        sdo_abort(s, index, sub, CO_SDO_AB_LEN_LOW);
        return;
    }
    s->state = CO_SDO_DOWNLOAD;
    s->entry = e;
    s->index = index;
    s->sub = sub;
    s->toggle = 0;
    s->size = (uint16_t)(size_given ? size : 0u);
    s->pos = 0;
    s->last_us = now_us;
    uint8_t r[8] = {0x60, (uint8_t)index, (uint8_t)(index >> 8), sub, 0, 0, 0, 0};
    sdo_send(s, r);
}

static void download_segment(co_sdo_t *s, const uint8_t *d, uint32_t now_us)
{
    uint8_t t = (uint8_t)((d[0] >> 4) & 1u);
    if (t != s->toggle) {
        sdo_abort(s, s->index, s->sub, CO_SDO_AB_TOGGLE);
        return;
    }
    size_t n = 7u - ((d[0] >> 1) & 0x07u);
    bool last = (d[0] & 0x01u) != 0u;
    if ((size_t)s->pos + n > s->entry->size || (size_t)s->pos + n > CO_CFG_SDO_BUF) {
        sdo_abort(s, s->index, s->sub, CO_SDO_AB_LEN_HIGH);
        return;
    }
    memcpy(&s->buf[s->pos], &d[1], n);
    s->pos = (uint16_t)(s->pos + n);
    s->last_us = now_us;
    if (last) {
        if (s->size != 0u && s->pos != s->size) {
            sdo_abort(s, s->index, s->sub, CO_SDO_AB_TYPE_LEN);
            return;
        }
        uint32_t ab = co_access_write(s->access, s->entry, s->buf, s->pos);
        if (ab != 0u) {
            sdo_abort(s, s->index, s->sub, ab);
            return;
        }
        s->state = CO_SDO_IDLE;
    }
    uint8_t r[8] = {(uint8_t)(0x20u | ((unsigned)t << 4)), 0, 0, 0, 0, 0, 0, 0};
    sdo_send(s, r);
    s->toggle ^= 1u;
}

static void upload_initiate(co_sdo_t *s, uint16_t index, uint8_t sub, uint32_t now_us)
{
    const co_od_entry_t *e = lookup(s, index, sub);
    if (e == NULL) {
        return;
    }
    size_t len = 0;
    uint32_t ab = co_access_read(s->access, e, s->buf, sizeof s->buf, &len);
    if (ab != 0u) {
        sdo_abort(s, index, sub, ab);
        return;
    }
    if (len <= 4u) {
        uint8_t r[8] = {(uint8_t)(0x43u | ((4u - len) << 2)), (uint8_t)index,
                        (uint8_t)(index >> 8), sub, 0, 0, 0, 0};
        memcpy(&r[4], s->buf, len);
        sdo_send(s, r);
        return;
    }
    s->state = CO_SDO_UPLOAD;
    s->entry = e;
    s->index = index;
    s->sub = sub;
    s->toggle = 0;
    s->size = (uint16_t)len;
    s->pos = 0;
    s->last_us = now_us;
    uint8_t r[8] = {0x41, (uint8_t)index, (uint8_t)(index >> 8), sub,
                    (uint8_t)len, (uint8_t)(len >> 8), 0, 0};
    sdo_send(s, r);
}

static void upload_segment(co_sdo_t *s, const uint8_t *d, uint32_t now_us)
{
    uint8_t t = (uint8_t)((d[0] >> 4) & 1u);
    if (t != s->toggle) {
        sdo_abort(s, s->index, s->sub, CO_SDO_AB_TOGGLE);
        return;
    }
    size_t left = (size_t)(s->size - s->pos);
    size_t n = left > 7u ? 7u : left;
    bool last = n == left;
    uint8_t r[8] = {(uint8_t)(((unsigned)t << 4) | ((7u - (unsigned)n) << 1) | (last ? 1u : 0u)), 0, 0, 0, 0, 0, 0, 0};
    memcpy(&r[1], &s->buf[s->pos], n);
    s->pos = (uint16_t)(s->pos + n);
    s->last_us = now_us;
    s->toggle ^= 1u;
    if (last) {
        s->state = CO_SDO_IDLE;
    }
    sdo_send(s, r);
}

void co_sdo_rx(co_sdo_t *s, const co_frame_t *f, uint32_t now_us)
{
    if (f->len != 8u) {
        s->cnt.bad_len++;   /* CiA 301: SDO frames carry 8 bytes */
        return;
    }
    const uint8_t *d = f->data;
    unsigned ccs = d[0] >> 5;
    uint16_t index = (uint16_t)(d[1] | (d[2] << 8));
    uint8_t sub = d[3];

    if (ccs == CCS_ABORT) {
        s->state = CO_SDO_IDLE;    /* the client gave up: nothing is answered */
        return;
    }
    if (s->state == CO_SDO_DOWNLOAD) {
        if (ccs == CCS_DL_SEGMENT) {
            download_segment(s, d, now_us);
        } else {
            s->cnt.interrupted++;
            sdo_abort(s, s->index, s->sub, CO_SDO_AB_COMMAND);
        }
        return;
    }
    if (s->state == CO_SDO_UPLOAD) {
        if (ccs == CCS_UL_SEGMENT) {
            upload_segment(s, d, now_us);
        } else {
            s->cnt.interrupted++;
            sdo_abort(s, s->index, s->sub, CO_SDO_AB_COMMAND);
        }
        return;
    }
    switch (ccs) {
    case CCS_DL_INITIATE: download_initiate(s, d, index, sub, now_us); break;
    case CCS_UL_INITIATE: upload_initiate(s, index, sub, now_us); break;
    default: sdo_abort(s, index, sub, CO_SDO_AB_COMMAND); break;  /* segment out of a transfer, block */
    }
}

/* The transfer co_sdo_process found timed out: aborted. */
void co_sdo_timeout(co_sdo_t *s)
{
    s->cnt.timeouts++;
    sdo_abort(s, s->index, s->sub, CO_SDO_AB_TIMEOUT);
}
