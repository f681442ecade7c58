/*
 * test_fw_config.c -- the seed's tables: caps, currents, temperatures,
 * position limits, node types, torque-zero pose. The numbers come from
 * jaco2_arm.h (generated from firmware/od/jaco2_arm.py); these tests hold
 * the firmware's tables to them and check the relations between units
 * that the generator computes (rpm and mdeg/s, A and mA, mm and motor deg).
 */
#include <signal.h>

#include "fw_config.h"
#include "jaco2_arm.h"
#include "unit.h"

START_TEST(test_type_caps_from_seed)
{
    const fw_type_params_t *b = fw_config_type_params(FW_TYPE_BIG);
    const fw_type_params_t *s = fw_config_type_params(FW_TYPE_SMALL);
    const fw_type_params_t *f = fw_config_type_params(FW_TYPE_FINGER);
    ck_assert_int_eq(b->speed_cap_mdeg_s, JACO2_BIG_SPEED_CAP_MDEG_S);
    ck_assert_int_eq(s->speed_cap_mdeg_s, JACO2_SMALL_SPEED_CAP_MDEG_S);
    ck_assert_int_eq(f->speed_cap_mdeg_s, JACO2_FINGER_SPEED_CAP_MDEG_S);
    /* every cap is a whole rpm (0x6080) of the output: 1 rpm = 360 000 mdeg / 60 s */
    ck_assert_int_eq(b->speed_cap_mdeg_s, JACO2_BIG_SPEED_CAP_RPM * 360000 / 60);
    ck_assert_int_eq(s->speed_cap_mdeg_s, JACO2_SMALL_SPEED_CAP_RPM * 360000 / 60);
    ck_assert_int_eq(f->speed_cap_mdeg_s, JACO2_FINGER_SPEED_CAP_RPM * 360000 / 60);
    /* and the seed's deg/s (joints) */
    ck_assert_int_eq(b->speed_cap_mdeg_s, (int32_t)(JACO2_BIG_SPEED_CAP_DEG_S * 1000.0));
    ck_assert_int_eq(s->speed_cap_mdeg_s, (int32_t)(JACO2_SMALL_SPEED_CAP_DEG_S * 1000.0));
    /* fingers: the seed's mm/s through its mm-to-motor-degree travel, never
     * above it, and the largest whole rpm that is not */
    const double per_mm = JACO2_FINGER_TRAVEL_MDEG / JACO2_FINGER_TRAVEL_MM;
    const double mm_s = (double)f->speed_cap_mdeg_s / per_mm;
    const double mm_s_next = (double)(f->speed_cap_mdeg_s + 360000 / 60) / per_mm;
    ck_assert(mm_s <= JACO2_FINGER_SPEED_MM_S);
    ck_assert(mm_s_next > JACO2_FINGER_SPEED_MM_S);
    ck_assert_int_le(f->speed_cap_mdeg_s, JACO2_FINGER_30MM_S_MDEG_S);
    ck_assert_int_eq(b->current_cap_mA, JACO2_BIG_CURRENT_CAP_MA);
    ck_assert_int_eq(s->current_cap_mA, JACO2_SMALL_CURRENT_CAP_MA);
    ck_assert_int_eq(f->current_cap_mA, JACO2_FINGER_CURRENT_CAP_MA);
    /* the seed's amperes, in mA */
    ck_assert_int_eq(b->current_cap_mA, (int32_t)(JACO2_BIG_CURRENT_CAP_A * 1000.0 + 0.5));
    ck_assert_int_eq(s->current_cap_mA, (int32_t)(JACO2_SMALL_CURRENT_CAP_A * 1000.0 + 0.5));
    ck_assert_int_eq(f->current_cap_mA, (int32_t)(JACO2_FINGER_CURRENT_CAP_A * 1000.0 + 0.5));
    for (int t = 0; t < FW_TYPE_COUNT; t++) {
        const fw_type_params_t *p = fw_config_type_params((fw_actuator_type_t)t);
        ck_assert_int_eq(p->type, t);
        ck_assert_int_eq(p->temp_max_dC, JACO2_TEMP_MAX_DC);
        ck_assert_int_le(p->accel_default_mdeg_s2, p->accel_max_mdeg_s2);
        ck_assert_int_lt(p->stall_window_mdeg, p->following_window_mdeg);
    }
}
END_TEST

/* The default gains come from the reference plant's k (jaco2_arm.h): the
 * feed-forward is 1/k, the velocity loop's P and I scale with 1/k. */
START_TEST(test_gains_from_the_reference_plant)
{
    const double k[FW_TYPE_COUNT] = {JACO2_BIG_REF_K_ACC, JACO2_SMALL_REF_K_ACC, JACO2_FINGER_REF_K_ACC};
    const fw_type_params_t *b = fw_config_type_params(FW_TYPE_BIG);
    for (int t = 0; t < FW_TYPE_COUNT; t++) {
        const fw_type_params_t *p = fw_config_type_params((fw_actuator_type_t)t);
        ck_assert_double_eq_tol((double)p->kff_mA_per_mdeg_s2 * k[t], 1.0, 1e-6);
        ck_assert_double_eq_tol((double)p->kv_mA_per_mdeg_s * k[t],
                                (double)b->kv_mA_per_mdeg_s * k[0], 1e-4);
        ck_assert_double_eq_tol((double)p->ki_mA_per_mdeg * k[t],
                                (double)b->ki_mA_per_mdeg * k[0], 1e-3);
    }
}
END_TEST

START_TEST(test_node_types_and_limits)
{
    const int32_t lo[9] = JACO2_POS_MIN_MDEG_BY_NODE;
    const int32_t hi[9] = JACO2_POS_MAX_MDEG_BY_NODE;
    for (uint8_t n = 1; n <= 9; n++) {
        fw_actuator_type_t t;
        ck_assert_int_eq(fw_config_node_type(n, &t), FW_OK);
        ck_assert_int_eq(t, n <= 3 ? FW_TYPE_BIG : (n <= 6 ? FW_TYPE_SMALL : FW_TYPE_FINGER));
        int32_t mn;
        int32_t mx;
        ck_assert_int_eq(fw_config_seed_limits(n, &mn, &mx), FW_OK);
        ck_assert_int_eq(mn, lo[n - 1]);
        ck_assert_int_eq(mx, hi[n - 1]);
        ck_assert_int_lt(mn, mx);
        if (n >= 7) { /* a finger: its whole travel, 0 mm ... JACO2_FINGER_TRAVEL_MM */
            ck_assert_int_eq(mn, 0);
            ck_assert_int_eq(mx, (int32_t)(JACO2_FINGER_TRAVEL_DEG * 1000.0));
            ck_assert_int_eq(FW_FINGER_TRAVEL_UM, (int32_t)(JACO2_FINGER_TRAVEL_MM * 1000.0 + 0.5));
        }
    }
    fw_actuator_type_t t;
    int32_t mn;
    int32_t mx;
    ck_assert_int_eq(fw_config_node_type(0, &t), FW_ERR_INVALID);
    ck_assert_int_eq(fw_config_node_type(10, &t), FW_ERR_INVALID);
    ck_assert_int_eq(fw_config_seed_limits(10, &mn, &mx), FW_ERR_INVALID);
}
END_TEST

START_TEST(test_torque_zero_pose)
{
    int32_t pose[2];
    uint8_t n;
    ck_assert_int_eq(fw_config_torque_zero_pose(1, pose, &n), FW_OK);
    ck_assert_uint_eq(n, 0); /* "*" */
    ck_assert_int_eq(fw_config_torque_zero_pose(2, pose, &n), FW_OK);
    ck_assert_uint_eq(n, 1);
    ck_assert_int_eq(pose[0], 180000);
    ck_assert_int_eq(fw_config_torque_zero_pose(4, pose, &n), FW_OK);
    ck_assert_uint_eq(n, 2);
    ck_assert_int_eq(pose[0], 0);
    ck_assert_int_eq(pose[1], 180000);
    ck_assert_int_eq(fw_config_torque_zero_pose(6, pose, &n), FW_OK);
    ck_assert_int_eq(pose[0], 180000);
    ck_assert_int_eq(fw_config_torque_zero_pose(0, pose, &n), FW_ERR_INVALID);
}
END_TEST

START_TEST(test_bad_type_is_a_contract_breach)
{
    (void)fw_config_type_params(FW_TYPE_COUNT); /* FW_ASSERT traps */
}
END_TEST

START_TEST(test_tick_rate)
{
    ck_assert_uint_eq(FW_CFG_TICK_US * (uint32_t)FW_CFG_TICK_HZ, 1000000u);
}
END_TEST

static Suite *fw_config_suite(void)
{
    Suite *s = suite_create("fw_config");
    TCase *tc = tcase_create("seed");
    tcase_add_test(tc, test_type_caps_from_seed);
    tcase_add_test(tc, test_gains_from_the_reference_plant);
    tcase_add_test(tc, test_node_types_and_limits);
    tcase_add_test(tc, test_torque_zero_pose);
    tcase_add_test(tc, test_tick_rate);
    tcase_add_test_raise_signal(tc, test_bad_type_is_a_contract_breach, SIGILL);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_config_suite)
