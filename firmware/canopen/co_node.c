/* co_node.c -- CiA 301 node: the NMT slave and the wiring of its services
 * (see co_node.h): object access in co_access.c, SDO server in co_sdo.c,
 * PDOs in co_pdo.c, SYNC in co_sync.c, heartbeat in co_hb.c, EMCY in
 * co_emcy.c, LSS in co_lss.c. */
#include "co_node.h"

#include <string.h>

#define COB_NMT       0x000u
#define COB_HB_BASE   0x700u
#define COB_SDO_RX    0x600u

static void comm_written(void *ctx, const co_od_entry_t *e);

static void app_event(co_node_t *node, co_event_t ev, uint32_t arg)
{
    if (node->cfg.app.event != NULL) {
        node->cfg.app.event(node->cfg.app.ctx, node, ev, arg);
    }
}

/* Time and NMT state as the EMCY producer needs them. */
static void set_time(co_node_t *node, uint32_t now_us)
{
    node->now_us = now_us;
    node->emcy.now_us = now_us;
}

static void assign_nmt(co_node_t *node, co_nmt_state_t s)
{
    node->nmt = s;
    node->emcy.may_send = s != CO_NMT_STOPPED && s != CO_NMT_BOOTUP;
}

/* ---- communication reset / boot-up ------------------------------------------ */
static void set_nmt(co_node_t *node, co_nmt_state_t s)
{
    co_nmt_state_t old = node->nmt;
    assign_nmt(node, s);
    if (s == CO_NMT_OPERATIONAL && old != CO_NMT_OPERATIONAL) {
        co_pdo_start(&node->pdo);
    }
    if (s != old) {
        app_event(node, CO_EV_NMT_STATE, (uint32_t)s);
    }
}

static void comm_init(co_node_t *node)
{
    co_sdo_reset(&node->sdo);
    co_pdo_reset(&node->pdo);
    co_hb_comm_reset(&node->hb, node->now_us);
    co_emcy_comm_reset(&node->emcy);
    /* Monitoring starts again with the next heartbeat: a loss seen before a
     * communication reset is over (EMCY 0x0000, sent once pre-operational). */
    co_emcy_clear(&node->emcy, CO_EMCY_HB_LOSS);
}

static void bootup(co_node_t *node)
{
    assign_nmt(node, CO_NMT_BOOTUP);
    comm_init(node);
    co_hb_bootup(&node->hb, node->now_us);
    set_nmt(node, CO_NMT_PRE_OPERATIONAL);
}

co_err_t co_node_init(co_node_t *node, const co_node_cfg_t *cfg, uint32_t now_us)
{
    if (node == NULL || cfg == NULL || cfg->send == NULL || cfg->node_id < 1u ||
        cfg->node_id > 127u || cfg->kind >= CO_OD_KINDS) {
        return CO_ERR_ARG;
    }
    memset(node, 0, sizeof *node);
    node->cfg = *cfg;
    node->tx = (co_tx_t){.send = cfg->send, .ctx = cfg->send_ctx, .failed = &node->cnt.tx_failed};
    co_emcy_init(&node->emcy, &node->od, &node->tx);
    co_hb_init(&node->hb, &node->od, &node->tx);
    co_access_init(&node->access, &node->od, &node->hb, &node->cfg.app, node, comm_written, node);
    co_sdo_init(&node->sdo, &node->access, &node->tx, cfg->node_id);
    co_pdo_init(&node->pdo, &node->od, &node->access, &node->emcy, &node->tx);
    node->access.fd_bus = cfg->fd_bus;
    node->pdo.fd_bus = cfg->fd_bus;
    co_sync_init(&node->sync, &node->od, &node->pdo);
    set_time(node, now_us);
    co_od_reset(&node->od, cfg->kind, cfg->node_id, 0x0000u, 0xFFFFu);
    co_lss_init(&node->lss, &node->od, &node->tx, cfg->app.lss_store, cfg->app.ctx);
    bootup(node);
    return CO_OK;
}

co_nmt_state_t co_node_nmt(const co_node_t *node) { return node->nmt; }

/* A reset: the node ID configured over LSS becomes the node's (CiA 305;
 * before the application hears of the reset, so that it restarts with it),
 * then the objects in [first, last] go back to their factory values for it;
 * the serial number stays the board's (the LSS address). */
static void take_pending_id(co_node_t *node)
{
    uint8_t id = co_lss_pending_id(&node->lss);
    if (id != node->od.node_id) {
        node->od.node_id = id;
        node->cfg.node_id = id;
        co_sdo_set_node_id(&node->sdo, id);
    }
}

static void od_reset(co_node_t *node, uint16_t first, uint16_t last)
{
    co_od_reset(&node->od, node->od.kind, node->od.node_id, first, last);
    (void)co_od_set_at(&node->od, 0x1018u, 4u, node->lss.addr[3]);
}

static void reset_comm(co_node_t *node)
{
    take_pending_id(node);
    app_event(node, CO_EV_RESET_COMM, 0);
    od_reset(node, 0x1000u, 0x1FFFu);
    bootup(node);
}

static void reset_node(co_node_t *node)
{
    take_pending_id(node);
    app_event(node, CO_EV_RESET_NODE, 0);
    co_emcy_node_reset(&node->emcy);
    od_reset(node, 0x0000u, 0xFFFFu);
    bootup(node);
}

/* ---- NMT ----------------------------------------------------------------------- */
static void nmt_rx(co_node_t *node, const co_frame_t *f)
{
    if (f->len != 2u) {
        node->cnt.nmt_bad_len++;
        return;
    }
    if (f->data[1] != 0u && f->data[1] != node->od.node_id) {
        node->cnt.rx_ignored++;
        return;
    }
    switch (f->data[0]) {
    case CO_NMT_CS_START: set_nmt(node, CO_NMT_OPERATIONAL); break;
    case CO_NMT_CS_STOP: set_nmt(node, CO_NMT_STOPPED); break;
    case CO_NMT_CS_PREOP: set_nmt(node, CO_NMT_PRE_OPERATIONAL); break;
    case CO_NMT_CS_RESET_NODE: reset_node(node); break;
    case CO_NMT_CS_RESET_COMM: reset_comm(node); break;
    default: node->cnt.nmt_bad_len++; break;  /* unknown command: counted */
    }
}

/* ---- heartbeat: the reactions to what co_hb reports ------------------------------ */
static void hb_rx(co_node_t *node, const co_frame_t *f)
{
    uint8_t from = (uint8_t)(f->id - COB_HB_BASE);
    unsigned r = co_hb_rx(&node->hb, from, f->len, node->now_us);
    if ((r & CO_HB_CONSUMED) == 0u) {
        node->cnt.rx_ignored++;
    }
    if ((r & CO_HB_BAD_LEN) != 0u) {
        node->cnt.hb_bad_len++;
    }
    if ((r & CO_HB_RESUMED) != 0u) {
        if (!co_hb_any_lost(&node->hb)) {
            co_emcy_clear(&node->emcy, CO_EMCY_HB_LOSS);
        }
        app_event(node, CO_EV_HB_RESUMED, from);
    }
}

static void hb_process(co_node_t *node)
{
    unsigned lost = node->hb.watching != 0u ? co_hb_timeouts(&node->hb, node->now_us) : 0u;
    for (unsigned i = 0; lost != 0u && i < CO_OD_HB_CONSUMERS; i++) {
        if ((lost & (1u << i)) != 0u) {
            uint8_t id = node->hb.slot[i].node_id;
            (void)co_emcy_raise(&node->emcy, CO_EMCY_HB_LOSS, CO_EMCY_HB_LOSS_ER, id);
            app_event(node, CO_EV_HB_LOSS, id);
        }
    }
    co_hb_produce(&node->hb, node->nmt, node->now_us);
}

/* ---- the CAN controller: error passive, bus-off, recovery --------------------------- */

/* A communication error (bus-off): the drive hears it first (it stops and
 * holds), then 0x1029 sub 1 sets the NMT state. */
static void comm_error(co_node_t *node)
{
    app_event(node, CO_EV_BUS_OFF, 0);
    uint8_t behaviour = node->od.ram.error_behaviour_comm;
    if (behaviour == 0u && node->nmt == CO_NMT_OPERATIONAL) {
        set_nmt(node, CO_NMT_PRE_OPERATIONAL);
    } else if (behaviour == 2u) {
        set_nmt(node, CO_NMT_STOPPED);
    }
}

void co_node_can_status(co_node_t *node, const fw_can_status_t *st, uint32_t now_us)
{
    set_time(node, now_us);
    co_node_can_t *c = &node->can;
    if (!c->seen) {
        c->seen = true;
        c->bus_offs = st->bus_off_count;
    }
    uint32_t offs = st->bus_off_count - c->bus_offs;
    bool off_now = st->state == FW_CAN_BUS_OFF;
    if (!c->off && (off_now || offs != 0u)) {
        c->off = true;
        comm_error(node);
    }
    if (c->off && !off_now) {
        c->off = false;
        c->bus_offs = st->bus_off_count;
        c->recoveries++;
        uint8_t n = offs > 255u ? 255u : (offs == 0u ? 1u : (uint8_t)offs);
        (void)co_emcy_raise(&node->emcy, CO_EMCY_BUS_OFF_RECOVERED, CO_EMCY_BUS_OFF_RECOVERED_ER,
                            n);
        co_emcy_clear(&node->emcy, CO_EMCY_BUS_OFF_RECOVERED);
    }
    bool passive = co_emcy_active(&node->emcy, CO_EMCY_CAN_PASSIVE);
    if (st->state == FW_CAN_ERROR_PASSIVE && !passive) {
        uint8_t which = (uint8_t)((st->tec >= FW_CAN_PASSIVE_AT ? 1u : 0u) |
                                  (st->rec >= FW_CAN_PASSIVE_AT ? 2u : 0u));
        (void)co_emcy_raise(&node->emcy, CO_EMCY_CAN_PASSIVE, CO_EMCY_CAN_PASSIVE_ER, which);
    } else if (st->state == FW_CAN_ERROR_ACTIVE && passive) {
        co_emcy_clear(&node->emcy, CO_EMCY_CAN_PASSIVE);
    }
}

/* ---- object access: what a write to a communication object changes ------------------ */
static void comm_written(void *ctx, const co_od_entry_t *e)
{
    co_node_t *node = ctx;
    if (e->index == 0x1003u) {
        co_od_ram_t *r = &node->od.ram;
        r->error_count = 0;
        memset(r->error_field, 0, sizeof r->error_field);
    } else if (e->index == 0x1016u && e->sub >= 1u) {
        co_hb_configure(&node->hb, e->sub - 1u);
        if (!co_hb_any_lost(&node->hb)) {
            co_emcy_clear(&node->emcy, CO_EMCY_HB_LOSS);
        }
    } else if (e->index == 0x1017u) {
        node->hb.last_tx_us = node->now_us;
    } else if (e->index >= 0x1400u && e->index <= 0x1BFFu) {
        co_pdo_written(&node->pdo, e);
    }
}

uint32_t co_node_read(co_node_t *node, const co_od_entry_t *e, uint8_t *buf, size_t cap,
                      size_t *len)
{
    return co_access_read(&node->access, e, buf, cap, len);
}

uint32_t co_node_write(co_node_t *node, const co_od_entry_t *e, const uint8_t *data, size_t len)
{
    return co_access_write(&node->access, e, data, len);
}

/* ---- dispatch ----------------------------------------------------------------------- */
/* A SYNC when operational. */
static void sync_rx(co_node_t *node, const co_frame_t *f, uint32_t now_us)
{
    if (co_sync_rx(&node->sync, f, true, now_us)) {
        app_event(node, CO_EV_SYNC, 0);
    }
}

void co_node_rx(co_node_t *node, const co_frame_t *f, uint32_t now_us)
{
    set_time(node, now_us);
    node->cnt.rx_frames++;
    uint32_t id = f->id;
    if (f->len > (co_frame_is_fd(f) ? CO_FRAME_MAX_LEN : 8u) || id > 0x7FFu) {
        node->cnt.rx_ignored++;
        return;
    }
    if (co_frame_is_fd(f)) {           /* CAN FD: RPDOs only, the rest stays classic */
        unsigned n;
        if (node->nmt == CO_NMT_OPERATIONAL && co_pdo_rpdo_of(&node->pdo, id, &n)) {
            co_pdo_rx(&node->pdo, n, f, now_us);
        } else {
            node->cnt.rx_ignored++;
        }
        return;
    }
    unsigned n;
    if (node->nmt == CO_NMT_OPERATIONAL) {
        /* A cycle's frames first (SYNC, then RPDOs, as below): neither may
         * use the COB-ID of NMT, a heartbeat, LSS or the SDO server (CiA 301
         * restricts them; co_access refuses them for 0x1005 and the PDOs). */
        if (co_sync_is(&node->sync, id)) {
            sync_rx(node, f, now_us);
            return;
        }
        if (co_pdo_rpdo_of(&node->pdo, id, &n)) {
            co_pdo_rx(&node->pdo, n, f, now_us);
            return;
        }
    }
    if (id == COB_NMT) {
        nmt_rx(node, f);
        return;
    }
    if (id >= COB_HB_BASE + 1u && id <= COB_HB_BASE + 127u && id != COB_HB_BASE + node->od.node_id) {
        hb_rx(node, f);
        return;
    }
    if (id == CO_LSS_COB_RX) {         /* LSS: in every NMT state (CiA 305) */
        co_lss_rx(&node->lss, f);
        return;
    }
    if (node->nmt == CO_NMT_STOPPED || node->nmt == CO_NMT_BOOTUP) {
        node->cnt.rx_ignored++;
        return;
    }
    /* pre-operational (operational: SYNC and RPDOs above) */
    if (co_sync_is(&node->sync, id)) {
        (void)co_sync_rx(&node->sync, f, false, now_us);   /* a long one counted */
        return;
    }
    if (id == COB_SDO_RX + node->od.node_id) {
        co_sdo_rx(&node->sdo, f, now_us);
        return;
    }
    node->cnt.rx_ignored++;
}

void co_node_process(co_node_t *node, uint32_t now_us)
{
    set_time(node, now_us);
    hb_process(node);
    co_sdo_process(&node->sdo, now_us);
    if (node->nmt == CO_NMT_OPERATIONAL) {
        unsigned lost = co_pdo_process(&node->pdo, now_us);
        for (unsigned n = 0; lost != 0u; n++, lost >>= 1) {
            if ((lost & 1u) != 0u) {
                app_event(node, CO_EV_RPDO_TIMEOUT, n);
            }
        }
    }
    co_emcy_process(&node->emcy);
}
