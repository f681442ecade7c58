/*
 * test_fw_actuator.c -- the actuator's rules end to end, closed loop on the
 * reference plant of each type (sim/physics/ref_plant.h).
 */
#include <signal.h>
#include <stdlib.h>
#include <string.h>

#include "support/fake_hal.h"
#include "fw_actuator.h"
#include "unit.h"

#define TICK_HZ ((unsigned)FW_CFG_TICK_HZ)
#define SEC(s) ((unsigned)((s) * (double)TICK_HZ))

static fake_hal_t fk;
static fw_actuator_t act;

static int32_t absi(int32_t x) { return x < 0 ? -x : x; }

static void setup_node(uint8_t node, int32_t pos, bool optional)
{
    fake_hal_setup(&fk, &act, node, pos, optional);
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_OK);
}

/* ---- configuration -------------------------------------------------------- */

START_TEST(test_config_default_every_node)
{
    for (uint8_t n = 1; n <= 9; n++) {
        fw_actuator_cfg_t cfg;
        ck_assert_int_eq(fw_actuator_config_default(&cfg, n), FW_OK);
        ck_assert_int_eq(fw_actuator_config_check(&cfg), FW_OK);
        const fw_actuator_type_t want = n <= 3 ? FW_TYPE_BIG : (n <= 6 ? FW_TYPE_SMALL : FW_TYPE_FINGER);
        ck_assert_int_eq(cfg.type, want);
    }
    fw_actuator_cfg_t cfg;
    memset(&cfg, 0x5a, sizeof(cfg));
    ck_assert_int_eq(fw_actuator_config_default(&cfg, 0), FW_ERR_INVALID);
    ck_assert_int_eq(fw_actuator_config_default(&cfg, 10), FW_ERR_INVALID);
    ck_assert_uint_eq(cfg.node_index, 0x5a); /* untouched on refusal */
}
END_TEST

START_TEST(test_init_refuses_bad_config)
{
    fake_hal_init(&fk, 180000);
    const fw_hal_t h = fake_hal_table(&fk, true);
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 2);
    cfg.pos_max_mdeg = 311000; /* wider than the seed's 310 deg */
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_HIGH);
    fw_actuator_config_default(&cfg, 2);
    cfg.pos_min_mdeg = 49000;
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_LOW);
    fw_actuator_config_default(&cfg, 2);
    cfg.speed_cap_mdeg_s = 36001;
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_HIGH);
    fw_actuator_config_default(&cfg, 5);
    cfg.current_cap_mA = 1601;
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_HIGH);
    fw_actuator_config_default(&cfg, 5);
    cfg.type = FW_TYPE_BIG; /* node 5 is small */
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_INVALID);
    fw_actuator_config_default(&cfg, 8);
    cfg.thermal.max_dC = 801;
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_HIGH);
    fw_actuator_config_default(&cfg, 8);
    cfg.gains.kv_mA_per_mdeg_s = -1.0f;
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, 0), FW_ERR_TOO_LOW);
}
END_TEST

START_TEST(test_init_leaves_output_off)
{
    fake_hal_setup(&fk, &act, 1, 0, true);
    ck_assert(!fk.out_enabled);
    ck_assert(!fw_actuator_is_enabled(&act));
    fake_hal_run(&fk, &act, 100);
    ck_assert_int_eq(fk.max_abs_out_mA, 0);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
}
END_TEST

/* ---- position limits ------------------------------------------------------ */

/* Drive node's target far beyond max at full speed; the actuator must stop
 * at max without the reference ever passing it, the actual position within
 * a few mdeg, and say "limit active". */
static void check_stop_at_max(uint8_t node, int32_t start, int32_t beyond, int32_t tol_mdeg)
{
    setup_node(node, start, true);
    int32_t min;
    int32_t max;
    fw_actuator_pos_limits(&act, &min, &max);
    ck_assert_int_eq(fw_actuator_set_target(&act, beyond, fk.now_us), FW_OK);
    int32_t peak_ref = INT32_MIN;
    int32_t peak_pos = INT32_MIN;
    bool saw_cap = false;
    for (unsigned k = 0; k < SEC(60); k++) {
        fake_hal_step(&fk, &act);
        if (fw_actuator_reference_mdeg(&act) > peak_ref) {
            peak_ref = fw_actuator_reference_mdeg(&act);
        }
        if (fw_actuator_position_mdeg(&act) > peak_pos) {
            peak_pos = fw_actuator_position_mdeg(&act);
        }
        saw_cap |= (fw_actuator_limits(&act) & FW_LIMIT_SPEED) != 0u;
        if (fw_actuator_reference_mdeg(&act) == max && fw_actuator_ref_velocity_mdeg_s(&act) == 0 &&
            absi(fw_actuator_position_mdeg(&act) - max) < tol_mdeg && k > SEC(1)) {
            fake_hal_run(&fk, &act, SEC(0.5));
            break;
        }
    }
    ck_assert_msg(saw_cap, "the move never reached the speed cap");
    ck_assert_int_le(peak_ref, max);
    ck_assert_msg(peak_pos <= max + tol_mdeg, "overshoot: peak %d max %d", peak_pos, max);
    ck_assert_int_eq(fw_actuator_reference_mdeg(&act), max);
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - max), tol_mdeg);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_POS_MAX);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
}

START_TEST(test_joint2_stops_at_max_full_speed)
{
    check_stop_at_max(2, 290000, 400000, 20);
}
END_TEST

START_TEST(test_joint3_stops_at_min_full_speed)
{
    setup_node(3, 40000, true);
    ck_assert_int_eq(fw_actuator_set_target(&act, -50000, fk.now_us), FW_OK);
    int32_t low = INT32_MAX;
    for (unsigned k = 0; k < SEC(3); k++) {
        fake_hal_step(&fk, &act);
        if (fw_actuator_position_mdeg(&act) < low) {
            low = fw_actuator_position_mdeg(&act);
        }
        ck_assert_int_ge(fw_actuator_reference_mdeg(&act), JACO2_NODE3_POS_MIN_MDEG);
    }
    ck_assert_int_ge(low, JACO2_NODE3_POS_MIN_MDEG - 20);
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - JACO2_NODE3_POS_MIN_MDEG), 20);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_POS_MIN);
}
END_TEST

START_TEST(test_joint5_stops_at_max_full_speed)
{
    check_stop_at_max(5, 9950000, 12000000, 20);
}
END_TEST

START_TEST(test_finger_stops_at_travel_end_full_speed)
{
    check_stop_at_max(8, 1000000, 9000000, 2000);
}
END_TEST

START_TEST(test_target_inside_reached_exactly)
{
    setup_node(4, 0, true);
    ck_assert_int_eq(fw_actuator_set_target(&act, 30000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(2.5));
    ck_assert_int_eq(fw_actuator_reference_mdeg(&act), 30000);
    ck_assert(fw_actuator_target_reached(&act));
    ck_assert_int_eq(fw_actuator_effective_target_mdeg(&act), 30000);
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - 30000), 5);
    fw_actuator_set_target(&act, 40000, fk.now_us);
    fake_hal_step(&fk, &act);
    ck_assert(!fw_actuator_target_reached(&act));
    ck_assert_uint_eq(fw_actuator_limits(&act) & (FW_LIMIT_POS_MAX | FW_LIMIT_POS_MIN), 0);
}
END_TEST

START_TEST(test_powered_up_outside_only_moves_back)
{
    setup_node(2, 320000, true); /* joint 2 above its 310 deg */
    ck_assert(fw_actuator_limits(&act) == 0 || 1);
    fake_hal_step(&fk, &act);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_OUTSIDE);
    ck_assert_int_eq(fw_actuator_set_target(&act, 330000, fk.now_us), FW_ERR_AWAY);
    ck_assert_int_eq(fw_actuator_last_refusal(&act), FW_ERR_AWAY);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_le(fw_actuator_position_mdeg(&act), 320000 + 5);
    ck_assert_int_eq(fw_actuator_set_target(&act, 200000, fk.now_us), FW_OK);
    int32_t prev = fw_actuator_reference_mdeg(&act);
    for (unsigned k = 0; k < SEC(5); k++) {
        fake_hal_step(&fk, &act);
        const int32_t r = fw_actuator_reference_mdeg(&act);
        ck_assert_int_le(r, prev); /* only back toward the range */
        prev = r;
        ck_assert_int_le(fw_actuator_position_mdeg(&act), 320000 + 5);
    }
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - 200000), 10);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_OUTSIDE, 0);
    /* back inside: the normal limits apply again */
    ck_assert_int_eq(fw_actuator_set_target(&act, 330000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(5));
    ck_assert_int_le(fw_actuator_position_mdeg(&act), JACO2_NODE2_POS_MAX_MDEG + 20);
}
END_TEST

START_TEST(test_limits_narrow_never_widen_past_seed)
{
    setup_node(2, 180000, true);
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, JACO2_NODE2_POS_MIN_MDEG - 1, 300000), FW_ERR_TOO_LOW);
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, 60000, JACO2_NODE2_POS_MAX_MDEG + 1), FW_ERR_TOO_HIGH);
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, 200000, 200000), FW_ERR_INVALID);
    /* excluding where the actuator is, while enabled */
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, 60000, 170000), FW_ERR_STATE);
    ck_assert_int_eq(fw_actuator_last_refusal(&act), FW_ERR_STATE);
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, 100000, 200000), FW_OK);
    ck_assert_int_eq(fw_actuator_set_target(&act, 250000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(3));
    ck_assert_int_le(fw_actuator_position_mdeg(&act), 200000 + 20);
    ck_assert_int_ge(fw_actuator_position_mdeg(&act), 200000 - 20);
    /* widening back up to the seed's values is allowed */
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, JACO2_NODE2_POS_MIN_MDEG, JACO2_NODE2_POS_MAX_MDEG), FW_OK);
    int32_t mn;
    int32_t mx;
    fw_actuator_pos_limits(&act, &mn, &mx);
    ck_assert_int_eq(mn, JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_int_eq(mx, JACO2_NODE2_POS_MAX_MDEG);
}
END_TEST

START_TEST(test_narrowed_while_disabled_outside_only_moves_back)
{
    setup_node(1, 50000, true);
    fw_actuator_disable(&act);
    /* disabled, a range that excludes where the joint is, is accepted */
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, -20000, 20000), FW_OK);
    fake_hal_step(&fk, &act);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_OUTSIDE);
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_set_target(&act, 60000, fk.now_us), FW_ERR_AWAY);
    ck_assert_int_eq(fw_actuator_set_target(&act, 0, fk.now_us), FW_OK);
    int32_t prev = fw_actuator_reference_mdeg(&act);
    for (unsigned k = 0; k < SEC(3); k++) {
        fake_hal_step(&fk, &act);
        ck_assert_int_le(fw_actuator_reference_mdeg(&act), prev);
        prev = fw_actuator_reference_mdeg(&act);
    }
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act)), 10);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_OUTSIDE, 0);
}
END_TEST

START_TEST(test_thermal_model_without_sensor)
{
    /* no temperature sensor: the model runs on the configured ambient */
    fake_hal_init(&fk, 0);
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 1);
    cfg.thermal.tau_ms = 1000;
    cfg.thermal.rise_dC_per_A2 = 200;
    fake_hal_plant(&fk, cfg.type, 0);
    fk.plant.wall_on = true;
    fk.plant.wall_mdeg = 1000.0;
    const fw_hal_t h = fake_hal_table(&fk, false);
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_temperature_dC(&act), 250);
    fw_actuator_set_target(&act, 50000, fk.now_us);
    fake_hal_run(&fk, &act, SEC(5));
    /* 1.5 A held: 45 degC of rise over 25 degC ambient */
    ck_assert_int_gt(fw_actuator_winding_temp_dC(&act), 250 + 400);
    ck_assert_int_lt(fw_actuator_winding_temp_dC(&act), 250 + 460);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
}
END_TEST

START_TEST(test_narrow_in_motion_refused_when_it_cannot_stop)
{
    setup_node(1, 0, true);
    ck_assert_int_eq(fw_actuator_set_target(&act, 100000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(1.0)); /* at 36 deg/s, near 30 deg */
    const int32_t ref = fw_actuator_reference_mdeg(&act);
    /* a max just ahead: the stopping distance at 144 deg/s^2 is 4.5 deg */
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, -100000, ref + 1000), FW_ERR_STATE);
    ck_assert_int_eq(fw_actuator_set_pos_limits(&act, -100000, ref + 10000), FW_OK);
    int32_t peak = INT32_MIN;
    for (unsigned k = 0; k < SEC(2); k++) {
        fake_hal_step(&fk, &act);
        ck_assert_int_le(fw_actuator_reference_mdeg(&act), ref + 10000);
        if (fw_actuator_position_mdeg(&act) > peak) {
            peak = fw_actuator_position_mdeg(&act);
        }
    }
    ck_assert_int_le(peak, ref + 10000 + 20);
}
END_TEST

/* ---- speed cap ------------------------------------------------------------ */

static void check_speed_cap(uint8_t node, int32_t start, int32_t target, int32_t cap)
{
    setup_node(node, start, true);
    ck_assert_int_eq(fw_actuator_speed_cap_mdeg_s(&act), cap);
    ck_assert_int_eq(fw_actuator_set_speed_cap(&act, cap + 1), FW_ERR_TOO_HIGH);
    ck_assert_int_eq(fw_actuator_set_speed_cap(&act, 0), FW_ERR_TOO_LOW);
    ck_assert_int_eq(fw_actuator_set_target(&act, target, fk.now_us), FW_OK);
    int32_t fastest = 0;
    int32_t last = fw_actuator_position_mdeg(&act);
    const unsigned win = TICK_HZ / 10u; /* measured over 100 ms windows */
    for (unsigned k = 1; k <= SEC(4); k++) {
        fake_hal_step(&fk, &act);
        ck_assert_int_le(absi(fw_actuator_ref_velocity_mdeg_s(&act)), cap);
        if (k % win == 0u) {
            const int32_t p = fw_actuator_position_mdeg(&act);
            const int32_t v = absi(p - last) * 10;
            if (v > fastest) {
                fastest = v;
            }
            last = p;
        }
    }
    ck_assert_int_le(fastest, cap + cap / 100);  /* the actuator too, within 1 % */
    ck_assert_int_ge(fastest, cap - cap / 50);   /* and it did run at the cap */
    /* a lower cap is obeyed */
    ck_assert_int_eq(fw_actuator_set_speed_cap(&act, cap / 2), FW_OK);
    /* reached by braking at the acceleration limit, then never exceeded */
    const unsigned settle =
        (unsigned)((double)cap / 2.0 / fw_actuator_accel_limit_mdeg_s2(&act) * TICK_HZ) + 2u;
    int32_t prev = fw_actuator_ref_velocity_mdeg_s(&act);
    for (unsigned k = 0; k < SEC(2); k++) {
        fake_hal_step(&fk, &act);
        const int32_t v = fw_actuator_ref_velocity_mdeg_s(&act);
        if (k >= settle) {
            ck_assert_int_le(absi(v), cap / 2);
        } else {
            ck_assert_int_le(absi(v), absi(prev)); /* only slowing down */
        }
        prev = v;
    }
    ck_assert_int_eq(fw_actuator_set_target(&act, start, fk.now_us), FW_OK);
    for (unsigned k = 0; k < SEC(2); k++) {
        fake_hal_step(&fk, &act);
        ck_assert_int_le(absi(fw_actuator_ref_velocity_mdeg_s(&act)), cap / 2);
    }
}

START_TEST(test_speed_cap_big)
{
    check_speed_cap(1, 0, 1000000, JACO2_BIG_SPEED_CAP_MDEG_S);
}
END_TEST

START_TEST(test_speed_cap_small)
{
    check_speed_cap(6, 0, -1000000, JACO2_SMALL_SPEED_CAP_MDEG_S);
}
END_TEST

START_TEST(test_speed_cap_finger)
{
    /* 1798 rpm of the finger motor, just below 30 mm/s (docs/decisions.md) */
    check_speed_cap(7, 100000, JACO2_FINGER_TRAVEL_MDEG, JACO2_FINGER_SPEED_CAP_MDEG_S);
}
END_TEST

/* ---- current cap, stall --------------------------------------------------- */

START_TEST(test_current_never_above_cap)
{
    const int32_t caps[3] = JACO2_CURRENT_CAP_MA_BY_KIND;
    const uint8_t nodes[3] = {2, 4, 9};
    for (int t = 0; t < 3; t++) {
        const int32_t start = nodes[t] == 9 ? 3000000 : 180000;
        setup_node(nodes[t], start, true);
        fk.plant.wall_on = true; /* an obstacle just ahead */
        fk.plant.wall_mdeg = start + (nodes[t] == 9 ? 100000.0 : 2000.0);
        fw_actuator_set_target(&act, nodes[t] == 9 ? 6000000 : 300000, fk.now_us);
        fake_hal_run(&fk, &act, SEC(1));
        ck_assert_int_le(fk.max_abs_out_mA, caps[t]);
        ck_assert_int_eq(fk.max_abs_out_mA, caps[t]); /* it did reach the cap */
        ck_assert(fw_actuator_limits(&act) & FW_LIMIT_CURRENT);
        ck_assert_int_eq(fw_actuator_set_current_cap(&act, caps[t] + 1), FW_ERR_TOO_HIGH);
        ck_assert_int_eq(fw_actuator_set_current_cap(&act, -1), FW_ERR_TOO_LOW);
        ck_assert_int_eq(fw_actuator_set_current_cap(&act, 700), FW_OK);
        fk.max_abs_out_mA = 0;
        fake_hal_run(&fk, &act, SEC(0.02));
        ck_assert_int_eq(fk.max_abs_out_mA, 700);
    }
}
END_TEST

START_TEST(test_stall_holds_at_cap_flagged)
{
    /* a finger closing on an object at 3000 deg of the motor */
    setup_node(7, 1000000, true);
    fk.plant.wall_on = true;
    fk.plant.wall_mdeg = 3000000.0;
    ck_assert_int_eq(fw_actuator_set_target(&act, JACO2_FINGER_TRAVEL_MDEG, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(2));
    ck_assert_int_eq(fw_actuator_faults(&act), 0); /* no following error */
    ck_assert(fw_actuator_is_enabled(&act));
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_STALL);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_CURRENT);
    ck_assert_int_eq(fk.out_mA, JACO2_FINGER_CURRENT_CAP_MA); /* holds at the cap */
    ck_assert_int_le(fw_actuator_position_mdeg(&act), 3000000);
    fake_hal_run(&fk, &act, SEC(3));
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert_int_eq(fk.out_mA, JACO2_FINGER_CURRENT_CAP_MA);
    /* opening again clears the stall */
    ck_assert_int_eq(fw_actuator_set_target(&act, 1000000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(1));
    ck_assert_uint_eq(fw_actuator_limits(&act) & (FW_LIMIT_STALL | FW_LIMIT_CURRENT), 0);
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - 1000000), 2000);
}
END_TEST

START_TEST(test_joint_stall_against_obstacle)
{
    setup_node(1, 0, true);
    fk.plant.wall_on = true;
    fk.plant.wall_mdeg = 20000.0;
    ck_assert_int_eq(fw_actuator_set_target(&act, 90000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(3));
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_STALL);
    ck_assert_int_eq(fk.out_mA, JACO2_BIG_CURRENT_CAP_MA);
}
END_TEST

/* ---- thermal derating and over-temperature ---------------------------------- */

START_TEST(test_derating_lowers_cap)
{
    setup_node(3, 180000, true);
    fk.temp_dC = 650;
    fake_hal_run(&fk, &act, 5);
    ck_assert_int_eq(fw_actuator_derated_cap_mA(&act), JACO2_BIG_CURRENT_CAP_MA);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_DERATING, 0);
    fk.temp_dC = 750; /* halfway from 70 to 80 degC */
    fake_hal_run(&fk, &act, 5);
    ck_assert_int_le(absi(fw_actuator_derated_cap_mA(&act) - 750), 5);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_DERATING);
    fk.plant.wall_on = true;
    fk.plant.wall_mdeg = 182000.0;
    fw_actuator_set_target(&act, 300000, fk.now_us);
    fk.max_abs_out_mA = 0;
    fake_hal_run(&fk, &act, SEC(1));
    ck_assert_int_le(fk.max_abs_out_mA, 751); /* the cap at 75.0 degC */
    ck_assert_int_ge(fk.max_abs_out_mA, 700);
    ck_assert_int_le(fw_actuator_current_cap_mA(&act), 760);
    /* a set cap lower than the derated one wins */
    fw_actuator_set_current_cap(&act, 300);
    fake_hal_run(&fk, &act, 3);
    ck_assert_int_eq(fw_actuator_current_cap_mA(&act), 300);
}
END_TEST

START_TEST(test_over_temp_fault_latches_and_needs_cooling)
{
    setup_node(6, 0, true);
    fk.temp_dC = 800;
    fake_hal_step(&fk, &act);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_OVER_TEMP);
    ck_assert(!fk.out_enabled);
    ck_assert_int_eq(fk.out_mA, 0);
    ck_assert(!fw_actuator_is_enabled(&act));
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_ERR_FAULT);
    ck_assert_int_eq(fw_actuator_set_target(&act, 1000, fk.now_us), FW_ERR_FAULT);
    fk.temp_dC = 750; /* cooler, not below 80 - 10 degC */
    fake_hal_run(&fk, &act, 10);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_OVER_TEMP); /* latched */
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_ERR_TOO_HOT);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_OVER_TEMP);
    fk.temp_dC = 690;
    fake_hal_run(&fk, &act, 10);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_OK);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(!fw_actuator_is_enabled(&act)); /* reset does not enable */
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_OK);
    ck_assert(fk.out_enabled);
}
END_TEST

START_TEST(test_i2r_heating_derates_before_fault)
{
    /* the model alone (sensor at 60 degC) heats the winding under a held
     * stall current: derating must bring the current down before 80 degC */
    setup_node(1, 0, true);
    fw_thermal_params_t p = *fw_actuator_thermal_params(&act);
    p.tau_ms = 2000;
    p.rise_dC_per_A2 = 200; /* 45 degC at 1.5 A */
    ck_assert_int_eq(fw_actuator_set_thermal_params(&act, &p), FW_OK);
    fk.temp_dC = 600;
    fk.plant.wall_on = true;
    fk.plant.wall_mdeg = 10000.0;
    fw_actuator_set_target(&act, 90000, fk.now_us);
    int16_t hottest = 0;
    for (unsigned k = 0; k < SEC(20); k++) {
        fake_hal_step(&fk, &act);
        const int16_t t = fw_actuator_winding_temp_dC(&act);
        if (t > hottest) {
            hottest = t;
        }
    }
    ck_assert_int_gt(hottest, 700); /* it did heat into the derating band */
    ck_assert_int_lt(hottest, 800); /* and derating kept it below the fault */
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_DERATING);
    ck_assert_int_lt(fk.out_mA, JACO2_BIG_CURRENT_CAP_MA);
}
END_TEST

START_TEST(test_thermal_params_safe_bounds)
{
    setup_node(1, 0, true);
    fw_thermal_params_t p = *fw_actuator_thermal_params(&act);
    ck_assert_int_eq(p.start_dC, 700);
    ck_assert_int_eq(p.max_dC, 800);
    p.max_dC = 810;
    ck_assert_int_eq(fw_actuator_set_thermal_params(&act, &p), FW_ERR_TOO_HIGH);
    p = *fw_actuator_thermal_params(&act);
    p.start_dC = 790;
    ck_assert_int_eq(fw_actuator_set_thermal_params(&act, &p), FW_ERR_TOO_HIGH);
    p.start_dC = 600;
    ck_assert_int_eq(fw_actuator_set_thermal_params(&act, &p), FW_OK);
    ck_assert_int_eq(fw_actuator_thermal_params(&act)->start_dC, 600);
}
END_TEST

/* ---- following error, command timeout ------------------------------------- */

START_TEST(test_following_error_stops_and_holds_powered)
{
    /* joint 2 holds against gravity; its cap is then cut below what the load
     * needs: it sags away from the reference. Output off would let it fall:
     * the drive stops its reference and holds, powered, at the cap */
    setup_node(2, 180000, true);
    fk.plant.load_mdeg_s2 = 400000.0; /* 400 mA to hold */
    fake_hal_run(&fk, &act, SEC(1));
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - 180000), 20);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert_int_eq(fw_actuator_set_current_cap(&act, 100), FW_OK);
    unsigned k = 0;
    while (k < SEC(2) && (fw_actuator_limits(&act) & FW_LIMIT_FOLLOWING) == 0u) {
        fake_hal_step(&fk, &act);
        k++;
    }
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_FOLLOWING);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    /* as soon as the window (5 deg) was exceeded for 50 ms */
    ck_assert_int_gt(fw_actuator_position_mdeg(&act), 180000 - 5000 - 3000);
    ck_assert_int_lt(fw_actuator_position_mdeg(&act), 180000 - 5000);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert(fk.out_enabled);                          /* never let go */
    ck_assert(fw_actuator_is_enabled(&act));
    ck_assert_int_le(absi(fk.out_mA), 100);             /* within the cap */
    ck_assert_int_ne(fk.out_mA, 0);                     /* pushing against the load */
    ck_assert_int_eq(fw_actuator_ref_velocity_mdeg_s(&act), 0);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_FOLLOWING);   /* held until a target */
    /* the cap back, a new target: the hold ends, the joint climbs back */
    ck_assert_int_eq(fw_actuator_set_current_cap(&act, JACO2_BIG_CURRENT_CAP_MA), FW_OK);
    ck_assert_int_eq(fw_actuator_set_target(&act, 180000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(0.02));
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_FOLLOWING, 0);
}
END_TEST

START_TEST(test_blocked_output_is_a_stall_not_a_following_error)
{
    /* an output that does not move at full current looks like an obstacle:
     * the reference is held at the stall window, the drive holds at the cap */
    setup_node(4, 0, true);
    fk.plant.frozen = true;
    ck_assert_int_eq(fw_actuator_set_target(&act, 90000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(1.5));
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_STALL);
    ck_assert_int_le(fw_actuator_reference_mdeg(&act), 1000 + 100);
}
END_TEST

START_TEST(test_backdriven_holds_following)
{
    setup_node(2, 180000, true);
    fake_hal_run(&fk, &act, SEC(0.2));
    fk.plant.load_mdeg_s2 = -5.0e6; /* pushed hard, beyond the cap */
    fake_hal_run(&fk, &act, SEC(2));
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_FOLLOWING);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(fk.out_enabled);
    ck_assert_int_le(absi(fk.out_mA), fw_actuator_current_cap_mA(&act));
}
END_TEST

START_TEST(test_cmd_timeout_controlled_stop_and_hold)
{
    setup_node(1, 0, true);
    ck_assert_int_eq(fw_actuator_set_cmd_timeout(&act, 60000001u, fk.now_us), FW_ERR_TOO_HIGH);
    ck_assert_int_eq(fw_actuator_set_cmd_timeout(&act, 100000u, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_set_target(&act, 100000, fk.now_us), FW_OK);
    for (unsigned k = 0; k < SEC(1); k++) { /* the master refreshes */
        fake_hal_step(&fk, &act);
        fw_actuator_command_refresh(&act, fk.now_us);
    }
    ck_assert_int_ge(fw_actuator_ref_velocity_mdeg_s(&act), 35000);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_CMD_TIMEOUT, 0);
    /* the master goes silent */
    int32_t v_prev = fw_actuator_ref_velocity_mdeg_s(&act);
    const float dv_max = (float)fw_actuator_accel_limit_mdeg_s2(&act) / (float)TICK_HZ;
    for (unsigned k = 0; k < SEC(1); k++) {
        fake_hal_step(&fk, &act);
        const int32_t v = fw_actuator_ref_velocity_mdeg_s(&act);
        ck_assert_int_le(absi(v - v_prev), (int32_t)(dv_max * 1.05f) + 1); /* controlled */
        v_prev = v;
    }
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_CMD_TIMEOUT);
    ck_assert_int_eq(fw_actuator_ref_velocity_mdeg_s(&act), 0);
    const int32_t held = fw_actuator_position_mdeg(&act);
    ck_assert_int_lt(held, 100000 - 10000); /* stopped short of the target */
    fake_hal_run(&fk, &act, SEC(1));
    ck_assert_int_le(absi(fw_actuator_position_mdeg(&act) - held), 5); /* holds */
    ck_assert_int_eq(fw_actuator_faults(&act), 0); /* not a fault */
    ck_assert(fw_actuator_is_enabled(&act));
    /* a fresh command resumes */
    ck_assert_int_eq(fw_actuator_set_target(&act, 100000, fk.now_us), FW_OK);
    fake_hal_step(&fk, &act);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_CMD_TIMEOUT, 0);
}
END_TEST

START_TEST(test_cmd_timeout_across_time_wrap)
{
    fake_hal_init(&fk, 0);
    fk.now_us = 0xFFFFFFFFu - 50000u; /* the uint32 clock wraps in 50 ms */
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 1);
    cfg.cmd_timeout_us = 200000u;
    fake_hal_plant(&fk, FW_TYPE_BIG, 0);
    const fw_hal_t h = fake_hal_table(&fk, true);
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_enable(&act, fk.now_us), FW_OK);
    fw_actuator_set_target(&act, 10000, fk.now_us);
    fake_hal_run(&fk, &act, SEC(0.15)); /* past the wrap, before the timeout */
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_CMD_TIMEOUT, 0);
    fake_hal_run(&fk, &act, SEC(0.1));
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_CMD_TIMEOUT);
}
END_TEST

/* ---- faults vs limits, sensors -------------------------------------------- */

START_TEST(test_limit_is_not_a_fault)
{
    setup_node(2, 300000, true);
    fw_actuator_set_target(&act, 400000, fk.now_us);
    fake_hal_run(&fk, &act, SEC(2));
    ck_assert(fw_actuator_limits(&act) & FW_LIMIT_POS_MAX);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert(fw_actuator_is_enabled(&act));
    ck_assert(fk.out_enabled);
    /* the limit clears by itself when the target comes back inside */
    fw_actuator_set_target(&act, 250000, fk.now_us);
    fake_hal_step(&fk, &act);
    ck_assert_uint_eq(fw_actuator_limits(&act) & FW_LIMIT_POS_MAX, 0);
}
END_TEST

START_TEST(test_encoder_failure)
{
    setup_node(1, 0, true);
    fake_hal_run(&fk, &act, 10);
    fk.enc_rc = FW_ERR_HAL; /* one glitch: counted, ridden out */
    fake_hal_step(&fk, &act);
    fk.enc_rc = FW_OK;
    fake_hal_run(&fk, &act, 10);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    ck_assert_uint_eq(fw_actuator_counters(&act)->encoder_errors, 1);
    fk.enc_rc = FW_ERR_SENSOR; /* a dead encoder */
    fake_hal_run(&fk, &act, FW_ACTUATOR_SENSOR_FAIL_TICKS);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ENCODER);
    ck_assert(!fk.out_enabled);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_ERR_SENSOR);
    fk.enc_rc = FW_OK;
    fake_hal_step(&fk, &act);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_OK);
}
END_TEST

START_TEST(test_encoder_jump_faults)
{
    setup_node(4, 0, true);
    fake_hal_run(&fk, &act, 10);
    fk.plant_on = false;
    fk.pos_mdeg = 5000000; /* 5000 deg in one tick */
    fake_hal_run(&fk, &act, FW_ACTUATOR_SENSOR_FAIL_TICKS);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ENCODER);
}
END_TEST

START_TEST(test_encoder_jumps_while_faulted_keep_the_velocity_bounded)
{
    /* with the encoder fault latched every read is taken (the position
     * followed): jumps across the int32 range must not take the velocity
     * estimate past the largest step a motion makes in a tick (before, it
     * reached 1e12 mdeg/s, and 0x606C its conversion to int32, undefined) */
    setup_node(4, 0, true);
    fake_hal_run(&fk, &act, 10);
    fk.plant_on = false;
    fk.pos_mdeg = 5000000;
    fake_hal_run(&fk, &act, FW_ACTUATOR_SENSOR_FAIL_TICKS);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ENCODER);
    const float dt = 1.0f / (float)FW_CFG_TICK_HZ;
    const float bound = 20.0f * (float)act.type->speed_cap_mdeg_s + 100.0f / dt;
    const int32_t jumps[] = {INT32_MIN, INT32_MAX, -2000000000, 2000000000, 0, INT32_MAX};
    for (size_t i = 0; i < sizeof jumps / sizeof jumps[0]; i++) {
        fk.pos_mdeg = jumps[i];
        fake_hal_step(&fk, &act);
        ck_assert_int_eq(fw_actuator_position_mdeg(&act), jumps[i]);   /* followed */
        ck_assert_msg(act.vel_mdeg_s <= bound && act.vel_mdeg_s >= -bound,
                      "jump to %d: velocity %g mdeg/s past %g", (int)jumps[i], (double)act.vel_mdeg_s,
                      (double)bound);
        const int32_t v = fw_actuator_velocity_mdeg_s(&act);
        ck_assert(v <= (int32_t)bound && v >= -(int32_t)bound);
    }
}
END_TEST

START_TEST(test_over_current_faults)
{
    setup_node(5, 0, true);
    fk.current_is_cmd = false;
    fk.current_mA = 3000; /* a shorted stage: far beyond the 1.6 A cap */
    fake_hal_run(&fk, &act, 10);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_OVER_CURRENT);
    ck_assert(!fk.out_enabled);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_ERR_STATE);
    fk.current_mA = 0;
    fake_hal_step(&fk, &act);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_OK);
}
END_TEST

START_TEST(test_temp_sensor_failure)
{
    setup_node(3, 180000, true);
    fk.temp_rc = FW_ERR_HAL;
    fake_hal_run(&fk, &act, 5);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_TEMP_SENSOR);
    fk.temp_rc = FW_OK;
    fk.temp_dC = 2000; /* implausible: 200 degC */
    fake_hal_run(&fk, &act, 5);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_ERR_SENSOR);
    fk.temp_dC = 300;
    fake_hal_step(&fk, &act);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_OK);
}
END_TEST

START_TEST(test_accel_through_hal_and_stuck_fault)
{
    setup_node(2, 180000, true);
    fake_hal_run(&fk, &act, SEC(0.3));
    int32_t a[3];
    fw_actuator_accel_mm_s2(&act, a);
    ck_assert_int_le(absi(a[0]), 20);
    ck_assert_int_le(absi(a[1]), 20);
    ck_assert_int_le(absi(a[2] - 9807), 20);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    fk.accel_noise = false; /* the sensor freezes */
    fake_hal_run(&fk, &act, FW_CFG_ACCEL_STUCK_SAMPLES + 2);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ACCEL);
    fk.accel_noise = true;
    fake_hal_step(&fk, &act);
    ck_assert_int_eq(fw_actuator_fault_reset(&act), FW_OK);
}
END_TEST

START_TEST(test_accel_stuck_check_can_be_off)
{
    fake_hal_init(&fk, 0);
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 4);
    cfg.accel_stuck_check = false;
    fake_hal_plant(&fk, cfg.type, 0);
    fk.accel_noise = false; /* a noiseless simulated sensor */
    const fw_hal_t h = fake_hal_table(&fk, true);
    ck_assert_int_eq(fw_actuator_init(&act, &cfg, &h, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, 3 * FW_CFG_ACCEL_STUCK_SAMPLES);
    ck_assert_int_eq(fw_actuator_faults(&act), 0);
    fk.accel_raw[0] = -32768; /* saturation is still checked */
    fake_hal_run(&fk, &act, FW_CFG_ACCEL_SAT_SAMPLES + 1);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ACCEL);
}
END_TEST

START_TEST(test_accel_saturated_fault)
{
    setup_node(5, 0, true);
    fk.accel_noise = false;
    fk.accel_raw[0] = 32767;
    fk.accel_raw[1] = 100;
    fake_hal_run(&fk, &act, 5);
    fk.accel_raw[1] = 101; /* moving, so not stuck: saturated */
    fake_hal_run(&fk, &act, FW_CFG_ACCEL_SAT_SAMPLES);
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_ACCEL);
}
END_TEST

START_TEST(test_accel_cal_through_actuator)
{
    setup_node(1, 0, true);
    fw_accel_cal_t cal = *fw_actuator_accel_cal(&act);
    cal.map[0] = 2; /* chip z is the actuator's x */
    cal.map[2] = 0;
    cal.sign[0] = -1;
    ck_assert_int_eq(fw_actuator_set_accel_cal(&act, &cal), FW_OK);
    fake_hal_run(&fk, &act, SEC(0.3));
    int32_t a[3];
    fw_actuator_accel_mm_s2(&act, a);
    ck_assert_int_le(absi(a[0] + 9807), 20);
    ck_assert_int_le(absi(a[2]), 20);
    cal.map[1] = 0; /* not a permutation */
    ck_assert_int_eq(fw_actuator_set_accel_cal(&act, &cal), FW_ERR_INVALID);
}
END_TEST

/* ---- torque zero ------------------------------------------------------------ */

START_TEST(test_zero_torque_only_when_still)
{
    setup_node(2, 100000, true);
    fk.torque_mNm = 1234;
    ck_assert_int_eq(fw_actuator_set_target(&act, 180000, fk.now_us), FW_OK);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_ERR_MOVING); /* moving */
    ck_assert_int_eq(fw_actuator_last_refusal(&act), FW_ERR_MOVING);
    ck_assert_int_eq(fw_actuator_torque_offset_mNm(&act), 0);
    fake_hal_run(&fk, &act, SEC(3));
    ck_assert(fw_actuator_is_still(&act));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_OK);
    ck_assert_int_eq(fw_actuator_torque_offset_mNm(&act), 1234);
    fake_hal_step(&fk, &act);
    ck_assert_int_eq(fw_actuator_torque_mNm(&act), 0);
    fk.torque_mNm = 2234;
    fake_hal_run(&fk, &act, SEC(0.1));
    ck_assert_int_le(absi(fw_actuator_torque_mNm(&act) - 1000), 2);
}
END_TEST

START_TEST(test_zero_torque_needs_zero_pose)
{
    setup_node(3, 150000, true); /* joint 3 away from 180 deg */
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_ERR_POSITION);
    /* joint 4: 0 deg, or 360 deg (modulo 360) */
    setup_node(4, 360500, true);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_OK);
    /* joint 1: any position */
    setup_node(1, 12345, true);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_OK);
}
END_TEST

START_TEST(test_zero_torque_without_sensor)
{
    setup_node(8, 100000, false); /* no torque sensor fitted */
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_ERR_NO_HAL);
}
END_TEST

START_TEST(test_zero_torque_refused_on_failed_sensor)
{
    setup_node(2, 180000, true);
    fk.torque_rc = FW_ERR_HAL;
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert(fw_actuator_faults(&act) & FW_FAULT_TORQUE_SENSOR);
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_ERR_SENSOR);
}
END_TEST

/* ---- calibration storage, instances --------------------------------------- */

START_TEST(test_calib_save_load_round_trip)
{
    setup_node(6, 180000, true);
    fk.torque_mNm = -321;
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert_int_eq(fw_actuator_zero_torque(&act), FW_OK);
    fw_accel_cal_t cal = *fw_actuator_accel_cal(&act);
    cal.offset[1] = -77;
    cal.gain[2] = 1.25f;
    ck_assert_int_eq(fw_actuator_set_accel_cal(&act, &cal), FW_OK);
    ck_assert_int_eq(fw_actuator_calib_save(&act), FW_OK);
    ck_assert_uint_eq(fk.n_nvm_writes, 1);

    fw_actuator_t other;
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 6);
    const fw_hal_t h = fake_hal_table(&fk, true);
    ck_assert_int_eq(fw_actuator_init(&other, &cfg, &h, fk.now_us), FW_OK);
    ck_assert_int_eq(fw_actuator_torque_offset_mNm(&other), 0);
    ck_assert_int_eq(fw_actuator_calib_load(&other), FW_OK);
    ck_assert_int_eq(fw_actuator_torque_offset_mNm(&other), -321);
    ck_assert_int_eq(fw_actuator_accel_cal(&other)->offset[1], -77);
    ck_assert(fw_actuator_accel_cal(&other)->gain[2] == 1.25f);

    fk.nvm[20] ^= 0x40u; /* a flipped bit */
    ck_assert_int_eq(fw_actuator_calib_load(&other), FW_ERR_NVM);
    ck_assert_int_eq(fw_actuator_torque_offset_mNm(&other), -321); /* unchanged */
    fk.nvm_rc = FW_ERR_HAL;
    ck_assert_int_eq(fw_actuator_calib_save(&other), FW_ERR_HAL);
    setup_node(7, 0, false);
    ck_assert_int_eq(fw_actuator_calib_save(&act), FW_ERR_NO_HAL);
}
END_TEST

START_TEST(test_nine_instances_independent)
{
    static fake_hal_t fks[9];
    static fw_actuator_t acts[9];
    for (uint8_t n = 1; n <= 9; n++) {
        const int32_t start = n == 2 || n == 3 ? 180000 : (n >= 7 ? 1000000 : 0);
        fake_hal_setup(&fks[n - 1], &acts[n - 1], n, start, true);
        ck_assert_int_eq(fw_actuator_enable(&acts[n - 1], fks[n - 1].now_us), FW_OK);
        fw_actuator_set_target(&acts[n - 1], start + (n >= 7 ? 500000 : 5000 * n), fks[n - 1].now_us);
    }
    fks[4].temp_dC = 850; /* node 5 overheats */
    for (unsigned k = 0; k < SEC(3); k++) {
        for (int n = 0; n < 9; n++) {
            fake_hal_step(&fks[n], &acts[n]);
        }
    }
    for (uint8_t n = 1; n <= 9; n++) {
        const int32_t start = n == 2 || n == 3 ? 180000 : (n >= 7 ? 1000000 : 0);
        if (n == 5) {
            ck_assert(fw_actuator_faults(&acts[4]) & FW_FAULT_OVER_TEMP);
            continue;
        }
        ck_assert_int_eq(fw_actuator_faults(&acts[n - 1]), 0);
        const int32_t want = start + (n >= 7 ? 500000 : 5000 * n);
        ck_assert_int_le(absi(fw_actuator_position_mdeg(&acts[n - 1]) - want), n >= 7 ? 2000 : 10);
    }
}
END_TEST

START_TEST(test_disable_turns_output_off)
{
    setup_node(1, 0, true);
    fw_actuator_set_target(&act, 50000, fk.now_us);
    fake_hal_run(&fk, &act, SEC(0.5));
    ck_assert(fk.out_mA != 0);
    fw_actuator_disable(&act);
    ck_assert(!fk.out_enabled);
    ck_assert_int_eq(fk.out_mA, 0);
    fake_hal_run(&fk, &act, 10);
    ck_assert_int_eq(fk.out_mA, 0);
    ck_assert_int_eq(fw_actuator_reference_mdeg(&act), fw_actuator_position_mdeg(&act));
}
END_TEST

/* ---- invariants under random commands ------------------------------------ */

static uint32_t rnd_state;
static uint32_t rnd(void)
{
    rnd_state = rnd_state * 1664525u + 1013904223u;
    return rnd_state >> 8;
}
static int32_t rnd_range(int32_t lo, int32_t hi)
{
    return lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
}

/* Random targets, limits, caps, enables, resets, faults injected: whatever
 * the sequence, the current sent never exceeds the effective cap (nor the
 * type's), the reference never leaves the limits it had when inside, the
 * output is never on with a fault latched, and every refusal is one of the
 * enum's codes. */
START_TEST(test_random_commands_keep_invariants)
{
    const uint8_t node = (uint8_t)(1 + _i % 9);
    rnd_state = 12345u + (uint32_t)_i;
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, node);
    const fw_type_params_t *tp = fw_config_type_params(cfg.type);
    const int32_t start = (cfg.pos_min_mdeg / 2 + cfg.pos_max_mdeg / 2);
    setup_node(node, start, true);
    unsigned enabled_ticks = 0;
    unsigned moving_ticks = 0;
    for (unsigned k = 0; k < SEC(6); k++) {
        const uint32_t r = rnd() % 1000u;
        fw_err_t e = FW_OK;
        int32_t mn;
        int32_t mx;
        fw_actuator_pos_limits(&act, &mn, &mx);
        const int32_t span = mx - mn;
        if (r < 20) {
            e = fw_actuator_set_target(&act, rnd_range(mn - span / 4, mx + span / 4), fk.now_us);
        } else if (r < 23) {
            const int32_t a = rnd_range(cfg.pos_min_mdeg, cfg.pos_max_mdeg);
            const int32_t b = rnd_range(cfg.pos_min_mdeg, cfg.pos_max_mdeg);
            e = fw_actuator_set_pos_limits(&act, a < b ? a : b, a < b ? b : a);
        } else if (r < 26) {
            e = fw_actuator_set_speed_cap(&act, rnd_range(-10, tp->speed_cap_mdeg_s + 10));
        } else if (r < 29) {
            e = fw_actuator_set_current_cap(&act, rnd_range(-10, tp->current_cap_mA + 10));
        } else if (r < 31) {
            e = fw_actuator_set_accel_limit(&act, rnd_range(0, tp->accel_max_mdeg_s2 + 1));
        } else if (r < 36) {
            (void)fw_actuator_fault_reset(&act);
            e = fw_actuator_enable(&act, fk.now_us);
        } else if (r < 37) {
            fw_actuator_disable(&act);
        } else if (r < 40) {
            fw_actuator_stop(&act);
        } else if (r < 41) {
            e = fw_actuator_zero_torque(&act);
        } else if (r < 42) {
            fk.temp_dC = (int16_t)rnd_range(200, 810);
        } else if (r < 44) {
            fk.enc_rc = (rnd() % 4u) == 0u ? FW_ERR_HAL : FW_OK;
        } else if (r < 45) {
            fk.plant.load_mdeg_s2 = (double)rnd_range(-2000000, 2000000) * tp->speed_cap_mdeg_s / JACO2_BIG_SPEED_CAP_MDEG_S;
        } else if (r < 46) {
            e = fw_actuator_set_cmd_timeout(&act, (uint32_t)rnd_range(0, 300000), fk.now_us);
        }
        ck_assert_int_le(e, 0);
        ck_assert_int_ge(e, FW_ERR_SENSOR);
        ck_assert_str_ne(fw_err_str(e), "FW_ERR_?");

        const bool inside_before = !fw_limits_outside(&act.limits, fw_actuator_reference_mdeg(&act));
        fw_actuator_pos_limits(&act, &mn, &mx);
        fk.max_abs_out_mA = 0;
        fake_hal_step(&fk, &act);
        ck_assert_int_le(fk.max_abs_out_mA, tp->current_cap_mA);
        ck_assert_int_le(absi(fw_actuator_current_cmd_mA(&act)), fw_actuator_current_cap_mA(&act));
        ck_assert_int_le(fw_actuator_current_cap_mA(&act), fw_actuator_derated_cap_mA(&act));
        if (fw_actuator_faults(&act) != 0u) {
            ck_assert(!fk.out_enabled);
            ck_assert_int_eq(fk.out_mA, 0);
            ck_assert(!fw_actuator_is_enabled(&act));
        }
        if (fw_actuator_is_enabled(&act) && inside_before) {
            ck_assert_int_ge(fw_actuator_reference_mdeg(&act), mn);
            ck_assert_int_le(fw_actuator_reference_mdeg(&act), mx);
        }
        ck_assert_int_le(absi(fw_actuator_ref_velocity_mdeg_s(&act)), tp->speed_cap_mdeg_s);
        enabled_ticks += fw_actuator_is_enabled(&act) ? 1u : 0u;
        moving_ticks += fw_actuator_ref_velocity_mdeg_s(&act) != 0 ? 1u : 0u;
    }
    /* the sequence did exercise the drive: it moved, and it refused things */
    ck_assert_uint_gt(enabled_ticks, SEC(0.5));
    ck_assert_uint_gt(moving_ticks, SEC(0.2));
    ck_assert_uint_gt(fw_actuator_counters(&act)->refusals, 0);
}
END_TEST

/* ---- broken contracts are assertions (trap) ------------------------------- */

START_TEST(test_init_without_encoder_traps)
{
    fake_hal_init(&fk, 0);
    fw_hal_t h = fake_hal_table(&fk, true);
    h.encoder_read = NULL; /* a mandatory HAL function missing */
    fw_actuator_cfg_t cfg;
    fw_actuator_config_default(&cfg, 1);
    (void)fw_actuator_init(&act, &cfg, &h, 0);
}
END_TEST

START_TEST(test_null_instance_traps)
{
    fw_actuator_tick(NULL, 0);
}
END_TEST

START_TEST(test_hal_call_pattern)
{
    /* one output_set per tick, the power stage switched only on changes,
     * one encoder read per tick */
    setup_node(4, 0, true);
    ck_assert_uint_eq(fk.n_enable_on, 1);
    const unsigned set0 = fk.n_output_set;
    const unsigned enc0 = fk.n_encoder_reads;
    const unsigned off0 = fk.n_enable_off;
    fw_actuator_set_target(&act, 20000, fk.now_us);
    fake_hal_run(&fk, &act, 500);
    ck_assert_uint_eq(fk.n_output_set - set0, 500);
    ck_assert_uint_eq(fk.n_encoder_reads - enc0, 500);
    ck_assert_uint_eq(fk.n_accel_reads, 500);
    ck_assert_uint_eq(fk.n_enable_on, 1);
    ck_assert_uint_eq(fk.n_enable_off, off0);
    fw_actuator_disable(&act);
    ck_assert_uint_eq(fk.n_enable_off, off0 + 1);
    fake_hal_run(&fk, &act, 100);
    ck_assert_uint_eq(fk.n_enable_off, off0 + 1);
    ck_assert_uint_eq(fk.n_enable_on, 1);
    ck_assert_int_eq(fk.out_mA, 0);
}
END_TEST

static Suite *fw_actuator_suite(void)
{
    Suite *s = suite_create("fw_actuator");
    TCase *tc = tcase_create("rules");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_config_default_every_node);
    tcase_add_test(tc, test_init_refuses_bad_config);
    tcase_add_test(tc, test_init_leaves_output_off);
    tcase_add_test(tc, test_joint2_stops_at_max_full_speed);
    tcase_add_test(tc, test_joint3_stops_at_min_full_speed);
    tcase_add_test(tc, test_joint5_stops_at_max_full_speed);
    tcase_add_test(tc, test_finger_stops_at_travel_end_full_speed);
    tcase_add_test(tc, test_target_inside_reached_exactly);
    tcase_add_test(tc, test_powered_up_outside_only_moves_back);
    tcase_add_test(tc, test_limits_narrow_never_widen_past_seed);
    tcase_add_test(tc, test_narrow_in_motion_refused_when_it_cannot_stop);
    tcase_add_test(tc, test_narrowed_while_disabled_outside_only_moves_back);
    tcase_add_test(tc, test_thermal_model_without_sensor);
    tcase_add_test(tc, test_speed_cap_big);
    tcase_add_test(tc, test_speed_cap_small);
    tcase_add_test(tc, test_speed_cap_finger);
    tcase_add_test(tc, test_current_never_above_cap);
    tcase_add_test(tc, test_stall_holds_at_cap_flagged);
    tcase_add_test(tc, test_joint_stall_against_obstacle);
    tcase_add_test(tc, test_derating_lowers_cap);
    tcase_add_test(tc, test_over_temp_fault_latches_and_needs_cooling);
    tcase_add_test(tc, test_i2r_heating_derates_before_fault);
    tcase_add_test(tc, test_thermal_params_safe_bounds);
    tcase_add_test(tc, test_following_error_stops_and_holds_powered);
    tcase_add_test(tc, test_backdriven_holds_following);
    tcase_add_test(tc, test_blocked_output_is_a_stall_not_a_following_error);
    tcase_add_test(tc, test_cmd_timeout_controlled_stop_and_hold);
    tcase_add_test(tc, test_cmd_timeout_across_time_wrap);
    tcase_add_test(tc, test_limit_is_not_a_fault);
    tcase_add_test(tc, test_encoder_failure);
    tcase_add_test(tc, test_encoder_jump_faults);
    tcase_add_test(tc, test_encoder_jumps_while_faulted_keep_the_velocity_bounded);
    tcase_add_test(tc, test_over_current_faults);
    tcase_add_test(tc, test_temp_sensor_failure);
    tcase_add_test(tc, test_accel_through_hal_and_stuck_fault);
    tcase_add_test(tc, test_accel_saturated_fault);
    tcase_add_test(tc, test_accel_stuck_check_can_be_off);
    tcase_add_test(tc, test_accel_cal_through_actuator);
    tcase_add_test(tc, test_zero_torque_only_when_still);
    tcase_add_test(tc, test_zero_torque_needs_zero_pose);
    tcase_add_test(tc, test_zero_torque_without_sensor);
    tcase_add_test(tc, test_zero_torque_refused_on_failed_sensor);
    tcase_add_test(tc, test_calib_save_load_round_trip);
    tcase_add_test(tc, test_nine_instances_independent);
    tcase_add_test(tc, test_disable_turns_output_off);
    tcase_add_test(tc, test_hal_call_pattern);
    suite_add_tcase(s, tc);
    TCase *ta = tcase_create("contracts");
    tcase_add_test_raise_signal(ta, test_init_without_encoder_traps, SIGILL);
    tcase_add_test_raise_signal(ta, test_null_instance_traps, SIGILL);
    suite_add_tcase(s, ta);
    TCase *tr = tcase_create("random");
    tcase_set_timeout(tr, 120);
    tcase_add_loop_test(tr, test_random_commands_keep_invariants, 0, 9);
    suite_add_tcase(s, tr);
    return s;
}

UNIT_MAIN(fw_actuator_suite)
