/* test_co_402.c -- the CiA 402 drive on the firmware core: state machine,
 * modes, limits as abort codes, EMCY for faults and limits, robustness. The
 * actuator runs on the reference plant of its type (sim/physics/ref_plant.h). */
#include <check.h>
#include <stdlib.h>
#include <string.h>

#include "co_402.h"
#include "jaco2_arm.h"
#include "ref_plant.h"
#include "unit.h"

typedef struct plant {
    sp_ref_plant_t plant; /* .load_mdeg_s2: a constant load (gravity) */
    int32_t cmd_mA;
    bool on;
    bool encoder_fail;
    co_frame_t tx[512];
    int ntx;
    fw_can_frame_t rx[16];
    int nrx;
} plant_t;

static plant_t pl;
static co_402_t d;
static uint32_t now;

static fw_err_t p_send(void *ctx, const fw_can_frame_t *f)
{
    plant_t *p = ctx;
    if (p->ntx < 512) {
        co_frame_t c = {.id = f->id, .len = f->len};
        memcpy(c.data, f->data, f->len);
        p->tx[p->ntx++] = c;
    }
    return FW_OK;
}
static int p_recv(void *ctx, fw_can_frame_t *f)
{
    plant_t *p = ctx;
    if (p->nrx == 0) {
        return 0;
    }
    *f = p->rx[0];
    memmove(&p->rx[0], &p->rx[1], sizeof p->rx[0] * (size_t)(--p->nrx));
    return 1;
}
static fw_err_t p_enc(void *ctx, int32_t *v)
{
    plant_t *p = ctx;
    if (p->encoder_fail) {
        return FW_ERR_SENSOR;
    }
    *v = (int32_t)p->plant.pos_mdeg;
    return FW_OK;
}
/* A reading that is not 0 at rest (the sensor's own offset), for 0x2030. */
static int32_t torque_bias;
static fw_err_t p_torque(void *ctx, int32_t *v)
{
    *v = ((plant_t *)ctx)->cmd_mA * 10 + torque_bias;
    return FW_OK;
}
/* Storage that outlives start() (a board's flash across a restart). */
static bool with_nvm;
static uint8_t nvm[FW_HAL_NVM_MIN_SIZE];
static fw_err_t p_nvm_read(void *ctx, uint32_t off, void *buf, size_t len)
{
    (void)ctx;
    ck_assert_uint_le(off + len, sizeof nvm);
    memcpy(buf, &nvm[off], len);
    return FW_OK;
}
static fw_err_t p_nvm_write(void *ctx, uint32_t off, const void *buf, size_t len)
{
    (void)ctx;
    ck_assert_uint_le(off + len, sizeof nvm);
    memcpy(&nvm[off], buf, len);
    return FW_OK;
}
static fw_err_t p_cur(void *ctx, int32_t *v) { *v = ((plant_t *)ctx)->cmd_mA; return FW_OK; }
static void p_out(void *ctx, int32_t mA) { ((plant_t *)ctx)->cmd_mA = mA; }
static void p_en(void *ctx, bool on) { ((plant_t *)ctx)->on = on; }

static void run_ms(uint32_t ms)
{
    for (uint32_t i = 0; i < ms; i++) {
        sp_ref_plant_step(&pl.plant, pl.on ? pl.cmd_mA : 0, 0.001);
        now += 1000;
        co_402_process(&d, now);
    }
}

static bool with_torque;

static void start(uint8_t id, float pos_mdeg)
{
    memset(&pl, 0, sizeof pl);
    fw_actuator_type_t type;
    ck_assert_int_eq(fw_config_node_type(id, &type), FW_OK);
    sp_ref_plant_init(&pl.plant, type, (double)pos_mdeg);
    now = 1000;
    fw_hal_t hal = {.ctx = &pl, .can_send = p_send, .can_receive = p_recv, .encoder_read = p_enc,
                    .current_read = p_cur, .output_set = p_out, .output_enable = p_en,
                    .torque_read = with_torque ? p_torque : NULL,
                    .nvm_read = with_nvm ? p_nvm_read : NULL,
                    .nvm_write = with_nvm ? p_nvm_write : NULL};
    ck_assert_int_eq(co_402_init(&d, id, &hal, now), CO_OK);
    run_ms(2);
}

static void put(uint32_t id, uint8_t len, const uint8_t *data)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    if (len != 0u) {
        memcpy(f.data, data, len);
    }
    pl.rx[pl.nrx++] = f;
}

/* SDO expedited write through the bus; returns the abort code or 0. */
static uint32_t sdo_w(uint16_t idx, uint8_t sub, uint32_t v, unsigned len)
{
    uint8_t b[8] = {(uint8_t)(0x23u | ((4u - len) << 2)), (uint8_t)idx, (uint8_t)(idx >> 8), sub,
                    (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    pl.ntx = 0;
    put(0x600u + d.node.od.node_id, 8, b);
    run_ms(1);
    for (int i = pl.ntx - 1; i >= 0; i--) {
        if (pl.tx[i].id == 0x580u + d.node.od.node_id) {
            return pl.tx[i].data[0] == 0x80 ? co_od_decode(&pl.tx[i].data[4], 4) : 0u;
        }
    }
    ck_abort_msg("no SDO answer");
    return 1;
}

static void cw(uint16_t v) { ck_assert_uint_eq(sdo_w(0x6040, 0, v, 2), 0); run_ms(2); }

static void to_enabled(void)
{
    cw(0x06);
    ck_assert_int_eq(co_402_state(&d), CO_402_READY_TO_SWITCH_ON);
    cw(0x07);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCHED_ON);
    cw(0x0F);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
}

static int count_emcy(uint16_t code)
{
    int c = 0;
    for (int i = 0; i < pl.ntx; i++) {
        if (pl.tx[i].id == 0x80u + d.node.od.node_id &&
            (pl.tx[i].data[0] | (pl.tx[i].data[1] << 8)) == code) {
            c++;
        }
    }
    return c;
}

START_TEST(init_refuses_bad_node)
{
    fw_hal_t hal = {.ctx = &pl, .can_send = p_send, .encoder_read = p_enc, .current_read = p_cur,
                    .output_set = p_out, .output_enable = p_en};
    ck_assert_int_eq(co_402_init(&d, 0, &hal, 0), CO_ERR_ARG);
    ck_assert_int_eq(co_402_init(&d, 10, &hal, 0), CO_ERR_ARG);
    hal.can_send = NULL;
    ck_assert_int_eq(co_402_init(&d, 1, &hal, 0), CO_ERR_ARG);
    ck_assert_uint_eq(co_402_kind_of(9), CO_OD_KIND_FINGER);
}
END_TEST

START_TEST(od_factory_limits_equal_the_cores)
{
    for (uint8_t id = 1; id <= 9; id++) {
        start(id, 180000.0f);
        int32_t mn, mx;
        ck_assert_int_eq(fw_config_seed_limits(id, &mn, &mx), FW_OK);
        ck_assert_int_eq((int32_t)d.node.od.ram.pos_limit_min, mn);
        ck_assert_int_eq((int32_t)d.node.od.ram.pos_limit_max, mx);
        const fw_type_params_t *tp = fw_config_type_params(d.act.cfg.type);
        ck_assert_int_eq((int32_t)d.node.od.ram.rated_current_mA, tp->current_cap_mA);
        /* 0x6080 (rpm) never allows more than the core's cap, and is within 1 rpm of it. */
        int64_t cap = (int64_t)d.node.od.ram.max_motor_speed_rpm * 6000;
        ck_assert_int_le(cap, tp->speed_cap_mdeg_s);
        ck_assert_int_gt(cap + 6000, tp->speed_cap_mdeg_s);
    }
}
END_TEST

START_TEST(boot_state_and_statusword)
{
    start(1, 180000.0f);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x4F, 0x40);
    ck_assert_uint_eq(d.node.od.ram.modes_display, 8);
    ck_assert_int_eq((int32_t)d.node.od.ram.position_actual, 180000);
}
END_TEST

START_TEST(state_machine_walk)
{
    start(1, 180000.0f);
    to_enabled();
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x27);
    ck_assert(pl.on);
    cw(0x07);   /* disable operation: 5 */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCHED_ON);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x23);
    ck_assert(!pl.on);
    cw(0x06);   /* 6 */
    ck_assert_int_eq(co_402_state(&d), CO_402_READY_TO_SWITCH_ON);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x21);
    cw(0x00);   /* 7 */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    /* Switch on + enable operation at once from ready to switch on: 3 + 4. */
    cw(0x06);
    cw(0x0F);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    cw(0x06);   /* 8 */
    ck_assert_int_eq(co_402_state(&d), CO_402_READY_TO_SWITCH_ON);
    cw(0x07);
    cw(0x0F);
    cw(0x00);   /* 9 */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert(!pl.on);
    /* Enable operation from switch on disabled does nothing. */
    cw(0x0F);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
}
END_TEST

START_TEST(quick_stop_options)
{
    start(1, 180000.0f);
    /* Factory values: heartbeat loss quick-stops, the quick stop holds. */
    ck_assert_int_eq((int16_t)d.node.od.ram.abort_connection_option, 3);
    ck_assert_int_eq((int16_t)d.node.od.ram.quick_stop_option, 6);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 2, 2), 0);
    to_enabled();
    cw(0x0B);   /* quick stop, option 2: stop, then switch on disabled */
    run_ms(400);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert(!pl.on);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 6, 2), 0);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 3, 2), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 7, 2), CO_SDO_AB_VALUE_HIGH);
    to_enabled();
    cw(0x0B);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x07);
    run_ms(400);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);   /* option 6 stays */
    cw(0x0F);   /* 16 */
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_uint_eq(sdo_w(0x605A, 0, 0, 2), 0);
    cw(0x0B);   /* option 0: output off at once */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
}
END_TEST

START_TEST(csp_moves_under_sync_and_stops_at_the_limit)
{
    start(2, 300000.0f);   /* joint 2: 50 ... 310 deg */
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    to_enabled();
    pl.ntx = 0;
    /* Target 320 deg (past 310) through RPDO2 (applied on SYNC). */
    int32_t tgt = 320000;
    uint8_t r2[4] = {(uint8_t)tgt, (uint8_t)(tgt >> 8), (uint8_t)(tgt >> 16), (uint8_t)(tgt >> 24)};
    put(0x302, 4, r2);
    run_ms(1);
    ck_assert_int_ne((int32_t)fw_actuator_target_mdeg(&d.act), tgt);   /* not before SYNC */
    put(0x80, 0, NULL);
    run_ms(1);
    ck_assert_int_eq(fw_actuator_target_mdeg(&d.act), tgt);
    int32_t maxpos = 0, maxref = 0;
    for (int i = 0; i < 1000; i++) {
        run_ms(1);
        int32_t p = (int32_t)d.node.od.ram.position_actual, r = (int32_t)d.node.od.ram.position_demand;
        maxpos = p > maxpos ? p : maxpos;
        maxref = r > maxref ? r : maxref;
    }
    /* The core's contract (docs/firmware.md): the reference never passes the
     * limit, the actual position stays within 20 mdeg of it. */
    ck_assert_int_le(maxref, JACO2_NODE2_POS_MAX_MDEG);
    ck_assert_int_le(maxpos, JACO2_NODE2_POS_MAX_MDEG + 20);
    ck_assert_int_ge((int32_t)d.node.od.ram.position_actual, JACO2_NODE2_POS_MAX_MDEG - 1000);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_LIMIT, 0);
    ck_assert_uint_eq(d.node.od.ram.statusword & CO_402_SW_TARGET, 0);   /* clipped: not reached */
    ck_assert_int_eq(count_emcy(0x8612), 1);
    ck_assert(co_emcy_active(&d.node.emcy, 0x8612));
    ck_assert_uint_ne(d.node.od.ram.error_register & 0x20, 0);
    /* Back inside: the limit clears, EMCY 0x0000. */
    tgt = 300000;
    uint8_t r3[4] = {(uint8_t)tgt, (uint8_t)(tgt >> 8), (uint8_t)(tgt >> 16), (uint8_t)(tgt >> 24)};
    put(0x302, 4, r3);
    put(0x80, 0, NULL);
    run_ms(1000);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8612));
    ck_assert_int_ge(count_emcy(0x0000), 1);
    ck_assert_int_lt((int32_t)d.node.od.ram.position_actual, 301000);
}
END_TEST

START_TEST(position_limit_writes)
{
    start(2, 180000.0f);
    ck_assert_uint_eq(sdo_w(0x607D, 1, JACO2_NODE2_POS_MIN_MDEG - 10000, 4), CO_SDO_AB_VALUE_LOW);    /* widening */
    ck_assert_uint_eq(sdo_w(0x607D, 2, JACO2_NODE2_POS_MAX_MDEG + 10000, 4), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_w(0x607D, 1, JACO2_NODE2_POS_MAX_MDEG, 4), CO_SDO_AB_MAX_LT_MIN);  /* min >= max */
    ck_assert_uint_eq(sdo_w(0x607D, 2, JACO2_NODE2_POS_MIN_MDEG, 4), CO_SDO_AB_MAX_LT_MIN);
    ck_assert_uint_eq(sdo_w(0x607D, 1, 60000, 4), 0);                       /* narrowing */
    ck_assert_uint_eq(sdo_w(0x607D, 2, 300000, 4), 0);
    int32_t mn, mx;
    fw_actuator_pos_limits(&d.act, &mn, &mx);
    ck_assert_int_eq(mn, 60000);
    ck_assert_int_eq(mx, 300000);
    ck_assert_uint_eq(sdo_w(0x607D, 1, JACO2_NODE2_POS_MIN_MDEG, 4), 0);                       /* back to factory */
}
END_TEST

START_TEST(caps_and_manufacturer_objects)
{
    start(4, 180000.0f);
    ck_assert_uint_eq(sdo_w(0x6080, 0, 9, 4), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_w(0x6080, 0, 0, 4), CO_SDO_AB_VALUE_LOW);
    ck_assert_uint_eq(sdo_w(0x6080, 0, 4, 4), 0);
    ck_assert_int_eq(fw_actuator_speed_cap_mdeg_s(&d.act), 24000);
    ck_assert_uint_eq(sdo_w(0x6073, 0, 500, 2), 0);
    ck_assert_uint_eq(sdo_w(0x6073, 0, 1001, 2), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_w(0x6060, 0, 3, 1), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_w(0x6060, 0, 1, 1), 0);
    run_ms(1);
    ck_assert_uint_eq(d.node.od.ram.modes_display, 1);
    /* No torque sensor on this HAL: zeroing is refused. */
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), CO_SDO_AB_STORE);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 2, 1), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(d.node.od.ram.derated_cap_permille, 1000);
    ck_assert_int_gt((int16_t)d.node.od.ram.temperature_dC, 0);
}
END_TEST

START_TEST(profile_position_move)
{
    start(4, 180000.0f);
    ck_assert_uint_eq(sdo_w(0x6060, 0, 1, 1), 0);
    ck_assert_uint_eq(sdo_w(0x6081, 0, 20000, 4), 0);
    to_enabled();
    ck_assert_uint_eq(sdo_w(0x607A, 0, 190000, 4), 0);
    cw(0x1F);   /* new set-point */
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_OMS12, 0);
    ck_assert_uint_eq(sdo_w(0x6060, 0, 1, 1), 0);   /* the same mode again keeps the set-point */
    run_ms(1);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_OMS12, 0);
    ck_assert_int_le(fw_actuator_speed_cap_mdeg_s(&d.act), 20000);
    cw(0x0F);
    ck_assert_uint_eq(d.node.od.ram.statusword & CO_402_SW_OMS12, 0);
    run_ms(1500);
    ck_assert_int_ge((int32_t)d.node.od.ram.position_actual, 189500);
    ck_assert_int_le((int32_t)d.node.od.ram.position_actual, 190500);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_TARGET, 0);
    /* Relative move of -5 deg. */
    ck_assert_uint_eq(sdo_w(0x607A, 0, (uint32_t)-5000, 4), 0);
    cw(0x5F);
    run_ms(1500);
    ck_assert_int_le((int32_t)d.node.od.ram.position_actual, 185600);
}
END_TEST

START_TEST(fault_and_reset)
{
    start(5, 180000.0f);
    to_enabled();
    pl.ntx = 0;
    pl.encoder_fail = true;
    run_ms(20);
    ck_assert_int_eq(co_402_state(&d), CO_402_FAULT);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x4F, 0x08);
    ck_assert(!pl.on);
    ck_assert_int_eq(count_emcy(0x7300), 1);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x7300);
    ck_assert_uint_ne(d.node.od.ram.error_register & 0x80, 0);
    /* Reset while the cause is there: stays in fault. */
    cw(0x00);
    cw(0x80);
    ck_assert_int_eq(co_402_state(&d), CO_402_FAULT);
    pl.encoder_fail = false;
    run_ms(5);
    cw(0x80);   /* no rising edge: nothing */
    ck_assert_int_eq(co_402_state(&d), CO_402_FAULT);
    cw(0x00);
    cw(0x80);   /* rising edge */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    run_ms(2);
    ck_assert_int_ge(count_emcy(0x0000), 1);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
    ck_assert_uint_eq(d.node.od.ram.error_register, 0);
    to_enabled();
}
END_TEST

START_TEST(heartbeat_loss_reaction)
{
    /* Joint 2 under gravity (200 mA to hold), the factory options: the
     * heartbeat's loss stops it on the ramp and holds it, powered. */
    start(2, 200000.0f);
    pl.plant.load_mdeg_s2 = 200000.0;
    to_enabled();
    uint8_t hb = 0x05;
    put(0x77F, 1, &hb);   /* the host's heartbeat, 500 ms watched */
    run_ms(300);
    ck_assert_uint_eq(sdo_w(0x607A, 0, 230000, 4), 0);   /* moving when the host goes */
    pl.ntx = 0;
    run_ms(100);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_int_ne(fw_actuator_ref_velocity_mdeg_s(&d.act), 0);
    run_ms(200);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_int_eq(count_emcy(0x8130), 1);              /* the host is told */
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8130);    /* ... and 0x603F says why */
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_WARNING, 0);
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x07);
    int32_t stop = fw_actuator_target_mdeg(&d.act);
    ck_assert_int_lt(stop, 230000);                       /* stopped short, on the ramp */
    run_ms(2000);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert(pl.on);
    ck_assert(fw_actuator_is_enabled(&d.act));
    ck_assert_int_eq(fw_actuator_target_mdeg(&d.act), stop);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - stop), 200);   /* held */
    /* The heartbeat returns: the event clears, the drive keeps holding. */
    pl.ntx = 0;
    put(0x77F, 1, &hb);
    run_ms(2);
    ck_assert_int_eq(count_emcy(0x0000), 1);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8130));
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
    ck_assert_uint_eq(d.node.od.ram.statusword & CO_402_SW_WARNING, 0);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    /* 16: enable operation goes on from the stop point, no jump. */
    cw(0x0F);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_int_eq((int32_t)d.node.od.ram.target_position, stop);
    ck_assert_int_eq(fw_actuator_target_mdeg(&d.act), stop);
    put(0x77F, 1, &hb);
    run_ms(300);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - stop), 200);
    ck_assert_uint_eq(sdo_w(0x607A, 0, 210000, 4), 0);    /* and takes the next target */
    put(0x77F, 1, &hb);
    run_ms(400);
    put(0x77F, 1, &hb);
    run_ms(400);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - 210000), 500);
}
END_TEST

START_TEST(heartbeat_loss_outside_operation_switches_nothing)
{
    /* Switched on (no power on the output) and quick stop active: the loss is
     * reported, the state stays. */
    start(1, 180000.0f);
    cw(0x06);
    cw(0x07);
    uint8_t hb = 0x05;
    put(0x77F, 1, &hb);
    pl.ntx = 0;
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCHED_ON);
    ck_assert_int_eq(count_emcy(0x8130), 1);
    cw(0x0F);
    cw(0x0B);   /* quick stop, option 6: holding */
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    put(0x77F, 1, &hb);
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert(pl.on);
    /* 0x6007 = 1 (fault) stays available, and does what it says. */
    cw(0x0F);
    ck_assert_uint_eq(sdo_w(0x6007, 0, 1, 2), 0);
    put(0x77F, 1, &hb);
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_FAULT);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8130);
    put(0x77F, 1, &hb);
    cw(0x00);
    cw(0x80);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
}
END_TEST

START_TEST(nmt_commands_leave_the_power_alone)
{
    start(2, 200000.0f);
    pl.plant.load_mdeg_s2 = 200000.0;
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    to_enabled();
    /* Stopped, pre-operational, reset communication: the drive keeps holding. */
    static const uint8_t cmds[] = {0x02, 0x80, 0x82, 0x01};
    for (size_t i = 0; i < sizeof cmds; i++) {
        uint8_t c[2] = {cmds[i], 0};
        put(0, 2, c);
        run_ms(300);
        ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
        ck_assert(pl.on);
        ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - 200000), 200);
    }
    /* A heartbeat loss, then a communication reset: the drive holds in quick
     * stop active, the loss is over (monitoring starts again). */
    uint8_t hb = 0x05;
    put(0x77F, 1, &hb);
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8130);
    pl.ntx = 0;
    uint8_t rc[2] = {0x82, 0};
    put(0, 2, rc);
    run_ms(5);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert(pl.on);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8130));
    ck_assert_int_eq(count_emcy(0x0000), 1);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
    /* Only the reset node switches off. */
    uint8_t rn[2] = {0x81, 0};
    put(0, 2, rn);
    run_ms(2);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert(!pl.on);
}
END_TEST

START_TEST(command_timeout_object)
{
    start(1, 180000.0f);
    ck_assert_uint_eq(d.node.od.ram.cmd_timeout_ms, 0);
    ck_assert_uint_eq(fw_actuator_cmd_timeout_us(&d.act), 0);
    ck_assert_uint_eq(sdo_w(0x2040, 0, 60001, 2), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_w(0x2040, 0, 100, 4), CO_SDO_AB_LEN_HIGH);
    ck_assert_uint_eq(fw_actuator_cmd_timeout_us(&d.act), 0);
    ck_assert_uint_eq(sdo_w(0x2040, 0, 60000, 2), 0);
    ck_assert_uint_eq(fw_actuator_cmd_timeout_us(&d.act), 60000000u);
    ck_assert_uint_eq(sdo_w(0x2040, 0, 150, 2), 0);
    ck_assert_uint_eq(fw_actuator_cmd_timeout_us(&d.act), 150000u);
    uint8_t buf[4];
    size_t n = 0;
    ck_assert_uint_eq(co_node_read(&d.node, co_od_find(0x2040, 0, NULL), buf, sizeof buf, &n), 0);
    ck_assert_uint_eq(n, 2);
    ck_assert_uint_eq(co_od_decode(buf, n), 150);
    /* A reset node brings the object and the core back to the factory value. */
    uint8_t nmt[2] = {0x81, 1};
    put(0, 2, nmt);
    run_ms(2);
    ck_assert_uint_eq(d.node.od.ram.cmd_timeout_ms, 0);
    ck_assert_uint_eq(fw_actuator_cmd_timeout_us(&d.act), 0);
}
END_TEST

static void csp_target(int32_t t)
{
    uint8_t r2[4] = {(uint8_t)t, (uint8_t)(t >> 8), (uint8_t)(t >> 16), (uint8_t)(t >> 24)};
    put(0x300u + d.node.od.node_id, 4, r2);
    put(0x80, 0, NULL);
}

START_TEST(command_timeout_stops_holds_and_resumes)
{
    start(2, 180000.0f);
    pl.plant.load_mdeg_s2 = 200000.0;
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    ck_assert_uint_eq(sdo_w(0x2040, 0, 100, 2), 0);
    to_enabled();
    /* The master streams targets every 10 ms, moving up. */
    int32_t t = 180000;
    for (int k = 0; k < 50; k++) {
        t += 300;
        csp_target(t);
        run_ms(10);
    }
    ck_assert_uint_eq(fw_actuator_limits(&d.act) & FW_LIMIT_CMD_TIMEOUT, 0);
    ck_assert_int_ne(fw_actuator_ref_velocity_mdeg_s(&d.act), 0);
    /* ... and goes silent: a controlled stop, then the drive holds. */
    pl.ntx = 0;
    run_ms(100 + 50);
    ck_assert_uint_ne(fw_actuator_limits(&d.act) & FW_LIMIT_CMD_TIMEOUT, 0);
    run_ms(1000);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert(pl.on);
    ck_assert_int_eq(count_emcy(0x8A00), 1);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8A00);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_WARNING, 0);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_LIMIT, 0);
    ck_assert_int_eq(fw_actuator_ref_velocity_mdeg_s(&d.act), 0);
    int32_t held = (int32_t)d.node.od.ram.position_actual;
    ck_assert_int_le(held, t + 1000);
    run_ms(1000);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - held), 200);   /* holding */
    /* A new target resumes. */
    csp_target(held + 2000);
    for (int k = 0; k < 50; k++) {
        run_ms(10);
        csp_target(held + 2000);
    }
    ck_assert_uint_eq(fw_actuator_limits(&d.act) & FW_LIMIT_CMD_TIMEOUT, 0);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - (held + 2000)), 300);
    run_ms(30);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8A00));
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
}
END_TEST

START_TEST(rpdo_timeout_stops_and_holds)
{
    start(1, 180000.0f);
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    ck_assert_uint_eq(sdo_w(0x1401, 5, 50, 2), 0);   /* RPDO2 deadline 50 ms */
    to_enabled();
    csp_target(220000);
    run_ms(40);
    ck_assert_int_eq(fw_actuator_target_mdeg(&d.act), 220000);
    pl.ntx = 0;
    run_ms(100);
    ck_assert_int_eq(count_emcy(0x8250), 1);
    ck_assert_int_lt(fw_actuator_target_mdeg(&d.act), 200000);   /* the stop point */
    run_ms(1500);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert(pl.on);
    ck_assert_int_eq(fw_actuator_ref_velocity_mdeg_s(&d.act), 0);
    for (int k = 0; k < 75; k++) {                                /* goes on */
        csp_target(185000);
        run_ms(20);
    }
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8250));
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - 185000), 300);
}
END_TEST

START_TEST(sag_past_the_limit_raises_an_event)
{
    /* Joint 2 (limits 50 ... 310 deg) near its lower limit; its current cap
     * is lowered below what the load needs: it sags past 50 deg, powered. */
    start(2, 51000.0f);
    pl.plant.load_mdeg_s2 = 200000.0;
    to_enabled();
    run_ms(500);
    ck_assert_int_ge((int32_t)d.node.od.ram.position_actual, 50800);
    pl.ntx = 0;
    ck_assert_uint_eq(sdo_w(0x6073, 0, 100, 2), 0);   /* 150 mA: not enough */
    bool sent = false;
    for (int k = 0; k < 3000 && !sent; k++) {
        run_ms(1);
        sent = count_emcy(0x8613) > 0;
    }
    ck_assert(sent);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);   /* still driving */
    ck_assert(pl.on);
    ck_assert_int_lt((int32_t)d.node.od.ram.position_actual, JACO2_NODE2_POS_MIN_MDEG - CO_402_SAG_MARGIN_MDEG);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_WARNING, 0);
    for (int i = 0; i < pl.ntx; i++) {
        if (pl.tx[i].id == 0x82u && pl.tx[i].data[0] == 0x13 && pl.tx[i].data[1] == 0x86) {
            ck_assert_uint_eq(pl.tx[i].data[3], 0);   /* below the minimum */
            ck_assert_uint_ne(pl.tx[i].data[2] & 0x20, 0);
        }
    }
    /* The cap back: the joint climbs back inside, the event clears. */
    ck_assert_uint_eq(sdo_w(0x6073, 0, 1000, 2), 0);
    run_ms(2);
    if (co_402_state(&d) == CO_402_OPERATION_ENABLED) {
        run_ms(1500);
        ck_assert(!co_emcy_active(&d.node.emcy, 0x8613));
    }
}
END_TEST

START_TEST(following_error_holds_in_quick_stop_active)
{
    /* Joint 2 under gravity, its cap cut below the load: it cannot follow.
     * The drive stops and holds, powered, in quick stop active, even with
     * 0x605A = 2 (which would switch off after a requested quick stop). */
    start(2, 180000.0f);
    pl.plant.load_mdeg_s2 = 200000.0;
    to_enabled();
    ck_assert_uint_eq(sdo_w(0x605A, 0, 2, 2), 0);
    run_ms(300);
    pl.ntx = 0;
    ck_assert_uint_eq(sdo_w(0x6073, 0, 50, 2), 0);   /* 75 mA of the 200 needed */
    for (int k = 0; k < 3000 && co_402_state(&d) == CO_402_OPERATION_ENABLED; k++) {
        run_ms(1);
    }
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    run_ms(500);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert(pl.on);
    ck_assert_int_ne(pl.cmd_mA, 0);
    ck_assert_int_eq(count_emcy(0x8611), 1);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8611);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_OMS13, 0);
    ck_assert_uint_eq(d.node.od.ram.statusword & CO_402_SW_FAULT, 0);
    /* The cap back and enable operation: the drive goes on from where it
     * stopped (16) and climbs back to its stop point. */
    int32_t stop = fw_actuator_target_mdeg(&d.act);
    ck_assert_uint_eq(sdo_w(0x6073, 0, 1000, 2), 0);
    run_ms(1000);   /* still holding: back at the stop point */
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - stop), 500);
    cw(0x0F);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_int_eq((int32_t)d.node.od.ram.target_position, stop);
    run_ms(1500);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - stop), 500);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8611));
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
}
END_TEST

START_TEST(finger_stall_is_not_a_fault)
{
    /* A finger closing on an object: current at the cap, not moving. */
    start(7, 1000000.0f);
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    to_enabled();
    pl.ntx = 0;
    pl.plant.frozen = true;   /* the object stops the finger */
    ck_assert_uint_eq(sdo_w(0x607A, 0, 5000000, 4), 0);
    run_ms(1500);
    ck_assert(co_emcy_active(&d.node.emcy, 0x2312));
    ck_assert_int_eq(count_emcy(0x2312), 1);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert(pl.on);
    ck_assert_uint_eq(d.node.od.ram.error_code, 0);
    ck_assert_uint_eq(d.node.od.ram.statusword & CO_402_SW_FAULT, 0);
    ck_assert_int_le(abs(fw_actuator_current_cmd_mA(&d.act)), JACO2_FINGER_CURRENT_CAP_MA);
    /* ... and the next move is accepted. */
    pl.plant.frozen = false;
    ck_assert_uint_eq(sdo_w(0x607A, 0, 900000, 4), 0);
    run_ms(1500);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - 900000), 5000);
}
END_TEST

START_TEST(bad_frames_do_not_move)
{
    start(1, 180000.0f);
    uint8_t nmt[2] = {1, 1};
    put(0, 2, nmt);
    run_ms(1);
    to_enabled();
    int32_t before = fw_actuator_target_mdeg(&d.act);
    uint8_t junk[8] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
    put(0x301, 3, junk);          /* RPDO2 shorter than its mapping */
    put(0x80, 0, NULL);
    put(0x201, 1, junk);          /* RPDO1 short */
    put(0x601, 4, junk);          /* SDO short */
    put(0x123, 8, junk);          /* unknown */
    fw_can_frame_t ext;
    memset(&ext, 0, sizeof ext);
    ext.id = 0x301;
    ext.flags = FW_CAN_FLAG_EXT;
    ext.len = 4;
    pl.rx[pl.nrx++] = ext;        /* extended frame */
    run_ms(50);
    ck_assert_int_eq(fw_actuator_target_mdeg(&d.act), before);
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_uint_eq(d.node.pdo.cnt.rpdo_short, 2);
    ck_assert_uint_eq(d.node.sdo.cnt.bad_len, 1);
    ck_assert_uint_eq(d.cnt.rx_not_classic, 1);
}
END_TEST

START_TEST(reset_node_restarts_the_drive)
{
    start(1, 180000.0f);
    to_enabled();
    ck_assert_uint_eq(sdo_w(0x6073, 0, 300, 2), 0);
    uint8_t nmt[2] = {0x81, 1};
    put(0, 2, nmt);
    run_ms(2);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert(!pl.on);
    ck_assert_uint_eq(d.node.od.ram.max_current_permille, 1000);
    ck_assert_int_eq(fw_actuator_current_cap_mA(&d.act) <= JACO2_BIG_CURRENT_CAP_MA, 1);
}
END_TEST


/* Issue 14: after an NMT reset node, what the OD says is what the drive does.
 * 0x607D narrowed over SDO, reset node: the object and the core are back at
 * the factory range (a target past the narrowed maximum but within the
 * factory one is followed, one past the factory maximum is held there), and
 * a new narrowing acts on both again. */
START_TEST(reset_node_brings_the_od_and_the_drive_back_to_factory)
{
    start(2, 180000.0f);
    const int32_t narrow = 200000;
    ck_assert_uint_eq(sdo_w(0x607D, 2, (uint32_t)narrow, 4), 0);
    ck_assert_uint_eq(sdo_w(0x6080, 0, 2, 4), 0);
    ck_assert_int_eq(fw_actuator_speed_cap_mdeg_s(&d.act), 2 * 6000);
    int32_t mn, mx;
    fw_actuator_pos_limits(&d.act, &mn, &mx);
    ck_assert_int_eq(mx, narrow);
    uint8_t rn[2] = {0x81, 2};
    put(0, 2, rn);
    run_ms(2);
    /* the drive restarts switched off, as every reset node does */
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    uint8_t buf[4];
    size_t n = 0;
    ck_assert_uint_eq(co_node_read(&d.node, co_od_find(0x607D, 2, NULL), buf, sizeof buf, &n), 0);
    ck_assert_int_eq((int32_t)co_od_decode(buf, n), JACO2_NODE2_POS_MAX_MDEG);
    fw_actuator_pos_limits(&d.act, &mn, &mx);
    ck_assert_int_eq(mn, JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_int_eq(mx, JACO2_NODE2_POS_MAX_MDEG);
    /* 0x6080 (rpm of the output = 6000 mdeg/s) as the core's speed cap */
    ck_assert_uint_eq(co_node_read(&d.node, co_od_find(0x6080, 0, NULL), buf, sizeof buf, &n), 0);
    ck_assert_uint_ne(co_od_decode(buf, n), 2);
    ck_assert_int_eq(fw_actuator_speed_cap_mdeg_s(&d.act), (int32_t)co_od_decode(buf, n) * 6000);
    uint8_t start_all[2] = {1, 0};
    put(0, 2, start_all);
    run_ms(1);
    to_enabled();
    const int32_t past_narrow = narrow + 40000;   /* within the factory range */
    for (int k = 0; k < 300; k++) {
        csp_target(past_narrow);
        run_ms(10);
    }
    ck_assert_int_eq(fw_actuator_effective_target_mdeg(&d.act), past_narrow);
    ck_assert_int_le(abs((int32_t)d.node.od.ram.position_actual - past_narrow), 1000);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8612));
    /* past the factory maximum: held at it, as the OD says */
    csp_target(JACO2_NODE2_POS_MAX_MDEG + 20000);
    run_ms(10);
    ck_assert_int_eq(fw_actuator_effective_target_mdeg(&d.act), JACO2_NODE2_POS_MAX_MDEG);
    /* narrowing again acts on both */
    cw(0x06);
    ck_assert_uint_eq(sdo_w(0x607D, 2, (uint32_t)(past_narrow + 10000), 4), 0);
    fw_actuator_pos_limits(&d.act, &mn, &mx);
    ck_assert_int_eq(mx, past_narrow + 10000);
    ck_assert_int_eq((int32_t)d.node.od.ram.pos_limit_max, past_narrow + 10000);
}
END_TEST

START_TEST(every_core_fault_has_its_emcy)
{
    static const struct { uint32_t bit; uint16_t code; uint8_t er; } map[] = {
        {FW_FAULT_OVER_TEMP, 0x4310, 0x08},      {FW_FAULT_OVER_CURRENT, 0x2310, 0x02},
        {FW_FAULT_ENCODER, 0x7300, 0x80},
        {FW_FAULT_CURRENT_SENSOR, 0x7300, 0x80}, {FW_FAULT_TEMP_SENSOR, 0x7300, 0x80},
        {FW_FAULT_ACCEL, 0x7300, 0x80},          {FW_FAULT_TORQUE_SENSOR, 0x7300, 0x80},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        start(4, 180000.0f);
        to_enabled();
        pl.ntx = 0;
        d.act.faults |= map[i].bit;   /* the API cannot latch a fault on demand */
        run_ms(2);
        ck_assert_int_eq(co_402_state(&d), CO_402_FAULT);
        ck_assert_int_eq(count_emcy(map[i].code), 1);
        ck_assert_uint_eq(d.node.od.ram.error_code, map[i].code);
        ck_assert_uint_eq(d.node.od.ram.error_register, (uint8_t)(map[i].er | 0x01u));
        ck_assert_uint_eq(d.node.od.ram.error_field[0] & 0xFFFFu, map[i].code);
    }
}
END_TEST

START_TEST(speed_cap_and_stall_limits_report)
{
    start(1, 180000.0f);
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(1);
    to_enabled();
    pl.ntx = 0;
    /* A long CSP move runs at the speed cap: bit 11, EMCY 0x8400, cleared at the end. */
    ck_assert_uint_eq(sdo_w(0x607A, 0, 200000, 4), 0);
    run_ms(300);
    ck_assert_uint_ne(d.node.od.ram.statusword & CO_402_SW_LIMIT, 0);
    ck_assert(co_emcy_active(&d.node.emcy, 0x8400));
    ck_assert_int_le(abs((int32_t)d.node.od.ram.velocity_actual), JACO2_BIG_SPEED_CAP_MDEG_S + 2000);
    run_ms(1500);
    ck_assert(!co_emcy_active(&d.node.emcy, 0x8400));
    ck_assert_int_ge(count_emcy(0x0000), 1);
    /* Blocked output: current held at the cap, then stall. */
    pl.plant.frozen = true;
    ck_assert_uint_eq(sdo_w(0x607A, 0, 210000, 4), 0);
    run_ms(600);
    ck_assert(co_emcy_active(&d.node.emcy, 0x2311));
    ck_assert(co_emcy_active(&d.node.emcy, 0x2312));
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);   /* a limit, not a fault */
    ck_assert_uint_ne(d.node.od.ram.statusword & (CO_402_SW_LIMIT | CO_402_SW_WARNING),
                      0);
    ck_assert_int_le(abs((int16_t)d.node.od.ram.current_actual_permille), 1000);   /* never past 0x6075 */
}
END_TEST


/* Random frames on the node's own identifiers: nothing crashes (ASan/UBSan
 * watch), the actuator stays within its limits and caps, the SDO server
 * keeps answering. */
START_TEST(random_frames_keep_the_invariants)
{
    start(2, 180000.0f);
    uint32_t seed = 12345u;
    static const uint32_t ids[] = {0x000, 0x080, 0x202, 0x302, 0x402, 0x502, 0x602, 0x77F, 0x702,
                                   0x082, 0x182, 0x7FF};
    for (int i = 0; i < 20000; i++) {
        seed = seed * 1664525u + 1013904223u;
        fw_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = (seed >> 28) < 12u ? ids[seed >> 28] : ((seed >> 8) & 0x7FFu);
        f.len = (uint8_t)((seed >> 4) % 9u);
        for (int b = 0; b < 8; b++) {
            seed = seed * 1664525u + 1013904223u;
            f.data[b] = (uint8_t)(seed >> 24);
        }
        if (f.id == 0x000 && (f.data[0] == 0x81 || f.data[0] == 0x82) && (i & 7) != 0) {
            f.data[0] = 0x01;   /* keep resets rare so the drive gets somewhere */
        }
        pl.rx[pl.nrx++] = f;
        run_ms(1);
        int32_t p = fw_actuator_position_mdeg(&d.act);
        ck_assert_int_ge(p, JACO2_NODE2_POS_MIN_MDEG - 1000);
        ck_assert_int_le(p, JACO2_NODE2_POS_MAX_MDEG + 1000);
        ck_assert_int_le(abs(fw_actuator_current_cmd_mA(&d.act)), JACO2_BIG_CURRENT_CAP_MA);
    }
    /* The server still answers. */
    ck_assert_uint_eq(sdo_w(0x6073, 0, 900, 2), 0);
    ck_assert_uint_gt(d.node.cnt.rx_frames, 10000);
}
END_TEST


/* The statusword and error code in the OD are what the drive shows, also
 * when a target arrives after an event that changed the drive (the
 * heartbeat lost: quick stop) and before the next tick. (The drive then
 * updates only bit 10 when nothing else can have changed: this checks it
 * knows when something did.) */
START_TEST(a_target_after_an_event_leaves_the_status_current)
{
    start(5, 180000.0f);
    to_enabled();
    uint8_t go[2] = {0x01, 0x00};
    put(0x000, 2, go);   /* NMT start: the RPDOs count */
    uint8_t hb = 0x05;
    put(0x77F, 1, &hb);  /* the host's heartbeat, 500 ms watched */
    run_ms(2);
    ck_assert_int_eq(co_node_nmt(&d.node), CO_NMT_OPERATIONAL);
    const uint8_t t[4] = {0x28, 0xC3, 0x02, 0x00};   /* 181 000 mdeg */
    fw_can_frame_t target = {.id = 0x305, .len = 4, .data = {t[0], t[1], t[2], t[3]}};
    fw_can_frame_t sync = {.id = 0x080, .len = 0};
    co_402_rx(&d, &target, now);
    co_402_rx(&d, &sync, now);   /* applied at the SYNC */
    ck_assert_uint_eq(d.node.od.ram.statusword, co_402_statusword(&d));
    int ms = 0;
    while (co_402_state(&d) == CO_402_OPERATION_ENABLED && ms++ < 1000) {
        run_ms(1);
    }
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    /* the tick that lost the heartbeat made the objects before the loss */
    ck_assert_uint_ne(d.node.od.ram.statusword, co_402_statusword(&d));
    co_402_rx(&d, &target, now);
    co_402_rx(&d, &sync, now);
    ck_assert_uint_eq(d.node.od.ram.statusword, co_402_statusword(&d));
    ck_assert_uint_eq(d.node.od.ram.statusword & 0x6F, 0x07);   /* quick stop active */
    ck_assert_uint_eq(d.node.od.ram.error_code, 0x8130);
}
END_TEST

START_TEST(heartbeat_loss_quick_stop_is_not_undone_by_the_last_controlword)
{
    start(1, 180000.0f);
    ck_assert_uint_eq(sdo_w(0x6007, 0, 3, 2), 0);   /* quick stop */
    ck_assert_uint_eq(sdo_w(0x605A, 0, 6, 2), 0);   /* ... and stay in quick stop active */
    to_enabled();
    uint8_t hb = 0x05;
    put(0x77F, 1, &hb);
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    run_ms(500);
    ck_assert_int_eq(co_402_state(&d), CO_402_QUICK_STOP_ACTIVE);
    cw(0x0F);                                       /* a new command re-enables */
    ck_assert_int_eq(co_402_state(&d), CO_402_OPERATION_ENABLED);
    ck_assert_uint_eq(sdo_w(0x6007, 0, 2, 2), 0);   /* disable voltage */
    put(0x77F, 1, &hb);
    run_ms(700);
    ck_assert_int_eq(co_402_state(&d), CO_402_SWITCH_ON_DISABLED);
    ck_assert(!pl.on);
}
END_TEST


START_TEST(torque_zero_only_when_still_and_at_the_pose)
{
    with_torque = true;
    start(1, 180000.0f);                            /* joint 1: any position */
    uint8_t nmt[2] = {1, 0};
    put(0, 2, nmt);
    run_ms(300);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), 0);   /* still: zeroed */
    to_enabled();
    run_ms(300);
    ck_assert_uint_eq(sdo_w(0x607A, 0, 200000, 4), 0);
    run_ms(100);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), CO_SDO_AB_DEVICE_STATE);   /* moving */
    start(2, 200000.0f);                            /* joint 2, away from 180 deg */
    run_ms(300);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), CO_SDO_AB_DEVICE_STATE);   /* not at the pose */
    start(2, 180000.0f);
    run_ms(300);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), 0);
    with_torque = false;
}
END_TEST

/* SDO expedited read through the bus: the value (the test fails on an abort). */
static uint32_t sdo_r(uint16_t idx, uint8_t sub)
{
    uint8_t b[8] = {0x40, (uint8_t)idx, (uint8_t)(idx >> 8), sub, 0, 0, 0, 0};
    pl.ntx = 0;
    put(0x600u + d.node.od.node_id, 8, b);
    run_ms(1);
    for (int i = pl.ntx - 1; i >= 0; i--) {
        if (pl.tx[i].id == 0x580u + d.node.od.node_id) {
            ck_assert_uint_ne(pl.tx[i].data[0], 0x80);
            return co_od_decode(&pl.tx[i].data[4], 4);
        }
    }
    ck_abort_msg("no SDO answer");
    return 0;
}

/* 0x1010 keeps the torque zero (0x2030) and the accelerometer calibration
 * across a restart of the node and an NMT reset node; 0x1011 drops them at
 * the next reset; wrong signatures, a drive in operation and a board without
 * storage are refused; a record with a bad CRC gives the defaults. */
START_TEST(store_and_restore_parameters)
{
    with_torque = true;
    with_nvm = true;
    memset(nvm, 0, sizeof nvm);
    torque_bias = 1234;
    start(1, 180000.0f);
    run_ms(300);
    ck_assert_uint_eq(sdo_r(0x1010, 1), 1);        /* saves on command */
    ck_assert_uint_eq(sdo_r(0x1011, 1), 1);
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), 0);
    ck_assert_int_eq(d.act.torque.offset_mNm, 1234);
    fw_accel_cal_t cal = *fw_actuator_accel_cal(&d.act);
    cal.offset[0] = 17;
    cal.gain[2] = 1.25f;
    ck_assert_int_eq(fw_actuator_set_accel_cal(&d.act, &cal), FW_OK);
    ck_assert_uint_eq(sdo_w(0x1010, 1, 0x65766174u, 4), CO_SDO_AB_STORE);   /* "tave" */
    ck_assert_uint_eq(sdo_w(0x1010, 1, CO_OD_STORE_SIGNATURE, 4), 0);
    ck_assert_uint_eq(sdo_r(0x1010, 1), 1);        /* not the signature */
    /* a restart: the stored values come back */
    start(1, 180000.0f);
    ck_assert_int_eq(d.act.torque.offset_mNm, 1234);
    ck_assert_int_eq(fw_actuator_accel_cal(&d.act)->offset[0], 17);
    ck_assert(fw_actuator_accel_cal(&d.act)->gain[2] == 1.25f);
    /* NMT reset node: the same */
    const uint8_t reset[2] = {0x81, 1};
    put(0, 2, reset);
    run_ms(5);
    ck_assert_int_eq(d.act.torque.offset_mNm, 1234);
    /* in operation: refused, nothing written */
    const uint8_t go[2] = {1, 0};
    put(0, 2, go);
    run_ms(2);
    to_enabled();
    ck_assert_uint_eq(sdo_w(0x1010, 1, CO_OD_STORE_SIGNATURE, 4), CO_SDO_AB_DEVICE_STATE);
    ck_assert_uint_eq(sdo_w(0x1011, 1, CO_OD_RESTORE_SIGNATURE, 4), CO_SDO_AB_DEVICE_STATE);
    cw(0x06);
    /* 0x1011: the values in use stay until the next reset */
    ck_assert_uint_eq(sdo_w(0x1011, 1, CO_OD_STORE_SIGNATURE, 4), CO_SDO_AB_STORE);
    ck_assert_uint_eq(sdo_w(0x1011, 1, CO_OD_RESTORE_SIGNATURE, 4), 0);
    ck_assert_int_eq(d.act.torque.offset_mNm, 1234);
    put(0, 2, reset);
    run_ms(5);
    ck_assert_int_eq(d.act.torque.offset_mNm, 0);
    ck_assert_int_eq(fw_actuator_accel_cal(&d.act)->offset[0], 0);
    /* a corrupt record: the defaults */
    run_ms(400);                                   /* still again, for the zero */
    ck_assert_uint_eq(sdo_w(0x2030, 0, 1, 1), 0);
    ck_assert_int_eq(d.act.torque.offset_mNm, 1234);
    ck_assert_uint_eq(sdo_w(0x1010, 1, CO_OD_STORE_SIGNATURE, 4), 0);
    nvm[33] ^= 0x10;
    start(1, 180000.0f);
    ck_assert_int_eq(d.act.torque.offset_mNm, 0);
    /* no storage on the board: 0x08000020 */
    with_nvm = false;
    start(1, 180000.0f);
    ck_assert_uint_eq(sdo_w(0x1010, 1, CO_OD_STORE_SIGNATURE, 4), CO_SDO_AB_STORE);
    with_torque = false;
    torque_bias = 0;
}
END_TEST

static Suite *co_402_suite(void)
{
    Suite *s = suite_create("co_402");
    TCase *t = tcase_create("drive");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, init_refuses_bad_node);
    tcase_add_test(t, od_factory_limits_equal_the_cores);
    tcase_add_test(t, boot_state_and_statusword);
    tcase_add_test(t, state_machine_walk);
    tcase_add_test(t, quick_stop_options);
    tcase_add_test(t, csp_moves_under_sync_and_stops_at_the_limit);
    tcase_add_test(t, position_limit_writes);
    tcase_add_test(t, caps_and_manufacturer_objects);
    tcase_add_test(t, profile_position_move);
    tcase_add_test(t, fault_and_reset);
    tcase_add_test(t, heartbeat_loss_reaction);
    tcase_add_test(t, heartbeat_loss_outside_operation_switches_nothing);
    tcase_add_test(t, command_timeout_object);
    tcase_add_test(t, nmt_commands_leave_the_power_alone);
    tcase_add_test(t, command_timeout_stops_holds_and_resumes);
    tcase_add_test(t, sag_past_the_limit_raises_an_event);
    tcase_add_test(t, rpdo_timeout_stops_and_holds);
    tcase_add_test(t, finger_stall_is_not_a_fault);
    tcase_add_test(t, following_error_holds_in_quick_stop_active);
    tcase_add_test(t, bad_frames_do_not_move);
    tcase_add_test(t, reset_node_restarts_the_drive);
    tcase_add_test(t, reset_node_brings_the_od_and_the_drive_back_to_factory);
    tcase_add_test(t, every_core_fault_has_its_emcy);
    tcase_add_test(t, speed_cap_and_stall_limits_report);
    tcase_add_test(t, random_frames_keep_the_invariants);
    tcase_add_test(t, torque_zero_only_when_still_and_at_the_pose);
    tcase_add_test(t, store_and_restore_parameters);
    tcase_add_test(t, heartbeat_loss_quick_stop_is_not_undone_by_the_last_controlword);
    tcase_add_test(t, a_target_after_an_event_leaves_the_status_current);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_402_suite)
