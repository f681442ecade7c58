/*
 * test_fw_config.c -- the seed's tables: caps, currents, temperatures,
 * position limits, node types, torque-zero pose.
 */
#include <signal.h>

#include "fw_config.h"
#include "fw_refplant.h"
#include "unit.h"

START_TEST(test_type_caps_from_seed)
{
    const fw_type_params_t *b = fw_config_type_params(FW_TYPE_BIG);
    const fw_type_params_t *s = fw_config_type_params(FW_TYPE_SMALL);
    const fw_type_params_t *f = fw_config_type_params(FW_TYPE_FINGER);
    ck_assert_int_eq(b->speed_cap_mdeg_s, 36000); /* 36 deg/s = 6 RPM */
    ck_assert_int_eq(s->speed_cap_mdeg_s, 48000); /* 48 deg/s = 8 RPM */
    ck_assert_int_eq(b->speed_cap_mdeg_s, 6 * 360000 / 60);
    ck_assert_int_eq(s->speed_cap_mdeg_s, 8 * 360000 / 60);
    /* fingers: 30 mm/s through 6800 deg per 18.9 mm, never above it */
    const double mm_s = (double)f->speed_cap_mdeg_s * 18.9 / 6800000.0;
    ck_assert(mm_s <= 30.0 && mm_s > 29.9999);
    ck_assert_int_eq(b->current_cap_mA, 1500);
    ck_assert_int_eq(s->current_cap_mA, 1600);
    ck_assert_int_eq(f->current_cap_mA, 1400);
    for (int t = 0; t < FW_TYPE_COUNT; t++) {
        const fw_type_params_t *p = fw_config_type_params((fw_actuator_type_t)t);
        ck_assert_int_eq(p->type, t);
        ck_assert_int_eq(p->temp_max_dC, 800);
        ck_assert_int_le(p->accel_default_mdeg_s2, p->accel_max_mdeg_s2);
        ck_assert_int_lt(p->stall_window_mdeg, p->following_window_mdeg);
    }
}
END_TEST

/* The default gains come from the reference plant's k (fw_refplant.h): the
 * feed-forward is 1/k, the velocity loop's P and I scale with 1/k. */
START_TEST(test_gains_from_the_reference_plant)
{
    const double k[FW_TYPE_COUNT] = {FW_REF_BIG_K_ACC, FW_REF_SMALL_K_ACC, FW_REF_FINGER_K_ACC};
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
    const int32_t lo[9] = {-10000000, 50000, 19000, -10000000, -10000000, -10000000, 0, 0, 0};
    const int32_t hi[9] = {10000000, 310000, 341000, 10000000, 10000000, 10000000,
                           6800000, 6800000, 6800000};
    for (uint8_t n = 1; n <= 9; n++) {
        fw_actuator_type_t t;
        ck_assert_int_eq(fw_config_node_type(n, &t), FW_OK);
        ck_assert_int_eq(t, n <= 3 ? FW_TYPE_BIG : (n <= 6 ? FW_TYPE_SMALL : FW_TYPE_FINGER));
        int32_t mn;
        int32_t mx;
        ck_assert_int_eq(fw_config_seed_limits(n, &mn, &mx), FW_OK);
        ck_assert_int_eq(mn, lo[n - 1]);
        ck_assert_int_eq(mx, hi[n - 1]);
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
