/* co_lss.c -- the LSS slave, CiA 305 (see co_lss.h). */
#include "co_lss.h"

#include <string.h>

#define FS_RESET 0x80u            /* fast scan: bit checked 0x80 restarts the scan */

static const uint32_t kind_nodes[CO_OD_KINDS] = CO_OD_KIND_NODE_MASKS;

void co_lss_init(co_lss_t *l, const co_od_t *od, const co_tx_t *tx, co_lss_store_fn store,
                 void *store_ctx)
{
    memset(l, 0, sizeof *l);
    l->od = od;
    l->tx = tx;
    l->store = store;
    l->store_ctx = store_ctx;
    for (uint8_t i = 0; i < 4u; i++) {
        l->addr[i] = co_od_get_at(od, 0x1018u, (uint8_t)(i + 1u));
    }
    l->pending_id = od->node_id;
}

bool co_lss_id_ok(const co_lss_t *l, uint8_t id)
{
    return id < 32u && l->od->kind < CO_OD_KINDS && ((kind_nodes[l->od->kind] >> id) & 1u) != 0u;
}

/* ---- answers -------------------------------------------------------------------- */
static void answer(const co_lss_t *l, uint8_t cs, uint8_t b1, uint32_t u32)
{
    co_frame_t f = {.id = CO_LSS_COB_TX, .len = 8, .data = {cs}};
    if (cs >= CO_LSS_INQ_VENDOR && cs <= CO_LSS_INQ_SERIAL) {
        f.data[1] = (uint8_t)u32;
        f.data[2] = (uint8_t)(u32 >> 8);
        f.data[3] = (uint8_t)(u32 >> 16);
        f.data[4] = (uint8_t)(u32 >> 24);
    } else {
        f.data[1] = b1;
    }
    co_tx_send(l->tx, &f);
}

static void enter_state(co_lss_t *l, bool configuration)
{
    l->configuration = configuration;
    l->selective = 0;
    l->fs_pos = 0;
}

/* ---- configuration state: configure, activate, store, inquire --------------------- */
static void configure(co_lss_t *l, const uint8_t d[8])
{
    switch (d[0]) {
    case CO_LSS_CONF_NODE_ID:
        if (co_lss_id_ok(l, d[1])) {
            l->pending_id = d[1];
            answer(l, d[0], CO_LSS_OK, 0);
        } else {
            answer(l, d[0], CO_LSS_ERR_RANGE, 0);   /* 0xFF too: never unconfigured */
        }
        break;
    case CO_LSS_CONF_BIT_TIMING:
        if (d[1] == 0u && d[2] < 16u && ((CO_OD_LSS_BIT_TIMINGS >> d[2]) & 1u) != 0u) {
            l->pending_bt = d[2];
            answer(l, d[0], CO_LSS_OK, 0);
        } else {
            answer(l, d[0], CO_LSS_ERR_RANGE, 0);
        }
        break;
    case CO_LSS_ACTIVATE_BIT_TIMING:
        l->active_bt = l->pending_bt;        /* nothing to switch: see co_lss.h */
        break;
    case CO_LSS_STORE:
        if (l->store == NULL) {
            answer(l, d[0], CO_LSS_ERR_RANGE, 0);
        } else if (l->store(l->store_ctx, l->pending_id, l->pending_bt) < 0) {
            answer(l, d[0], CO_LSS_ERR_MEDIA, 0);
        } else {
            answer(l, d[0], CO_LSS_OK, 0);
        }
        break;
    case CO_LSS_INQ_NODE_ID:
        answer(l, d[0], l->od->node_id, 0);
        break;
    default:                                 /* inquire identity */
        answer(l, d[0], 0, l->addr[d[0] - CO_LSS_INQ_VENDOR]);
        break;
    }
}

/* ---- waiting state: switch state selective, fast scan ------------------------------ */
static void selective(co_lss_t *l, uint8_t cs, uint32_t v)
{
    uint8_t part = (uint8_t)(cs - CO_LSS_SEL_VENDOR);
    bool in_order = part == 0u || l->selective == part;
    l->selective = (in_order && v == l->addr[part]) ? (uint8_t)(part + 1u) : 0u;
    if (l->selective == 4u) {
        enter_state(l, true);
        answer(l, CO_LSS_SEL_ANSWER, 0, 0);
    }
}

static void fast_scan(co_lss_t *l, const uint8_t d[8], uint32_t id_number)
{
    uint8_t bit = d[5], sub = d[6], next = d[7];
    if (bit == FS_RESET) {
        l->fs_pos = 0;
        answer(l, CO_LSS_IDENT_ANSWER, 0, 0);
        return;
    }
    if (bit > 31u || sub > 3u || next > 3u) {
        l->cnt.bad_arg++;
        return;
    }
    uint32_t mask = 0xFFFFFFFFu << bit;      /* the bits bit..31 are compared */
    if (sub != l->fs_pos || ((id_number ^ l->addr[sub]) & mask) != 0u) {
        return;                              /* not this node (or no longer in the scan) */
    }
    answer(l, CO_LSS_IDENT_ANSWER, 0, 0);
    if (bit == 0u) {
        l->fs_pos = next;
        if (next < sub) {                    /* all four parts matched: found */
            enter_state(l, true);
        }
    }
}

/* ---- identify remote slave (either state) ----------------------------------------- */
static void identify(co_lss_t *l, uint8_t cs, uint32_t v)
{
    uint8_t step = (uint8_t)(cs - CO_LSS_IDENT_VENDOR);  /* 0..5 */
    uint32_t a = l->addr[step < 2u ? step : 2u + (step - 2u) / 2u];
    bool match = step < 2u ? a == v : (step % 2u == 0u ? a >= v : a <= v);
    bool in_order = step == 0u || l->identify == step;
    l->identify = (in_order && match) ? (uint8_t)(step + 1u) : 0u;
    if (l->identify == 6u) {
        l->identify = 0;
        answer(l, CO_LSS_IDENT_ANSWER, 0, 0);
    }
}

/* ---- dispatch ----------------------------------------------------------------------- */
static bool is_config_cs(uint8_t cs)
{
    return cs == CO_LSS_CONF_NODE_ID || cs == CO_LSS_CONF_BIT_TIMING ||
           cs == CO_LSS_ACTIVATE_BIT_TIMING || cs == CO_LSS_STORE ||
           (cs >= CO_LSS_INQ_VENDOR && cs <= CO_LSS_INQ_NODE_ID);
}

void co_lss_rx(co_lss_t *l, const co_frame_t *f)
{
    if (f->len != 8u) {
        l->cnt.bad_len++;
        return;
    }
    const uint8_t *d = f->data;
    uint8_t cs = d[0];
    uint32_t v = co_od_decode(&d[1], 4);
    if (cs == CO_LSS_SWITCH_GLOBAL) {
        if (d[1] > 1u) {
            l->cnt.bad_arg++;
        } else {
            enter_state(l, d[1] == 1u);
        }
    } else if (is_config_cs(cs)) {
        if (l->configuration) {
            configure(l, d);
        } else {
            l->cnt.not_for_us++;
        }
    } else if ((cs >= CO_LSS_SEL_VENDOR && cs <= CO_LSS_SEL_SERIAL) || cs == CO_LSS_FAST_SCAN) {
        if (l->configuration) {
            l->cnt.not_for_us++;
        } else if (cs == CO_LSS_FAST_SCAN) {
            fast_scan(l, d, v);
        } else {
            selective(l, cs, v);
        }
    } else if (cs >= CO_LSS_IDENT_VENDOR && cs <= CO_LSS_IDENT_SERIAL_HIGH) {
        identify(l, cs, v);
    } else if (cs != CO_LSS_IDENT_NON_CONF) {  /* 0x4C: a JACO2 node is always configured */
        l->cnt.unknown_cs++;
    }
}
