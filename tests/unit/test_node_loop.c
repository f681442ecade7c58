/* test_node_loop.c -- the node main loop (firmware/node/node_loop.h): a frame
 * pushed into the RX queue reaches the stack, a TPDO reaches the board's
 * transmit, a board that is busy keeps frames queued in order, and frames
 * lost by either queue are counted and reported as EMCY 0x8110. */
#include <check.h>
#include <string.h>

#include "support/fake_hal.h"
#include "node_loop.h"
#include "unit.h"

#define ID 4u
#define RXN 8u
#define TXN 8u

typedef struct board {
    fake_hal_t fake;             /* first: the HAL's ctx is the board */
    fw_can_frame_t sent[512];
    int n_sent;
    int busy;                    /* can_send answers FW_ERR_BUSY while > 0 */
    bool fail;                   /* can_send answers FW_ERR_HAL */
} board_t;

static board_t b;
static node_loop_t loop;
static fw_can_frame_t rx_buf[RXN], tx_buf[TXN];
static uint32_t now;

static fw_err_t b_send(void *ctx, const fw_can_frame_t *f)
{
    board_t *bd = ctx;
    if (bd->busy > 0) {
        return FW_ERR_BUSY;
    }
    if (bd->fail) {
        return FW_ERR_HAL;
    }
    if (bd->n_sent < 512) {
        bd->sent[bd->n_sent++] = *f;
    }
    return FW_OK;
}

static int count_id(uint32_t id)
{
    int c = 0;
    for (int i = 0; i < b.n_sent; i++) {
        c += b.sent[i].id == id;
    }
    return c;
}

static const fw_can_frame_t *last_id(uint32_t id)
{
    for (int i = b.n_sent - 1; i >= 0; i--) {
        if (b.sent[i].id == id) {
            return &b.sent[i];
        }
    }
    return NULL;
}

static fw_can_frame_t frame(uint32_t id, uint8_t len, uint8_t b0, uint8_t b1)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.data[0] = b0;
    f.data[1] = b1;
    return f;
}

static void up(void)
{
    memset(&b, 0, sizeof b);
    fake_hal_init(&b.fake, 0);
    fw_hal_t hal = fake_hal_table(&b.fake, true);
    hal.ctx = &b;
    hal.can_send = b_send;
    now = 1000;
    node_loop_cfg_t cfg = {.node_id = ID, .hal = &hal, .rx_buf = rx_buf, .rx_cap = RXN,
                           .tx_buf = tx_buf, .tx_cap = TXN};
    ck_assert_int_eq(node_loop_init(&loop, &cfg, now), CO_OK);
}

static void step(void)
{
    now += 1000;
    node_loop_step(&loop, now);
}

START_TEST(test_init_refuses)
{
    memset(&b, 0, sizeof b);
    fake_hal_init(&b.fake, 0);
    fw_hal_t hal = fake_hal_table(&b.fake, true);
    node_loop_cfg_t cfg = {.node_id = ID, .hal = &hal, .rx_buf = rx_buf, .rx_cap = RXN,
                           .tx_buf = tx_buf, .tx_cap = TXN};
    ck_assert_int_eq(node_loop_init(&loop, &cfg, 0), CO_ERR_ARG);   /* no can_send */
    hal.can_send = b_send;
    cfg.rx_cap = 3;
    ck_assert_int_eq(node_loop_init(&loop, &cfg, 0), CO_ERR_ARG);   /* not a power of two */
    cfg.rx_cap = RXN;
    cfg.node_id = 10;
    ck_assert_int_eq(node_loop_init(&loop, &cfg, 0), CO_ERR_ARG);
    cfg.node_id = ID;
    ck_assert_int_eq(node_loop_init(&loop, &cfg, 0), CO_OK);
}
END_TEST

START_TEST(test_bootup_reaches_board)
{
    up();
    const fw_can_frame_t *f = last_id(0x700u + ID);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 1);
    ck_assert_uint_eq(f->data[0], 0);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);   /* drained by init */
    ck_assert_uint_eq(loop.cnt.tx_frames, 1);
}
END_TEST

START_TEST(test_frame_in_reaches_stack_tpdo_out_reaches_board)
{
    up();
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_PRE_OPERATIONAL);
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_PRE_OPERATIONAL);  /* not before the step */
    step();
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_OPERATIONAL);
    ck_assert_uint_eq(loop.cnt.rx_frames, 1);
    /* a SYNC in: the synchronous TPDO2 (position, velocity) goes out */
    b.n_sent = 0;
    fw_can_frame_t sync = frame(0x080, 0, 0, 0);
    ck_assert(node_loop_rx(&loop, &sync));
    step();
    ck_assert_int_eq(count_id(0x280u + ID), 1);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);
    /* an SDO upload of 0x1000 is answered through the queue */
    fw_can_frame_t sdo = frame(0x600u + ID, 8, 0x40, 0x00);
    sdo.data[2] = 0x10;
    ck_assert(node_loop_rx(&loop, &sdo));
    step();
    const fw_can_frame_t *r = last_id(0x580u + ID);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->data[0] & 0xE0u, 0x40u);
    ck_assert_uint_eq(r->data[1], 0x00);
    ck_assert_uint_eq(r->data[2], 0x10);
}
END_TEST

START_TEST(test_rx_overflow_counted_and_reported)
{
    up();
    fw_can_frame_t other = frame(0x700u + 33u, 1, 0x05, 0);   /* a heartbeat nobody watches */
    for (unsigned i = 0; i < RXN; i++) {
        ck_assert(node_loop_rx(&loop, &other));
    }
    ck_assert_uint_eq(node_loop_rx_free(&loop), 0);
    ck_assert(!node_loop_rx(&loop, &other));
    ck_assert(!node_loop_rx(&loop, &other));
    ck_assert_uint_eq(canq_lost(&loop.rxq), 2);
    b.n_sent = 0;
    step();
    ck_assert_uint_eq(loop.cnt.rx_frames, RXN);      /* the queued ones were taken */
    const fw_can_frame_t *e = last_id(0x080u + ID);
    ck_assert_ptr_nonnull(e);
    ck_assert_uint_eq(e->data[0] | (e->data[1] << 8), 0x8110u);
    ck_assert_uint_eq(e->data[2] & 0x11u, 0x11u);    /* generic + communication */
    ck_assert_uint_eq(e->data[3], NODE_LOOP_LOST_RX);
    ck_assert(co_emcy_active(&loop.drive.node.emcy, CO_EMCY_CAN_OVERRUN));
    ck_assert_uint_eq(loop.cnt.overruns, 1);
    /* more losses while it lasts: counted, not reported again */
    for (unsigned i = 0; i < RXN + 3u; i++) {
        (void)node_loop_rx(&loop, &other);
    }
    ck_assert_uint_eq(canq_lost(&loop.rxq), 5);
    const uint8_t history = loop.drive.node.od.ram.error_count;
    b.n_sent = 0;
    step();
    ck_assert_int_eq(count_id(0x080u + ID), 0);
    ck_assert_uint_eq(loop.drive.node.od.ram.error_count, history);
    ck_assert_uint_eq(loop.cnt.overruns, 1);
    ck_assert(co_emcy_active(&loop.drive.node.emcy, CO_EMCY_CAN_OVERRUN));
    /* a step without loss clears it: EMCY 0x0000 */
    b.n_sent = 0;
    step();
    e = last_id(0x080u + ID);
    ck_assert_ptr_nonnull(e);
    ck_assert_uint_eq(e->data[0] | (e->data[1] << 8), 0x0000u);
    ck_assert(!co_emcy_active(&loop.drive.node.emcy, CO_EMCY_CAN_OVERRUN));
    /* in the error history */
    ck_assert_uint_eq(loop.drive.node.od.ram.error_field[0] & 0xFFFFu, 0x8110u);
}
END_TEST

/* With the active list full the overrun cannot become active: it is still
 * sent once per overrun, not at every step that loses frames. */
START_TEST(test_overrun_sent_once_when_the_active_list_is_full)
{
    up();
    for (unsigned i = 0; i < CO_CFG_EMCY_ACTIVE; i++) {
        (void)co_emcy_raise(&loop.drive.node.emcy, (uint16_t)(0xFF00u + i), 0x80u, 0);
    }
    fw_can_frame_t other = frame(0x700u + 33u, 1, 0x05, 0);
    int sent = 0;
    for (int round = 0; round < 3; round++) {
        for (unsigned i = 0; i < RXN + 1u; i++) {
            (void)node_loop_rx(&loop, &other);
        }
        b.n_sent = 0;
        step();
        for (int k = 0; k < b.n_sent; k++) {
            if (b.sent[k].id == 0x080u + ID && (b.sent[k].data[0] | (b.sent[k].data[1] << 8)) == 0x8110u) {
                sent++;
            }
        }
    }
    ck_assert_uint_eq(canq_lost(&loop.rxq), 3);
    ck_assert_int_eq(sent, 1);
    ck_assert_uint_eq(loop.cnt.overruns, 1);
}
END_TEST

START_TEST(test_busy_board_keeps_frames_in_order)
{
    up();
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    step();
    b.n_sent = 0;
    b.busy = 1;
    fw_can_frame_t sync = frame(0x080, 0, 0, 0);
    ck_assert(node_loop_rx(&loop, &sync));
    step();
    ck_assert_int_eq(b.n_sent, 0);
    uint32_t queued = canq_count(&loop.txq);
    ck_assert_uint_gt(queued, 0);
    ck_assert_uint_gt(loop.cnt.tx_busy, 0);
    const fw_can_frame_t *first = canq_peek(&loop.txq);
    uint32_t first_id = first->id;
    b.busy = 0;
    node_loop_tx_drain(&loop);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);
    ck_assert_int_eq(b.n_sent, (int)queued);
    ck_assert_uint_eq(b.sent[0].id, first_id);
    ck_assert_int_eq(count_id(0x280u + ID), 1);
    ck_assert_uint_eq(canq_lost(&loop.txq), 0);
}
END_TEST

START_TEST(test_tx_overflow_counted_and_reported)
{
    up();
    /* the board takes nothing while many SDO requests are answered */
    b.busy = 1;
    b.n_sent = 0;
    fw_can_frame_t sdo = frame(0x600u + ID, 8, 0x40, 0x00);
    sdo.data[2] = 0x10;
    for (int round = 0; round < 2; round++) {   /* twice the TX queue's depth */
        for (unsigned i = 0; i < RXN; i++) {
            ck_assert(node_loop_rx(&loop, &sdo));
        }
        step();
    }
    ck_assert_uint_eq(canq_count(&loop.txq), TXN);
    ck_assert_uint_eq(canq_lost(&loop.txq), 2u * RXN - TXN);
    ck_assert_int_eq(b.n_sent, 0);
    b.busy = 0;
    step();                      /* reports, then drains */
    const fw_can_frame_t *e = last_id(0x080u + ID);
    ck_assert_ptr_nonnull(e);
    ck_assert_uint_eq(e->data[0] | (e->data[1] << 8), 0x8110u);
    ck_assert_uint_eq(e->data[3], NODE_LOOP_LOST_TX);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);
    ck_assert_int_ge(count_id(0x580u + ID), (int)TXN - 1);
}
END_TEST

START_TEST(test_failed_transmit_counted)
{
    up();
    b.fail = true;
    b.n_sent = 0;
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    fw_can_frame_t sync = frame(0x080, 0, 0, 0);
    ck_assert(node_loop_rx(&loop, &sync));
    step();
    ck_assert_uint_gt(loop.cnt.tx_failed, 0);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);   /* lost, not kept */
    ck_assert_int_eq(b.n_sent, 0);
}
END_TEST

START_TEST(test_rx_flush)
{
    up();
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    node_loop_rx_flush(&loop);
    step();
    ck_assert_uint_eq(loop.cnt.rx_frames, 0);
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_PRE_OPERATIONAL);
}
END_TEST

/* CiA 301: synchronous TPDOs are sampled and sent on SYNC reception:
 * node_loop_service() answers a SYNC between two steps, with the values of
 * the last step, and without the drive's tick. */
START_TEST(test_sync_answered_on_reception)
{
    up();
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    step();
    step();
    uint32_t ticks = loop.drive.act.counters.ticks;
    uint32_t pos = loop.drive.node.od.ram.position_actual;
    b.n_sent = 0;
    fw_can_frame_t sync = frame(0x080, 0, 0, 0);
    ck_assert(node_loop_rx(&loop, &sync));
    node_loop_service(&loop, now + 300);   /* 0.3 ms after the step, before the next */
    ck_assert_int_eq(count_id(0x280u + ID), 1);
    ck_assert_int_eq(count_id(0x380u + ID), 1);
    ck_assert_uint_eq(canq_count(&loop.txq), 0);
    ck_assert_uint_eq(loop.drive.act.counters.ticks, ticks);   /* no tick of the core */
    const fw_can_frame_t *t = last_id(0x280u + ID);
    uint32_t sent = (uint32_t)t->data[0] | (uint32_t)t->data[1] << 8 |
                    (uint32_t)t->data[2] << 16 | (uint32_t)t->data[3] << 24;
    ck_assert_uint_eq(sent, pos);                               /* the last step's sample */
    /* the next step finds nothing left to answer */
    step();
    ck_assert_int_eq(count_id(0x280u + ID), 1);
    /* an SDO request between steps is answered at once too */
    fw_can_frame_t sdo = frame(0x600u + ID, 8, 0x40, 0x00);
    sdo.data[2] = 0x10;
    ck_assert(node_loop_rx(&loop, &sdo));
    node_loop_service(&loop, now + 100);
    ck_assert_ptr_nonnull(last_id(0x580u + ID));
}
END_TEST

/* How long the steps may wait: not at all while operational or powered;
 * else until the next heartbeat (0x1017, 100 ms), at most max_us. */
START_TEST(test_idle_until_the_next_heartbeat)
{
    up();
    step();
    uint32_t hb = loop.drive.node.hb.last_tx_us;
    uint32_t period = (uint32_t)loop.drive.node.od.ram.producer_hb_ms * 1000u;
    ck_assert_uint_gt(period, 20000u);
    ck_assert_uint_eq(node_loop_idle_us(&loop, hb, 20000u), 20000u);
    ck_assert_uint_eq(node_loop_idle_us(&loop, hb + period - 5000u, 20000u), 5000u);
    ck_assert_uint_eq(node_loop_idle_us(&loop, hb + period, 20000u), 0u);
    loop.drive.node.od.ram.producer_hb_ms = 0;                  /* no heartbeat: max_us */
    ck_assert_uint_eq(node_loop_idle_us(&loop, hb + period, 20000u), 20000u);
    fw_can_frame_t start = frame(0x000, 2, CO_NMT_CS_START, ID);
    ck_assert(node_loop_rx(&loop, &start));
    step();
    ck_assert_uint_eq(node_loop_idle_us(&loop, now, 20000u), 0u);   /* operational */
    fw_can_frame_t preop = frame(0x000, 2, CO_NMT_CS_PREOP, ID);
    ck_assert(node_loop_rx(&loop, &preop));
    step();
    ck_assert_uint_eq(node_loop_idle_us(&loop, now, 20000u), 20000u);
    /* powered (operation enabled over SDO in pre-operational): every step on time */
    static const uint16_t cw[] = {0x06, 0x07, 0x0F};
    for (unsigned i = 0; i < 3; i++) {
        fw_can_frame_t w = frame(0x600u + ID, 8, 0x2B, 0x40);
        w.data[2] = 0x60;
        w.data[4] = (uint8_t)cw[i];
        ck_assert(node_loop_rx(&loop, &w));
        step();
    }
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_OPERATION_ENABLED);
    ck_assert_uint_eq(node_loop_idle_us(&loop, now, 20000u), 0u);
}
END_TEST

static Suite *node_loop_suite(void)
{
    Suite *s = suite_create("node_loop");
    TCase *tc = tcase_create("loop");
    tcase_add_test(tc, test_init_refuses);
    tcase_add_test(tc, test_bootup_reaches_board);
    tcase_add_test(tc, test_frame_in_reaches_stack_tpdo_out_reaches_board);
    tcase_add_test(tc, test_rx_overflow_counted_and_reported);
    tcase_add_test(tc, test_overrun_sent_once_when_the_active_list_is_full);
    tcase_add_test(tc, test_busy_board_keeps_frames_in_order);
    tcase_add_test(tc, test_tx_overflow_counted_and_reported);
    tcase_add_test(tc, test_failed_transmit_counted);
    tcase_add_test(tc, test_rx_flush);
    tcase_add_test(tc, test_sync_answered_on_reception);
    tcase_add_test(tc, test_idle_until_the_next_heartbeat);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(node_loop_suite)
