/* co_pdo.c -- 4 TPDOs and 4 RPDOs: mapping (checked per CiA 301 when written
 * over SDO), synchronous and event-driven transmission, RPDO deadline
 * monitoring (see co_node.h). */
#include <string.h>

#include "co_internal.h"

#define PDO_INVALID 0x80000000u
#define TPDO_COMM 0x1800u
#define TPDO_MAP  0x1A00u
#define RPDO_COMM 0x1400u
#define RPDO_MAP  0x1600u

static uint32_t get(const co_node_t *node, uint32_t index, uint8_t sub)
{
    return co_od_get_at(&node->od, (uint16_t)index, sub);
}

static bool any_rpdo_timed_out(const co_node_t *node)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        if (node->rpdo[n].timed_out) {
            return true;
        }
    }
    return false;
}

/* Resolves the parameters of one PDO from the OD. */
static void compile(co_node_t *node, bool tx, unsigned n)
{
    co_pdo_cfg_t *c = tx ? &node->tpdo[n].cfg : &node->rpdo[n].cfg;
    uint32_t comm = (tx ? TPDO_COMM : RPDO_COMM) + n;
    uint32_t map = (tx ? TPDO_MAP : RPDO_MAP) + n;
    memset(c, 0, sizeof *c);
    c->cob = get(node, comm, 1);
    c->type = (uint8_t)get(node, comm, 2);
    c->inhibit = tx ? (uint16_t)get(node, comm, 3) : 0u;
    c->event_ms = (uint16_t)get(node, comm, 5);
    uint32_t count = get(node, map, 0);
    size_t len = 0;
    for (uint8_t i = 1; i <= count && i <= CO_OD_PDO_MAX_ENTRIES; i++) {
        uint32_t m = get(node, map, i);
        const co_od_entry_t *e = co_od_find((uint16_t)(m >> 16), (uint8_t)(m >> 8), NULL);
        if (e == NULL || len + e->size > 8u) {
            break;   /* cannot happen after the write checks; an unusable rest is dropped */
        }
        c->map[c->n++] = e;
        len += e->size;
    }
    c->len = (uint8_t)len;
}

void co_pdo_init(co_node_t *node)
{
    memset(node->tpdo, 0, sizeof node->tpdo);
    memset(node->rpdo, 0, sizeof node->rpdo);
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        compile(node, true, n);
        compile(node, false, n);
    }
}

bool co_pdo_rpdo_of(const co_node_t *node, uint32_t id, unsigned *n)
{
    for (unsigned i = 0; i < CO_N_PDO; i++) {
        uint32_t cob = node->rpdo[i].cfg.cob;
        if ((cob & PDO_INVALID) == 0u && (cob & 0x7FFu) == id) {
            *n = i;
            return true;
        }
    }
    return false;
}

void co_pdo_start(co_node_t *node)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        node->tpdo[n].sync_count = 0;
        node->tpdo[n].pending = true;   /* event-driven TPDOs go out on entering operational */
        node->tpdo[n].sent_once = false;
        node->rpdo[n].monitoring = false;
        node->rpdo[n].sync_pending = false;
    }
}

/* Checks one mapping entry value for a TPDO (tx) or RPDO. */
static uint32_t check_map(uint32_t m, bool tx)
{
    uint16_t index = (uint16_t)(m >> 16);
    uint8_t sub = (uint8_t)(m >> 8);
    uint8_t bits = (uint8_t)m;
    const co_od_entry_t *e = co_od_find(index, sub, NULL);
    if (e == NULL) {
        return CO_SDO_AB_NO_OBJECT;
    }
    if ((e->attr & (tx ? CO_OD_ATTR_TPDO : CO_OD_ATTR_RPDO)) == 0u) {
        return CO_SDO_AB_NO_MAP;
    }
    if (bits == 0u || bits != (uint32_t)e->size * 8u) {
        return CO_SDO_AB_PARAM_INCOMPAT;
    }
    return 0;
}

uint32_t co_pdo_check_write(co_node_t *node, const co_od_entry_t *e, uint32_t v)
{
    uint16_t idx = e->index;
    bool comm = (idx >= RPDO_COMM && idx < RPDO_COMM + CO_N_PDO) ||
                (idx >= TPDO_COMM && idx < TPDO_COMM + CO_N_PDO);
    bool mapping = (idx >= RPDO_MAP && idx < RPDO_MAP + CO_N_PDO) ||
                   (idx >= TPDO_MAP && idx < TPDO_MAP + CO_N_PDO);
    bool tx = idx >= TPDO_COMM;
    unsigned n = idx & 0x3u;
    uint32_t cob = get(node, (tx ? TPDO_COMM : RPDO_COMM) + n, 1);
    bool valid = (cob & PDO_INVALID) == 0u;
    if (comm) {
        switch (e->sub) {
        case 1:
            if ((v & 0x3FFFF800u) != 0u) {
                return CO_SDO_AB_VALUE_RANGE;       /* 29-bit IDs are not supported */
            }
            if ((v & PDO_INVALID) == 0u) {
                if (valid && (v & 0x7FFu) != (cob & 0x7FFu)) {
                    return CO_SDO_AB_VALUE_RANGE;   /* set bit 31 before changing the ID */
                }
                if (co_cob_restricted(v & 0x7FFu)) {
                    return CO_SDO_AB_VALUE_RANGE;
                }
            }
            return 0;
        case 2:
            return (v > 240u && v < 254u) ? CO_SDO_AB_VALUE_RANGE : 0u;  /* RTR types too */
        case 3:
            return valid ? CO_SDO_AB_VALUE_RANGE : 0u;  /* inhibit time: PDO not valid only */
        default:
            return 0;
        }
    }
    if (!mapping) {
        return 0;
    }
    if (valid) {
        return CO_SDO_AB_UNSUPPORTED;               /* set bit 31 of the COB-ID first */
    }
    uint32_t map = (tx ? TPDO_MAP : RPDO_MAP) + n;
    if (e->sub == 0u) {
        uint32_t bits = 0;
        for (uint32_t i = 1; i <= v; i++) {
            uint32_t m = get(node, map, (uint8_t)i);
            uint32_t ab = check_map(m, tx);
            if (ab != 0u) {
                return ab;
            }
            bits += m & 0xFFu;
            if (bits > 64u) {
                return CO_SDO_AB_MAP_LEN;
            }
        }
        return 0;
    }
    if (get(node, map, 0) != 0u) {
        return CO_SDO_AB_UNSUPPORTED;               /* write 0 to sub-index 0 first */
    }
    return v == 0u ? 0u : check_map(v, tx);
}

void co_pdo_written(co_node_t *node, const co_od_entry_t *e)
{
    unsigned n = e->index & 0x3u;
    if (e->index >= TPDO_COMM) {
        memset(&node->tpdo[n], 0, sizeof node->tpdo[n]);
        compile(node, true, n);
        node->tpdo[n].pending = true;
    } else {
        bool was = node->rpdo[n].timed_out;
        memset(&node->rpdo[n], 0, sizeof node->rpdo[n]);
        compile(node, false, n);
        if (was && !any_rpdo_timed_out(node)) {
            co_emcy_clear(&node->emcy, CO_EMCY_RPDO_TIMEOUT);
        }
    }
}

static size_t tpdo_pack(co_node_t *node, unsigned n, uint8_t out[8])
{
    const co_pdo_cfg_t *c = &node->tpdo[n].cfg;
    size_t len = 0;
    for (uint8_t i = 0; i < c->n; i++) {
        len += co_od_read(&node->od, c->map[i], &out[len], 8u - len);
    }
    return len;
}

static void tpdo_send(co_node_t *node, unsigned n, const uint8_t *data, size_t len)
{
    co_tpdo_t *t = &node->tpdo[n];
    co_frame_t f = {.id = t->cfg.cob & 0x7FFu, .len = (uint8_t)len};
    memcpy(f.data, data, len);
    co_node_send(node, &f);
    memcpy(t->last, data, len);
    t->last_len = (uint8_t)len;
    t->last_tx_us = node->now_us;
    t->sent_once = true;
    t->pending = false;
}

static void rpdo_apply(co_node_t *node, unsigned n, const uint8_t *data)
{
    /* A copy: the application's hook runs between the two passes. */
    const co_pdo_cfg_t c = node->rpdo[n].cfg;
    uint32_t vals[CO_OD_PDO_MAX_ENTRIES] = {0};
    size_t pos = 0;
    /* All or nothing: every value is checked before any is stored. */
    for (uint8_t i = 0; i < c.n; i++) {
        const co_od_entry_t *e = c.map[i];
        uint32_t v = co_od_decode(&data[pos], e->size);
        pos += e->size;
        uint32_t ab = co_od_check_range(&node->od, e, v);
        if (ab == 0u && node->cfg.app.check_write != NULL && e->index >= 0x2000u) {
            ab = node->cfg.app.check_write(node->cfg.app.ctx, node, e, v);
        }
        if (ab != 0u) {
            node->cnt.rpdo_refused++;
            return;
        }
        vals[i] = v;
    }
    for (uint8_t i = 0; i < c.n; i++) {
        co_od_set(&node->od, c.map[i], vals[i]);
        if (node->cfg.app.written != NULL) {
            node->cfg.app.written(node->cfg.app.ctx, node, c.map[i]);
        }
    }
}

void co_pdo_rx(co_node_t *node, unsigned n, const co_frame_t *f)
{
    co_rpdo_t *r = &node->rpdo[n];
    size_t need = r->cfg.len;
    if (f->len < need) {
        node->cnt.rpdo_short++;
        (void)co_emcy_raise(&node->emcy, CO_EMCY_PDO_LENGTH, CO_EMCY_PDO_LENGTH_ER, (uint8_t)(n + 1u));
        return;   /* not applied: nothing moves */
    }
    if (f->len > need) {
        node->cnt.rpdo_long++;
    }
    co_emcy_clear(&node->emcy, CO_EMCY_PDO_LENGTH);
    r->last_rx_us = node->now_us;
    r->monitoring = true;
    if (r->timed_out) {
        r->timed_out = false;
        if (!any_rpdo_timed_out(node)) {
            co_emcy_clear(&node->emcy, CO_EMCY_RPDO_TIMEOUT);
        }
    }
    if (r->cfg.type <= 240u) {
        memcpy(r->sync_data, f->data, 8);
        r->sync_len = f->len;
        r->sync_pending = true;
    } else {
        rpdo_apply(node, n, f->data);
    }
}

void co_pdo_sync(co_node_t *node)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        co_tpdo_t *t = &node->tpdo[n];
        if ((t->cfg.cob & PDO_INVALID) != 0u) {
            continue;
        }
        uint8_t data[8];
        if (t->cfg.type == 0u) {
            size_t len = tpdo_pack(node, n, data);
            if (!t->sent_once || len != t->last_len || memcmp(data, t->last, len) != 0) {
                tpdo_send(node, n, data, len);
            }
        } else if (t->cfg.type <= 240u) {
            if (++t->sync_count >= t->cfg.type) {
                t->sync_count = 0;
                size_t len = tpdo_pack(node, n, data);
                tpdo_send(node, n, data, len);
            }
        }
    }
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        co_rpdo_t *r = &node->rpdo[n];
        if (r->sync_pending) {
            r->sync_pending = false;
            rpdo_apply(node, n, r->sync_data);
        }
    }
}

void co_pdo_process(co_node_t *node)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        co_tpdo_t *t = &node->tpdo[n];
        if ((t->cfg.cob & PDO_INVALID) != 0u || t->cfg.type < 254u) {
            continue;
        }
        uint8_t data[8];
        size_t len = tpdo_pack(node, n, data);
        uint32_t since = node->now_us - t->last_tx_us;
        uint32_t event_us = (uint32_t)t->cfg.event_ms * 1000u;
        uint32_t inhibit_us = (uint32_t)t->cfg.inhibit * 100u;
        bool changed = !t->sent_once || t->pending || len != t->last_len ||
                       memcmp(data, t->last, len) != 0;
        bool timer = event_us != 0u && since >= event_us;
        if ((changed || timer) && (!t->sent_once || since >= inhibit_us)) {
            tpdo_send(node, n, data, len);
        }
    }
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        co_rpdo_t *r = &node->rpdo[n];
        uint32_t event_us = (uint32_t)r->cfg.event_ms * 1000u;
        if ((r->cfg.cob & PDO_INVALID) != 0u || event_us == 0u || !r->monitoring || r->timed_out) {
            continue;
        }
        if (node->now_us - r->last_rx_us > event_us) {
            r->timed_out = true;
            (void)co_emcy_raise(&node->emcy, CO_EMCY_RPDO_TIMEOUT, CO_EMCY_RPDO_TIMEOUT_ER,
                                (uint8_t)(n + 1u));
            if (node->cfg.app.event != NULL) {
                node->cfg.app.event(node->cfg.app.ctx, node, CO_EV_RPDO_TIMEOUT, n);
            }
        }
    }
}
