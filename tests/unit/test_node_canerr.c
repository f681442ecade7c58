/* test_node_canerr.c -- the node and its CAN controller's error state
 * (fw_hal.h can_status, read by the node loop every step; co_node.h
 * co_node_can_status): EMCY 0x8120 on entering error passive and 0x0000
 * when active again, error register bit 4; after a bus-off (seen as the
 * state, or only as a higher bus-off count) the drive stops and holds,
 * powered, 0x1029 sub 1 sets the NMT state (0 pre-operational, 1 no change,
 * 2 stopped), EMCY 0x8140 once recovered; 0x1029 sub 1 refuses 3; a board
 * without can_status reacts to nothing. */
#include <check.h>
#include <math.h>
#include <string.h>

#include "support/fake_hal.h"
#include "node_loop.h"
#include "unit.h"

#define ID 2u  /* joint 2: loaded by gravity */
#define QN 64u

typedef struct board {
    fake_hal_t fake;             /* first: the HAL's ctx is the board */
    fw_can_frame_t sent[1024];
    int n_sent;
    fw_can_status_t st;          /* what can_status answers */
    fw_err_t st_rc;
} board_t;

static board_t b;
static node_loop_t loop;
static fw_can_frame_t rx_buf[QN], tx_buf[QN];
static uint32_t now;

static fw_err_t b_send(void *ctx, const fw_can_frame_t *f)
{
    board_t *bd = ctx;
    if (bd->n_sent < 1024) {
        bd->sent[bd->n_sent++] = *f;
    }
    return FW_OK;
}

static fw_err_t b_status(void *ctx, fw_can_status_t *st)
{
    board_t *bd = ctx;
    if (bd->st_rc == FW_OK) {
        *st = bd->st;
    }
    return bd->st_rc;
}

static void up_with(bool status)
{
    memset(&b, 0, sizeof b);
    fake_hal_init(&b.fake, 0);
    fw_actuator_type_t type;
    ck_assert_int_eq(fw_config_node_type(ID, &type), FW_OK);
    fake_hal_plant(&b.fake, type, 10000);
    fw_hal_t hal = fake_hal_table(&b.fake, false);
    hal.ctx = &b;
    hal.can_send = b_send;
    hal.can_status = status ? b_status : NULL;
    now = 1000;
    node_loop_cfg_t cfg = {.node_id = ID, .hal = &hal, .rx_buf = rx_buf, .rx_cap = QN,
                           .tx_buf = tx_buf, .tx_cap = QN};
    ck_assert_int_eq(node_loop_init(&loop, &cfg, now), CO_OK);
}

/* n control steps of 1 ms, the plant following the output. */
static void steps(unsigned n)
{
    for (unsigned i = 0; i < n; i++) {
        now += 1000;
        b.fake.pos_mdeg = (int32_t)lround(b.fake.plant.pos_mdeg);
        node_loop_step(&loop, now);
        sp_ref_plant_step(&b.fake.plant, b.fake.out_enabled ? b.fake.out_mA : 0, 0.001);
    }
}

static void put(uint32_t id, uint8_t len, const uint8_t *data)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    memcpy(f.data, data, len);
    ck_assert(node_loop_rx(&loop, &f));
}

/* SDO expedited write; the abort code or 0. */
static uint32_t sdo_w(uint16_t idx, uint8_t sub, uint32_t v, unsigned len)
{
    uint8_t d[8] = {(uint8_t)(0x23u | ((4u - len) << 2)), (uint8_t)idx, (uint8_t)(idx >> 8), sub,
                    (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    b.n_sent = 0;
    put(0x600u + ID, 8, d);
    steps(2);
    for (int i = b.n_sent - 1; i >= 0; i--) {
        if (b.sent[i].id == 0x580u + ID) {
            return b.sent[i].data[0] == 0x80 ? co_od_decode(&b.sent[i].data[4], 4) : 0u;
        }
    }
    ck_abort_msg("no SDO answer");
    return 1;
}

static void nmt(uint8_t cs)
{
    uint8_t d[2] = {cs, ID};
    put(0x000, 2, d);
    steps(1);
}

/* Operational, operation enabled, holding its position. */
static void enabled(void)
{
    nmt(CO_NMT_CS_START);
    ck_assert_uint_eq(sdo_w(0x6060, 0, CO_402_MODE_PP, 1), 0);
    ck_assert_uint_eq(sdo_w(0x6040, 0, 0x06, 2), 0);
    ck_assert_uint_eq(sdo_w(0x6040, 0, 0x07, 2), 0);
    ck_assert_uint_eq(sdo_w(0x6040, 0, 0x0F, 2), 0);
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_OPERATION_ENABLED);
    steps(200);
}

/* EMCY frames with `code` since the last reset of the record. */
static int emcys(uint16_t code)
{
    int c = 0;
    for (int i = 0; i < b.n_sent; i++) {
        c += b.sent[i].id == 0x80u + ID && (b.sent[i].data[0] | b.sent[i].data[1] << 8) == code;
    }
    return c;
}

static const fw_can_frame_t *last_emcy(void)
{
    for (int i = b.n_sent - 1; i >= 0; i--) {
        if (b.sent[i].id == 0x80u + ID) {
            return &b.sent[i];
        }
    }
    return NULL;
}

static void state(uint8_t s, uint16_t tec, uint16_t rec, uint32_t offs)
{
    b.st = (fw_can_status_t){.state = s, .tec = tec, .rec = rec, .bus_off_count = offs};
}

START_TEST(test_error_passive_raises_8120_and_active_clears_it)
{
    up_with(true);
    state(FW_CAN_ERROR_ACTIVE, 0, 0, 0);
    steps(2);
    b.n_sent = 0;
    state(FW_CAN_ERROR_PASSIVE, 136, 0, 0);
    steps(3);
    ck_assert_int_eq(emcys(0x8120), 1);               /* once, not per step */
    const fw_can_frame_t *e = last_emcy();
    ck_assert_uint_eq(e->data[2] & 0x10u, 0x10u);     /* error register: communication */
    ck_assert_uint_eq(e->data[3], 1);                 /* the transmit counter */
    ck_assert_uint_eq(loop.drive.node.od.ram.error_register & 0x11u, 0x11u);
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_PRE_OPERATIONAL); /* no change */
    b.n_sent = 0;
    state(FW_CAN_ERROR_ACTIVE, 120, 0, 0);
    steps(2);
    ck_assert_int_eq(emcys(0x0000), 1);
    ck_assert_int_eq(emcys(0x8120), 0);
    ck_assert_uint_eq(loop.drive.node.od.ram.error_register, 0);
    /* a receiver's passive: byte 3 says the receive counter */
    b.n_sent = 0;
    state(FW_CAN_ERROR_PASSIVE, 0, 130, 0);
    steps(1);
    ck_assert_int_eq(emcys(0x8120), 1);
    ck_assert_uint_eq(last_emcy()->data[3], 2);
}
END_TEST

START_TEST(test_error_passive_keeps_the_drive_running)
{
    up_with(true);
    state(FW_CAN_ERROR_ACTIVE, 0, 0, 0);
    enabled();
    state(FW_CAN_ERROR_PASSIVE, 128, 0, 0);
    steps(50);
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_OPERATION_ENABLED);
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), CO_NMT_OPERATIONAL);
}
END_TEST

/* Bus-off while operation enabled: stop and hold, powered, within its
 * position; 0x1029 sub 1 = 0: pre-operational; 0x8140 after the recovery. */
static void bus_off_and_back(uint8_t behaviour, co_nmt_state_t expect_nmt, bool seen_off)
{
    up_with(true);
    state(FW_CAN_ERROR_ACTIVE, 0, 0, 5);   /* bus-offs before the node started: not its */
    steps(1);
    ck_assert_uint_eq(sdo_w(0x1029, 1, behaviour, 1), 0);
    enabled();
    int32_t at = b.fake.pos_mdeg;
    b.n_sent = 0;
    if (seen_off) {
        state(FW_CAN_BUS_OFF, 256, 0, 6);
        steps(1);
        ck_assert_int_eq(co_402_state(&loop.drive), CO_402_QUICK_STOP_ACTIVE);
        ck_assert_int_eq(co_node_nmt(&loop.drive.node), expect_nmt);
        steps(300);
        ck_assert_int_eq(emcys(0x8140), 0);            /* not before the recovery */
    }
    state(FW_CAN_ERROR_ACTIVE, 0, 0, 6);
    steps(2);
    ck_assert_int_eq(emcys(0x8140), expect_nmt == CO_NMT_STOPPED ? 0 : 1); /* stopped: no EMCY */
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_int_eq(co_node_nmt(&loop.drive.node), expect_nmt);
    ck_assert_uint_eq(loop.drive.node.can.recoveries, 1);
    ck_assert_uint_eq(loop.drive.node.od.ram.error_field[0] & 0xFFFFu, 0x8140u); /* history */
    steps(500);
    /* held, powered, where it stopped: never limp */
    ck_assert(b.fake.out_enabled);
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_int_lt(abs(b.fake.pos_mdeg - at), 500);
    /* one recovery, one reaction: nothing more while it stays active */
    b.n_sent = 0;
    steps(5);
    ck_assert_int_eq(emcys(0x8140), 0);
    ck_assert_uint_eq(loop.drive.node.can.recoveries, 1);
}

START_TEST(test_bus_off_pre_operational)
{
    bus_off_and_back(0, CO_NMT_PRE_OPERATIONAL, true);
}
END_TEST

START_TEST(test_bus_off_no_change)
{
    bus_off_and_back(1, CO_NMT_OPERATIONAL, true);
}
END_TEST

START_TEST(test_bus_off_stopped)
{
    bus_off_and_back(2, CO_NMT_STOPPED, true);
}
END_TEST

/* Regression: a bus-off whose recovery ended between two steps (128 x 11
 * bits are 1.4 ms at 1 Mbit/s) shows only as a higher count: still a
 * bus-off (hold, 0x1029) and a recovery (0x8140). */
START_TEST(test_bus_off_between_two_steps)
{
    bus_off_and_back(0, CO_NMT_PRE_OPERATIONAL, false);
}
END_TEST

/* Lost communication never lets go: with 0x605A = 0 (a quick stop would
 * switch the output off) a bus-off still stops and holds, powered. */
START_TEST(test_bus_off_holds_whatever_0x605A_says)
{
    up_with(true);
    state(FW_CAN_ERROR_ACTIVE, 0, 0, 0);
    steps(1);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 0, 2), 0);
    enabled();
    state(FW_CAN_BUS_OFF, 256, 0, 1);
    steps(300);
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_QUICK_STOP_ACTIVE);
    ck_assert(b.fake.out_enabled);
}
END_TEST

START_TEST(test_error_behaviour_object)
{
    up_with(true);
    ck_assert_uint_eq(sdo_w(0x1029, 1, 3, 1), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(loop.drive.node.od.ram.error_behaviour_comm, 0);   /* default */
    ck_assert_uint_eq(sdo_w(0x1029, 1, 2, 1), 0);
    ck_assert_uint_eq(loop.drive.node.od.ram.error_behaviour_comm, 2);
    ck_assert_uint_eq(sdo_w(0x1029, 0, 1, 1), CO_SDO_AB_READ_ONLY);
}
END_TEST

/* A board that cannot say (NULL, or FW_ERR_HAL): nothing happens. */
START_TEST(test_unknown_state_reacts_to_nothing)
{
    up_with(false);
    enabled();
    b.n_sent = 0;
    steps(10);
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_OPERATION_ENABLED);
    ck_assert(!loop.drive.node.can.seen);
    up_with(true);
    b.st_rc = FW_ERR_HAL;
    state(FW_CAN_BUS_OFF, 256, 0, 1);
    enabled();
    ck_assert_int_eq(co_402_state(&loop.drive), CO_402_OPERATION_ENABLED);
    ck_assert(!loop.drive.node.can.seen);
}
END_TEST

static Suite *node_canerr_suite(void)
{
    Suite *s = suite_create("node_canerr");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_error_passive_raises_8120_and_active_clears_it);
    tcase_add_test(tc, test_error_passive_keeps_the_drive_running);
    tcase_add_test(tc, test_bus_off_pre_operational);
    tcase_add_test(tc, test_bus_off_no_change);
    tcase_add_test(tc, test_bus_off_stopped);
    tcase_add_test(tc, test_bus_off_between_two_steps);
    tcase_add_test(tc, test_bus_off_holds_whatever_0x605A_says);
    tcase_add_test(tc, test_error_behaviour_object);
    tcase_add_test(tc, test_unknown_state_reacts_to_nothing);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(node_canerr_suite)
