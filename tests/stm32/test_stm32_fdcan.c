/* test_stm32_fdcan.c -- the STM32G4 FDCAN driver (firmware/boards/stm32g4/
 * fdcan.c) against the register model (fdcan_model.h): bit timing and the
 * registers it lands in, initialisation only inside INIT+CCE, TX through the
 * TX FIFO (full = busy, order kept, FD with BRS), RX by interrupt line 0 into
 * the node's RX queue (canq), acceptance filters, RX FIFO overflow, error
 * passive and bus-off on line 1, bus-off recovery after 129 x 11 recessive
 * bits, and no rule of the peripheral broken on the way. */
#include <check.h>
#include <string.h>

#include "canq.h"
#include "fdcan.h"
#include "fdcan_model.h"
#include "fdcan_regs.h"
#include "unit.h"

#define NODE 3u
#define KERNEL_HZ 85000000u

static fdcan_t can;
static canq_t rxq;
static fw_can_frame_t rxbuf[16];

static bool push(void *ctx, const fw_can_frame_t *f) { return canq_push(ctx, f); }

static fw_can_frame_t frame(uint32_t id, uint8_t len, uint8_t flags)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = flags;
    for (unsigned i = 0; i < len; i++) {
        f.data[i] = (uint8_t)(id + 7u * i);
    }
    return f;
}

static void same(const fw_can_frame_t *a, const fw_can_frame_t *b)
{
    ck_assert_uint_eq(a->id, b->id);
    ck_assert_uint_eq(a->len, b->len);
    ck_assert_uint_eq(a->flags, b->flags);
    ck_assert_mem_eq(a->data, b->data, a->len);
}

static void start(uint32_t data_bps, bool filters)
{
    fm_reset();
    ck_assert_int_eq(canq_init(&rxq, rxbuf, 16), FW_OK);
    fdcan_cfg_t cfg = {.base = fm_base(), .ram = fm_ram(), .kernel_hz = KERNEL_HZ,
                       .nominal_bps = 1000000u, .data_bps = data_bps, .rx = push, .rx_ctx = &rxq};
    if (filters) {
        fdcan_canopen_filters(NODE, cfg.filters, &cfg.n_filters);
    }
    ck_assert_int_eq(fdcan_init(&can, &cfg), FW_OK);
}

/* The interrupts the model asserts, as the NVIC would run them. */
static void irqs(void)
{
    if (fm_line(0)) {
        fdcan_isr_rx(&can);
    }
    if (fm_line(1)) {
        fdcan_isr_status(&can);
    }
}

START_TEST(test_timing)
{
    fdcan_timing_t t;
    ck_assert_int_eq(fdcan_timing(KERNEL_HZ, 1000000u, 800u, false, &t), 0);
    ck_assert_uint_eq(t.brp, 1);
    ck_assert_uint_eq(t.seg1, 67);   /* 1 + 67 + 17 = 85 quanta, sample point 80 % */
    ck_assert_uint_eq(t.seg2, 17);
    ck_assert_uint_eq(t.sjw, 17);
    ck_assert_int_eq(fdcan_timing(KERNEL_HZ, 5000000u, 750u, true, &t), 0);
    ck_assert_uint_eq(t.brp, 1);
    ck_assert_uint_eq(t.seg1, 12);   /* 1 + 12 + 4 = 17 quanta, 76 % */
    ck_assert_uint_eq(t.seg2, 4);
    /* 80 MHz: the nominal phase wants a prescaler (seg1 <= 256: 80 quanta fit) */
    ck_assert_int_eq(fdcan_timing(80000000u, 1000000u, 800u, false, &t), 0);
    ck_assert_uint_eq(t.brp * (1u + t.seg1 + t.seg2), 80);
    /* no integer division: refused */
    ck_assert_int_eq(fdcan_timing(KERNEL_HZ, 3000000u, 750u, true, &t), -1);
    ck_assert_int_eq(fdcan_timing(KERNEL_HZ, 0u, 750u, true, &t), -1);
    /* the 8 Mbit/s data phase of the map fd_shared at 1 kHz (docs/decisions.md,
     * "CAN FD"): 10 quanta a bit from an 80 MHz kernel clock, none from 85 MHz */
    ck_assert_int_eq(fdcan_timing(80000000u, 8000000u, 750u, true, &t), 0);
    ck_assert_uint_eq(t.brp * (1u + t.seg1 + t.seg2), 10);
    ck_assert_int_eq(fdcan_timing(KERNEL_HZ, 8000000u, 750u, true, &t), -1);
}
END_TEST

START_TEST(test_init_registers)
{
    start(5000000u, true);
    ck_assert_uint_eq(fm_violations(), 0);
    /* NSJW 17 NBRP 1 NTSEG1 67 NTSEG2 17, each minus one */
    ck_assert_uint_eq(fm_reg(FDCAN_NBTP), 0x20004210u);
    /* TDC on, DBRP 1 DTSEG1 12 DTSEG2 4 DSJW 4 */
    ck_assert_uint_eq(fm_reg(FDCAN_DBTP), 0x00800B33u);
    ck_assert_uint_eq(fm_reg(FDCAN_TDCR), 13u << 8);
    const uint32_t cccr = fm_reg(FDCAN_CCCR);
    ck_assert_uint_eq(cccr & (FDCAN_CCCR_INIT | FDCAN_CCCR_CCE), 0);   /* on the bus */
    ck_assert_uint_ne(cccr & FDCAN_CCCR_FDOE, 0);
    ck_assert_uint_ne(cccr & FDCAN_CCCR_BRSE, 0);
    ck_assert_uint_eq(cccr & FDCAN_CCCR_DAR, 0);
    ck_assert_uint_eq(fm_reg(FDCAN_TXBC) & FDCAN_TXBC_TFQM, 0);      /* FIFO */
    ck_assert_uint_eq(FDCAN_RXGFC_LSS_OF(fm_reg(FDCAN_RXGFC)), 7);   /* fdcan_canopen_filters(): 7 */
    ck_assert_uint_eq(fm_reg(FDCAN_ILE), 3);
    /* classic only: no FD bits */
    start(0u, true);
    ck_assert_uint_eq(fm_reg(FDCAN_CCCR) & (FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE), 0);
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_init_refuses)
{
    fm_reset();
    fdcan_cfg_t cfg = {.base = fm_base(), .ram = fm_ram(), .kernel_hz = KERNEL_HZ,
                       .nominal_bps = 1000000u, .data_bps = 3000000u, .rx = push, .rx_ctx = &rxq};
    ck_assert_int_eq(fdcan_init(&can, &cfg), FW_ERR_INVALID);
    cfg.data_bps = 0;
    cfg.rx = NULL;
    ck_assert_int_eq(fdcan_init(&can, &cfg), FW_ERR_INVALID);
    cfg.rx = push;
    cfg.n_filters = FDCAN_MAX_FILTERS + 1u;
    ck_assert_int_eq(fdcan_init(&can, &cfg), FW_ERR_INVALID);
}
END_TEST

START_TEST(test_tx_fifo)
{
    start(5000000u, true);
    fw_can_frame_t f[5] = {frame(0x183, 8, 0), frame(0x283, 2, 0), frame(0x703, 1, 0),
                           frame(0x383, 64, FW_CAN_FLAG_FD | FW_CAN_FLAG_BRS),
                           frame(0x12345678u, 3, FW_CAN_FLAG_EXT)};
    ck_assert_int_eq(fdcan_send(&can, &f[0]), FW_OK);
    ck_assert_int_eq(fdcan_send(&can, &f[1]), FW_OK);
    ck_assert_int_eq(fdcan_send(&can, &f[2]), FW_OK);
    ck_assert_int_eq(fdcan_send(&can, &f[3]), FW_ERR_BUSY);   /* three buffers */
    fm_run();
    ck_assert_uint_eq(fm_sent(), 3);
    ck_assert_int_eq(fdcan_send(&can, &f[3]), FW_OK);
    ck_assert_int_eq(fdcan_send(&can, &f[4]), FW_OK);
    fm_run();
    ck_assert_uint_eq(fm_sent(), 5);
    for (unsigned i = 0; i < 5; i++) {
        same(fm_sent_frame(i), &f[i]);   /* in order, bit for bit */
    }
    /* lengths the controller has no DLC for, or too long for classic */
    fw_can_frame_t bad = frame(0x183, 9, 0);
    ck_assert_int_eq(fdcan_send(&can, &bad), FW_ERR_HAL);
    bad = frame(0x183, 13, FW_CAN_FLAG_FD);
    ck_assert_int_eq(fdcan_send(&can, &bad), FW_ERR_HAL);
    ck_assert_uint_eq(can.tx_lost, 2);
    ck_assert_uint_eq(can.tx_frames, 5);
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_tx_fd_on_classic_refused)
{
    start(0u, true);
    fw_can_frame_t f = frame(0x383, 16, FW_CAN_FLAG_FD);
    ck_assert_int_eq(fdcan_send(&can, &f), FW_ERR_HAL);
    fm_run();
    ck_assert_uint_eq(fm_sent(), 0);
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_rx_interrupt_into_queue)
{
    start(5000000u, true);
    ck_assert(!fm_line(0));
    fw_can_frame_t sdo = frame(0x600 + NODE, 8, 0);
    fw_can_frame_t fd = frame(0x200 + NODE, 48, FW_CAN_FLAG_FD | FW_CAN_FLAG_BRS);
    ck_assert(fm_receive(&sdo));
    ck_assert(fm_line(0));     /* RF0N on line 0 */
    ck_assert(!fm_line(1));
    irqs();
    ck_assert(!fm_line(0));    /* flag cleared, FIFO empty */
    ck_assert(fm_receive(&fd));
    irqs();
    fw_can_frame_t got;
    ck_assert(canq_pop(&rxq, &got));
    same(&got, &sdo);
    ck_assert(canq_pop(&rxq, &got));
    same(&got, &fd);
    ck_assert(!canq_pop(&rxq, &got));
    ck_assert_uint_eq(can.rx_frames, 2);
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_rx_filters)
{
    start(5000000u, true);
    const uint32_t take[] = {0x000, 0x080, 0x100, 0x203, 0x303, 0x403, 0x503, 0x603, 0x701, 0x77F, 0x7E5, 0x200};
    const uint32_t drop[] = {0x001, 0x081, 0x183, 0x204, 0x604, 0x583, 0x700, 0x7E4, 0x201};
    for (unsigned i = 0; i < sizeof take / sizeof take[0]; i++) {
        fw_can_frame_t f = frame(take[i], 1, 0);
        ck_assert_msg(fm_receive(&f), "0x%03x should pass the filters", (unsigned)take[i]);
        irqs();
    }
    for (unsigned i = 0; i < sizeof drop / sizeof drop[0]; i++) {
        fw_can_frame_t f = frame(drop[i], 1, 0);
        ck_assert_msg(!fm_receive(&f), "0x%03x should be filtered out", (unsigned)drop[i]);
    }
    fw_can_frame_t ext = frame(0x603, 1, FW_CAN_FLAG_EXT);
    fw_can_frame_t rtr = frame(0x703, 0, FW_CAN_FLAG_RTR);
    ck_assert(!fm_receive(&ext));
    ck_assert(!fm_receive(&rtr));
    ck_assert_uint_eq(canq_count(&rxq), sizeof take / sizeof take[0]);
    /* without filters every standard frame is taken */
    start(0u, false);
    fw_can_frame_t any = frame(0x583, 1, 0);
    ck_assert(fm_receive(&any));
}
END_TEST

START_TEST(test_rx_fifo_overflow_counted)
{
    start(0u, true);
    for (unsigned i = 0; i < 4; i++) {
        fw_can_frame_t f = frame(0x603, (uint8_t)(i + 1u), 0);
        ck_assert(fm_receive(&f) == (i < 3u));   /* the fourth is lost: RF0L */
    }
    irqs();
    ck_assert_uint_eq(atomic_load(&can.rx_hw_lost), 1);
    ck_assert_uint_eq(canq_count(&rxq), 3);
    fw_can_frame_t got;
    for (unsigned i = 0; i < 3; i++) {
        ck_assert(canq_pop(&rxq, &got));
        ck_assert_uint_eq(got.len, i + 1u);      /* oldest first */
    }
    /* a full RX queue: the driver still empties the FIFO and counts */
    for (unsigned i = 0; i < 20; i++) {
        fw_can_frame_t f = frame(0x603, 1, 0);
        ck_assert(fm_receive(&f));
        irqs();
    }
    ck_assert_uint_eq(can.rx_refused, 4);
    ck_assert_uint_eq(canq_lost(&rxq), 4);
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_error_passive)
{
    start(0u, true);
    fw_can_status_t st;
    fm_set_errors(100, 5);          /* warning only: no state change */
    irqs();
    ck_assert_int_eq(fdcan_status(&can, &st), FW_OK);
    ck_assert_uint_eq(st.state, FW_CAN_ERROR_ACTIVE);
    ck_assert_uint_eq(st.tec, 100);
    fm_set_errors(130, 5);
    ck_assert(fm_line(1));          /* EP on line 1 */
    ck_assert(!fm_line(0));
    irqs();
    ck_assert(!fm_line(1));
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_ERROR_PASSIVE);
    ck_assert_uint_eq(st.tec, 130);
    fm_set_errors(20, 130);         /* receive side passive: REC shown as 128 */
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_ERROR_PASSIVE);
    ck_assert_uint_eq(st.rec, FW_CAN_PASSIVE_AT);
    fm_set_errors(20, 3);
    irqs();
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_ERROR_ACTIVE);
    ck_assert_uint_eq(st.bus_off_count, 0);
}
END_TEST

START_TEST(test_bus_off_and_recovery)
{
    start(0u, true);
    fw_can_frame_t f = frame(0x183, 8, 0);
    ck_assert_int_eq(fdcan_send(&can, &f), FW_OK);
    ck_assert_int_eq(fdcan_send(&can, &f), FW_OK);
    fm_set_errors(256, 0);          /* bus-off: the hardware sets INIT */
    ck_assert(fm_line(1));
    irqs();
    fw_can_status_t st;
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_BUS_OFF);
    ck_assert_uint_eq(st.bus_off_count, 1);
    ck_assert_uint_ne(fm_reg(FDCAN_CCCR) & FDCAN_CCCR_INIT, 0);
    ck_assert_int_eq(fdcan_send(&can, &f), FW_ERR_HAL);   /* lost while off */
    /* the recessive bits count only once the driver cleared INIT */
    fm_idle_bits(10000);
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_BUS_OFF);
    fdcan_service(&can);
    ck_assert_uint_eq(fm_reg(FDCAN_CCCR) & FDCAN_CCCR_INIT, 0);
    ck_assert_uint_eq(fm_reg(FDCAN_TXBRP), 0);    /* the stale frames dropped */
    ck_assert_uint_eq(can.tx_cancelled, 2);
    ck_assert_uint_eq(can.recoveries, 1);
    fdcan_service(&can);                          /* once per bus-off */
    ck_assert_uint_eq(can.recoveries, 1);
    fm_idle_bits(128u * 11u);
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_BUS_OFF);  /* 128 x 11 is not enough */
    fm_idle_bits(11u);
    irqs();                                       /* IR.BO again: leaving, not counted */
    (void)fdcan_status(&can, &st);
    ck_assert_uint_eq(st.state, FW_CAN_ERROR_ACTIVE);
    ck_assert_uint_eq(st.tec, 0);
    ck_assert_uint_eq(st.bus_off_count, 1);
    ck_assert_int_eq(fdcan_send(&can, &f), FW_OK);
    fm_run();
    ck_assert_uint_eq(fm_sent(), 1);              /* only the fresh one */
    ck_assert_uint_eq(fm_violations(), 0);
}
END_TEST

START_TEST(test_dlc)
{
    const uint8_t lens[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    for (unsigned i = 0; i < sizeof lens; i++) {
        ck_assert_uint_eq(fdcan_dlc_to_len(fdcan_len_to_dlc(lens[i])), lens[i]);
    }
    ck_assert_uint_eq(fdcan_len_to_dlc(64), 15);
    ck_assert_uint_eq(fdcan_len_to_dlc(9), 9);   /* rounds up: 12 bytes */
}
END_TEST

static Suite *stm32_fdcan_suite(void)
{
    Suite *s = suite_create("stm32_fdcan");
    TCase *tc = tcase_create("driver");
    tcase_add_test(tc, test_timing);
    tcase_add_test(tc, test_init_registers);
    tcase_add_test(tc, test_init_refuses);
    tcase_add_test(tc, test_tx_fifo);
    tcase_add_test(tc, test_tx_fd_on_classic_refused);
    tcase_add_test(tc, test_rx_interrupt_into_queue);
    tcase_add_test(tc, test_rx_filters);
    tcase_add_test(tc, test_rx_fifo_overflow_counted);
    tcase_add_test(tc, test_error_passive);
    tcase_add_test(tc, test_bus_off_and_recovery);
    tcase_add_test(tc, test_dlc);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(stm32_fdcan_suite)
