/*
 * test_fw_thermal.c -- winding model, derating curve, over-temperature and
 * the safe bounds of the parameters.
 */
#include "fw_config.h"
#include "fw_thermal.h"
#include "unit.h"

static fw_thermal_params_t defaults(void)
{
    fw_thermal_params_t p;
    fw_thermal_default_params(&p);
    return p;
}

START_TEST(test_defaults_from_seed)
{
    const fw_thermal_params_t p = defaults();
    ck_assert_int_eq(p.max_dC, 800);   /* the seed's 80 degC */
    ck_assert_int_eq(p.start_dC, 700); /* configurable start, default 70 degC */
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_OK);
}
END_TEST

START_TEST(test_factor_curve)
{
    const fw_thermal_params_t p = defaults();
    ck_assert(fw_thermal_factor_at(&p, 250.0f) == 1.0f);
    ck_assert(fw_thermal_factor_at(&p, 700.0f) == 1.0f);
    ck_assert(fw_thermal_factor_at(&p, 800.0f) == 0.0f);
    ck_assert(fw_thermal_factor_at(&p, 900.0f) == 0.0f);
    ck_assert(fw_thermal_factor_at(&p, 750.0f) > 0.499f && fw_thermal_factor_at(&p, 750.0f) < 0.501f);
    /* monotone and smooth: no step larger than the slope allows */
    float prev = 1.0f;
    for (int t = 600; t <= 850; t++) {
        const float f = fw_thermal_factor_at(&p, (float)t);
        ck_assert(f <= prev);
        ck_assert(prev - f <= 0.0101f); /* 1 % per 0.1 degC at most */
        prev = f;
    }
}
END_TEST

START_TEST(test_model_steady_state_and_time_constant)
{
    fw_thermal_params_t p = defaults();
    p.tau_ms = 10000;
    p.rise_dC_per_A2 = 100; /* 10 degC per A^2 */
    fw_thermal_t th;
    fw_thermal_init(&th, &p, 300);
    ck_assert(th.winding_dC == 300.0f);
    /* 1.5 A: steady rise 22.5 degC; after one tau 63 % of it */
    for (int k = 0; k < 10000; k++) {
        fw_thermal_update(&th, 300, 1500, 1000u);
    }
    ck_assert(th.rise_dC > 225.0f * 0.62f && th.rise_dC < 225.0f * 0.645f);
    for (int k = 0; k < 90000; k++) {
        fw_thermal_update(&th, 300, 1500, 1000u);
    }
    ck_assert(th.rise_dC > 224.0f && th.rise_dC <= 225.01f);
    /* the sign of the current does not matter (I^2) */
    fw_thermal_update(&th, 300, -1500, 1000u);
    ck_assert(th.rise_dC > 224.0f);
    /* cooling with no current */
    for (int k = 0; k < 100000; k++) {
        fw_thermal_update(&th, 300, 0, 1000u);
    }
    ck_assert(th.rise_dC < 1.0f);
}
END_TEST

START_TEST(test_sensor_corrects_model)
{
    fw_thermal_params_t p = defaults();
    fw_thermal_t th;
    fw_thermal_init(&th, &p, 250);
    fw_thermal_update(&th, 650, 0, 1000u); /* the housing warmed up */
    ck_assert(th.winding_dC >= 649.9f && th.winding_dC <= 650.1f);
    ck_assert(th.factor == 1.0f);
    fw_thermal_update(&th, 760, 0, 1000u);
    ck_assert(th.factor < 0.41f && th.factor > 0.39f);
    ck_assert(!th.over_temp);
}
END_TEST

START_TEST(test_over_temp_and_hysteresis)
{
    fw_thermal_params_t p = defaults();
    fw_thermal_t th;
    fw_thermal_init(&th, &p, 250);
    fw_thermal_update(&th, 799, 0, 1000u);
    ck_assert(!th.over_temp);
    fw_thermal_update(&th, 800, 0, 1000u);
    ck_assert(th.over_temp);
    ck_assert(th.factor == 0.0f);
    fw_thermal_update(&th, 750, 0, 1000u);
    ck_assert(!th.over_temp);
    ck_assert(!fw_thermal_cooled(&th)); /* needs < 80 - 10 degC */
    fw_thermal_update(&th, 700, 0, 1000u);
    ck_assert(!fw_thermal_cooled(&th));
    fw_thermal_update(&th, 699, 0, 1000u);
    ck_assert(fw_thermal_cooled(&th));
    /* the model alone may also trip it: sensor at 70, 10 degC of rise */
    fw_thermal_params_t q = defaults();
    q.tau_ms = 1000;
    q.rise_dC_per_A2 = 100;
    fw_thermal_init(&th, &q, 700);
    for (int k = 0; k < 10000; k++) {
        fw_thermal_update(&th, 700, 1500, 1000u);
    }
    ck_assert(th.over_temp);
}
END_TEST

START_TEST(test_params_bounds)
{
    fw_thermal_params_t p = defaults();
    p.max_dC = 801;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_HIGH); /* nothing above 80 degC */
    p = defaults();
    p.max_dC = 499;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_LOW);
    p = defaults();
    p.start_dC = 781;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_HIGH);
    p.start_dC = 399;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_LOW);
    p = defaults();
    p.hyst_dC = 5;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_LOW);
    p.hyst_dC = 301;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_HIGH);
    p = defaults();
    p.tau_ms = 999;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_LOW);
    p.tau_ms = 3600001;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_HIGH);
    p = defaults();
    p.rise_dC_per_A2 = -1;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_LOW);
    p = defaults();
    p.ambient_dC = 601;
    ck_assert_int_eq(fw_thermal_check_params(&p), FW_ERR_TOO_HIGH);

    fw_thermal_t th;
    fw_thermal_init(&th, &(fw_thermal_params_t){600, 750, 50, 250, 5000, 50}, 250);
    p = defaults();
    p.max_dC = 820;
    ck_assert_int_eq(fw_thermal_set_params(&th, &p), FW_ERR_TOO_HIGH);
    ck_assert_int_eq(th.p.max_dC, 750); /* unchanged */
    p = defaults();
    p.start_dC = 650;
    ck_assert_int_eq(fw_thermal_set_params(&th, &p), FW_OK);
    ck_assert_int_eq(th.p.start_dC, 650);
}
END_TEST

static Suite *fw_thermal_suite(void)
{
    Suite *s = suite_create("fw_thermal");
    TCase *tc = tcase_create("thermal");
    tcase_add_test(tc, test_defaults_from_seed);
    tcase_add_test(tc, test_factor_curve);
    tcase_add_test(tc, test_model_steady_state_and_time_constant);
    tcase_add_test(tc, test_sensor_corrects_model);
    tcase_add_test(tc, test_over_temp_and_hysteresis);
    tcase_add_test(tc, test_params_bounds);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_thermal_suite)
