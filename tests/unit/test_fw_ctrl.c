/*
 * test_fw_ctrl.c -- cascaded controller: the cap, anti-windup, gains.
 */
#include "fw_ctrl.h"
#include "unit.h"

static const fw_ctrl_gains_t G = {20.0f, 0.15f, 4.5f, 0.001f};

START_TEST(test_output_never_above_cap)
{
    fw_ctrl_t c;
    fw_ctrl_reset(&c);
    float i = 0.0f;
    for (int k = 0; k < 1000; k++) {
        const bool clipped = fw_ctrl_step(&c, &G, 1.0e6f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
        ck_assert(clipped);
        ck_assert(i == 1500.0f);
        ck_assert(c.integ_mA <= 1500.0f);
    }
    fw_ctrl_step(&c, &G, -1.0e6f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
    ck_assert(i == -1500.0f);
    fw_ctrl_step(&c, &G, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.001f, &i);
    ck_assert(i == 0.0f); /* cap 0: no current at all */
}
END_TEST

START_TEST(test_anti_windup_recovers_fast)
{
    fw_ctrl_t c;
    fw_ctrl_reset(&c);
    float i = 0.0f;
    for (int k = 0; k < 5000; k++) { /* saturated for 5 s */
        fw_ctrl_step(&c, &G, 50000.0f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
    }
    /* error reversed: the output must leave the cap at once, not after the
     * integrator unwinds for seconds */
    fw_ctrl_step(&c, &G, -1000.0f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
    ck_assert(i < 1500.0f);
    int k = 0;
    while (i > 0.0f && k < 1000) {
        fw_ctrl_step(&c, &G, -1000.0f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
        k++;
    }
    ck_assert_int_lt(k, 400);
}
END_TEST

START_TEST(test_integrator_clamped_to_lowered_cap)
{
    fw_ctrl_t c;
    fw_ctrl_reset(&c);
    float i = 0.0f;
    for (int k = 0; k < 2000; k++) {
        fw_ctrl_step(&c, &G, 0.0f, 0.0f, 0.0f, -100.0f, 1500.0f, 0.001f, &i);
    }
    fw_ctrl_step(&c, &G, 0.0f, 0.0f, 0.0f, 0.0f, 300.0f, 0.001f, &i);
    ck_assert(c.integ_mA <= 300.0f);
    ck_assert(i <= 300.0f);
}
END_TEST

START_TEST(test_feed_forward_and_p_terms)
{
    fw_ctrl_t c;
    fw_ctrl_reset(&c);
    float i = 0.0f;
    /* only acceleration feed-forward: 100000 mdeg/s^2 * 0.001 = 100 mA */
    fw_ctrl_step(&c, &G, 0.0f, 0.0f, 100000.0f, 0.0f, 1500.0f, 0.001f, &i);
    ck_assert(i > 99.9f && i < 100.1f);
    fw_ctrl_reset(&c);
    /* 10 mdeg error: v_cmd 200 mdeg/s -> 30 mA (+ 0.9 mA of integral) */
    fw_ctrl_step(&c, &G, 10.0f, 0.0f, 0.0f, 0.0f, 1500.0f, 0.001f, &i);
    ck_assert(i > 30.0f && i < 31.0f);
}
END_TEST

START_TEST(test_gain_check)
{
    fw_ctrl_gains_t g = G;
    ck_assert_int_eq(fw_ctrl_check_gains(&g), FW_OK);
    g.kv_mA_per_mdeg_s = 0.0f;
    ck_assert_int_eq(fw_ctrl_check_gains(&g), FW_ERR_TOO_LOW);
    g = G;
    g.ki_mA_per_mdeg = -1.0f;
    ck_assert_int_eq(fw_ctrl_check_gains(&g), FW_ERR_TOO_LOW);
    g = G;
    g.kp_pos_1_s = 0.0f / 0.0f;
    ck_assert_int_eq(fw_ctrl_check_gains(&g), FW_ERR_INVALID);
}
END_TEST

static Suite *fw_ctrl_suite(void)
{
    Suite *s = suite_create("fw_ctrl");
    TCase *tc = tcase_create("ctrl");
    tcase_add_test(tc, test_output_never_above_cap);
    tcase_add_test(tc, test_anti_windup_recovers_fast);
    tcase_add_test(tc, test_integrator_clamped_to_lowered_cap);
    tcase_add_test(tc, test_feed_forward_and_p_terms);
    tcase_add_test(tc, test_gain_check);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_ctrl_suite)
