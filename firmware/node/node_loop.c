/* node_loop.c -- the node main loop (see node_loop.h). */
#include "node_loop.h"

#include <stddef.h>
#include <string.h>

/* The stack's transmit: into the TX queue; when it is full, drain it into
 * the board first (same context), so that a burst (SDO answers to a queue
 * of requests) loses nothing while the board takes frames. */
static fw_err_t tx_push(void *ctx, const fw_can_frame_t *frame)
{
    node_loop_t *loop = ctx;
    if (canq_count(&loop->txq) >= canq_cap(&loop->txq)) {
        node_loop_tx_drain(loop);
    }
    return canq_push(&loop->txq, frame) ? FW_OK : FW_ERR_HAL;
}

co_err_t node_loop_init(node_loop_t *loop, const node_loop_cfg_t *cfg, uint32_t now_us)
{
    if (loop == NULL || cfg == NULL || cfg->hal == NULL || cfg->hal->can_send == NULL) {
        return CO_ERR_ARG;
    }
    memset(loop, 0, sizeof *loop);
    if (canq_init(&loop->rxq, cfg->rx_buf, cfg->rx_cap) != FW_OK ||
        canq_init(&loop->txq, cfg->tx_buf, cfg->tx_cap) != FW_OK) {
        return CO_ERR_ARG;
    }
    loop->board = *cfg->hal;
    /* The drive sees the board's HAL without CAN: frames reach it from the
     * RX queue and leave it through the TX queue. */
    fw_hal_t hal = *cfg->hal;
    hal.can_send = NULL;
    hal.can_receive = NULL;
    co_err_t rc = co_402_init_tx(&loop->drive, cfg->node_id, &hal, tx_push, loop, now_us);
    if (rc != CO_OK) {
        return rc;
    }
    node_loop_tx_drain(loop);
    return CO_OK;
}

bool node_loop_rx(node_loop_t *loop, const fw_can_frame_t *frame)
{
    return canq_push(&loop->rxq, frame);
}

uint32_t node_loop_rx_free(const node_loop_t *loop)
{
    return canq_cap(&loop->rxq) - canq_count(&loop->rxq);
}

void node_loop_rx_flush(node_loop_t *loop) { canq_flush(&loop->rxq); }

void node_loop_tx_drain(node_loop_t *loop)
{
    const fw_can_frame_t *f;
    while ((f = canq_peek(&loop->txq)) != NULL) {
        fw_err_t rc = loop->board.can_send(loop->board.ctx, f);
        if (rc == FW_ERR_BUSY) {
            loop->cnt.tx_busy++;     /* stays queued, in order, for the next drain */
            return;
        }
        if (rc == FW_OK) {
            loop->cnt.tx_frames++;
        } else {
            loop->cnt.tx_failed++;   /* the controller lost it: counted */
        }
        canq_drop(&loop->txq);
    }
}

/* EMCY 0x8110 while frames are being lost, cleared by a step without loss. */
static void report_overrun(node_loop_t *loop)
{
    uint32_t rx = canq_lost(&loop->rxq);
    uint32_t tx = canq_lost(&loop->txq);
    uint8_t which = 0;
    if (rx != loop->rx_lost_seen) {
        which |= NODE_LOOP_LOST_RX;
    }
    if (tx != loop->tx_lost_seen) {
        which |= NODE_LOOP_LOST_TX;
    }
    loop->rx_lost_seen = rx;
    loop->tx_lost_seen = tx;
    if (which != 0u) {
        /* once per overrun: further losses while it lasts are counted, not
         * sent again (nor put in 0x1003 again when the active list is full) */
        if (!loop->overrun) {
            loop->cnt.overruns++;
            loop->overrun = true;
            (void)co_emcy_raise(&loop->drive.node.emcy, CO_EMCY_CAN_OVERRUN, CO_EMCY_CAN_OVERRUN_ER,
                                which);
        }
    } else if (loop->overrun) {
        loop->overrun = false;
        co_emcy_clear(&loop->drive.node.emcy, CO_EMCY_CAN_OVERRUN);
    }
}

/* The CAN controller's state, where the board knows it, to the node. */
static void watch_controller(node_loop_t *loop, uint32_t now_us)
{
    fw_can_status_t st;
    if (loop->board.can_status == NULL ||
        loop->board.can_status(loop->board.ctx, &st) != FW_OK) {
        return;
    }
    co_node_can_status(&loop->drive.node, &st, now_us);
}

/* What is queued now, to the stack: frames that arrive meanwhile wait. */
static void take_rx(node_loop_t *loop, uint32_t now_us)
{
    fw_can_frame_t f;
    for (uint32_t n = canq_count(&loop->rxq); n > 0u && canq_pop(&loop->rxq, &f); n--) {
        loop->cnt.rx_frames++;
        co_402_rx(&loop->drive, &f, now_us);
    }
}

void node_loop_step(node_loop_t *loop, uint32_t now_us)
{
    report_overrun(loop);
    watch_controller(loop, now_us);
    take_rx(loop, now_us);
    co_402_process(&loop->drive, now_us);
    node_loop_tx_drain(loop);
}

void node_loop_service(node_loop_t *loop, uint32_t now_us)
{
    take_rx(loop, now_us);
    node_loop_tx_drain(loop);
}

uint32_t node_loop_idle_us(const node_loop_t *loop, uint32_t now_us, uint32_t max_us)
{
    const co_402_t *d = &loop->drive;
    co_402_state_t s = co_402_state(d);
    if (co_node_nmt(&d->node) == CO_NMT_OPERATIONAL || fw_actuator_is_enabled(&d->act) ||
        s == CO_402_OPERATION_ENABLED || s == CO_402_QUICK_STOP_ACTIVE ||
        s == CO_402_FAULT_REACTION_ACTIVE || loop->overrun) {
        return 0;
    }
    uint32_t period_us = (uint32_t)d->node.od.ram.producer_hb_ms * 1000u;
    if (period_us != 0u) {
        uint32_t since = now_us - d->node.hb.last_tx_us;
        uint32_t left = since >= period_us ? 0u : period_us - since;
        if (left < max_us) {
            return left;
        }
    }
    return max_us;
}
