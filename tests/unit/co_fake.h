/*
 * co_fake.h -- test helpers for the CANopen suites: a fake bus that records
 * every frame a node sends, and an SDO client driven frame by frame.
 * Header-only (static functions), used by tests/unit/test_co_*.c.
 */
#ifndef CO_FAKE_H
#define CO_FAKE_H

#include <check.h>
#include <string.h>

#include "co_node.h"

#define FAKE_MAX 256

typedef struct fake_bus {
    co_frame_t f[FAKE_MAX];
    int n;
    int fail;            /* make the next sends fail */
} fake_bus_t;

static inline fw_err_t fake_send(void *ctx, const co_frame_t *frame)
{
    fake_bus_t *b = ctx;
    if (b->fail > 0) {
        b->fail--;
        return FW_ERR_HAL;
    }
    if (b->n < FAKE_MAX) {
        b->f[b->n++] = *frame;
    }
    return FW_OK;
}

static inline void fake_clear(fake_bus_t *b) { b->n = 0; }

/* Last frame sent with this identifier, or NULL. */
static inline const co_frame_t *fake_last(const fake_bus_t *b, uint32_t id)
{
    for (int i = b->n - 1; i >= 0; i--) {
        if (b->f[i].id == id) {
            return &b->f[i];
        }
    }
    return NULL;
}

static inline int fake_count(const fake_bus_t *b, uint32_t id)
{
    int c = 0;
    for (int i = 0; i < b->n; i++) {
        c += b->f[i].id == id;
    }
    return c;
}

static inline co_frame_t frame8(uint32_t id, uint8_t b0, uint8_t b1, uint8_t b2, uint8_t b3, uint8_t b4,
                         uint8_t b5, uint8_t b6, uint8_t b7)
{
    co_frame_t f = {.id = id, .len = 8, .data = {b0, b1, b2, b3, b4, b5, b6, b7}};
    return f;
}

/* Expedited SDO download of len (1..4) bytes; returns the abort code or 0. */
static inline uint32_t sdo_dl(co_node_t *n, fake_bus_t *b, uint16_t idx, uint8_t sub, uint32_t v,
                       unsigned len, uint32_t now)
{
    uint8_t cs = (uint8_t)(0x23u | ((4u - len) << 2));
    co_frame_t f = frame8(0x600u + n->od.node_id, cs, (uint8_t)idx, (uint8_t)(idx >> 8), sub,
                          (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24));
    fake_clear(b);
    co_node_rx(n, &f, now);
    const co_frame_t *r = fake_last(b, 0x580u + n->od.node_id);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->len, 8);
    ck_assert_uint_eq(r->data[1] | (r->data[2] << 8), idx);
    ck_assert_uint_eq(r->data[3], sub);
    if (r->data[0] == 0x80) {
        return co_od_decode(&r->data[4], 4);
    }
    ck_assert_uint_eq(r->data[0], 0x60);
    return 0;
}

/* Expedited SDO upload; returns the abort code or 0, the value in *v. */
static inline uint32_t sdo_ul(co_node_t *n, fake_bus_t *b, uint16_t idx, uint8_t sub, uint32_t *v,
                       uint32_t now)
{
    co_frame_t f = frame8(0x600u + n->od.node_id, 0x40, (uint8_t)idx, (uint8_t)(idx >> 8), sub,
                          0, 0, 0, 0);
    fake_clear(b);
    co_node_rx(n, &f, now);
    const co_frame_t *r = fake_last(b, 0x580u + n->od.node_id);
    ck_assert_ptr_nonnull(r);
    if (r->data[0] == 0x80) {
        return co_od_decode(&r->data[4], 4);
    }
    ck_assert_uint_eq(r->data[0] & 0xE3u, 0x43u);   /* expedited, size indicated */
    unsigned len = 4u - ((r->data[0] >> 2) & 3u);
    *v = co_od_decode(&r->data[4], len);
    return 0;
}

static inline void nmt(co_node_t *n, uint8_t cs, uint8_t id, uint32_t now)
{
    co_frame_t f = {.id = 0, .len = 2, .data = {cs, id}};
    co_node_rx(n, &f, now);
}

static inline void node_up(co_node_t *n, fake_bus_t *b, uint8_t id, uint8_t kind, const co_app_t *app)
{
    memset(b, 0, sizeof *b);
    co_node_cfg_t cfg = {.node_id = id, .kind = kind, .send = fake_send, .send_ctx = b};
    if (app != NULL) {
        cfg.app = *app;
    }
    ck_assert_int_eq(co_node_init(n, &cfg, 0), CO_OK);
}

/* A node's services without a co_node_t, for the suites that test one
 * alone: the OD of node id, the heartbeat, the EMCY producer (allowed to
 * send) and the object access over them (no application), frames into b. */
typedef struct fake_services {
    co_od_t od;
    co_hb_t hb;
    co_emcy_t emcy;
    co_access_t acc;
    co_tx_t tx;
    uint32_t failed;       /* frames the fake bus refused */
} fake_services_t;

static inline void services_up(fake_services_t *s, fake_bus_t *b, uint8_t id, uint8_t kind,
                               void (*comm_written)(void *ctx, const co_od_entry_t *e))
{
    static const co_app_t no_app = {0};
    memset(b, 0, sizeof *b);
    memset(s, 0, sizeof *s);
    s->tx = (co_tx_t){.send = fake_send, .ctx = b, .failed = &s->failed};
    co_od_reset(&s->od, kind, id, 0x0000u, 0xFFFFu);
    co_hb_init(&s->hb, &s->od, &s->tx);
    co_emcy_init(&s->emcy, &s->od, &s->tx);
    s->emcy.may_send = true;
    co_access_init(&s->acc, &s->od, &s->hb, &no_app, NULL, comm_written, NULL);
}

#endif /* CO_FAKE_H */
