/*
 * test_fw_accel.c -- accelerometer calibration, filter, stuck and
 * saturation detection, units and frame.
 */
#include "fw_accel.h"
#include "fw_config.h"
#include "unit.h"

#define LSB_G ((int16_t)FW_CFG_ACCEL_LSB_PER_G)

static int32_t absi(int32_t x) { return x < 0 ? -x : x; }

START_TEST(test_gravity_at_rest_in_si)
{
    fw_accel_t a;
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    fw_accel_init(&a, &cal, 1000u);
    const int16_t raw[3] = {0, 0, LSB_G};
    fw_accel_update(&a, raw);
    int32_t mm[3];
    fw_accel_read_mm_s2(&a, mm);
    ck_assert_int_eq(mm[0], 0);
    ck_assert_int_le(absi(mm[2] - 9807), 1);
    float ms[3];
    fw_accel_read_m_s2(&a, ms);
    ck_assert(ms[2] > 9.80f && ms[2] < 9.81f);
}
END_TEST

START_TEST(test_calibration_offset_gain_map_sign)
{
    fw_accel_t a;
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    cal.offset[0] = 100; /* chip x reads 100 counts at 0 g */
    cal.map[0] = 1;      /* actuator x = chip y */
    cal.map[1] = 0;      /* actuator y = chip x */
    cal.sign[1] = -1;
    cal.gain[2] = 1.1f;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_OK);
    fw_accel_init(&a, &cal, 1000u);
    const int16_t raw[3] = {(int16_t)(100 + LSB_G / 2), LSB_G, LSB_G};
    fw_accel_update(&a, raw);
    int32_t mm[3];
    fw_accel_read_mm_s2(&a, mm);
    ck_assert_int_le(absi(mm[0] - 9807), 1);        /* chip y: 1 g */
    ck_assert_int_le(absi(mm[1] + 9807 / 2), 1);    /* -(chip x - offset) = -0.5 g */
    ck_assert_int_le(absi(mm[2] - 10787), 2);       /* 1.1 g */
}
END_TEST

START_TEST(test_cal_refusals)
{
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    cal.map[2] = 0;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_ERR_INVALID);
    fw_accel_cal_identity(&cal);
    cal.map[1] = 3;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_ERR_INVALID);
    fw_accel_cal_identity(&cal);
    cal.sign[0] = 0;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_ERR_INVALID);
    fw_accel_cal_identity(&cal);
    cal.gain[1] = 0.49f;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_ERR_TOO_LOW);
    cal.gain[1] = 2.01f;
    ck_assert_int_eq(fw_accel_check_cal(&cal), FW_ERR_TOO_HIGH);
    fw_accel_t a;
    fw_accel_cal_identity(&cal);
    fw_accel_init(&a, &cal, 1000u);
    cal.gain[0] = 5.0f;
    ck_assert_int_eq(fw_accel_set_cal(&a, &cal), FW_ERR_TOO_HIGH);
    ck_assert(a.cal.gain[0] == 1.0f);
}
END_TEST

START_TEST(test_low_pass_step)
{
    fw_accel_t a;
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    fw_accel_init(&a, &cal, 1000u);
    int16_t raw[3] = {0, 0, 0};
    fw_accel_update(&a, raw);
    raw[0] = LSB_G;
    /* first-order at 20 Hz: tau = 7.96 ms -> 63 % after 8 samples */
    int32_t mm[3];
    for (int k = 0; k < 8; k++) {
        raw[1] = (int16_t)(k & 1); /* dither */
        fw_accel_update(&a, raw);
    }
    fw_accel_read_mm_s2(&a, mm);
    ck_assert_int_gt(mm[0], 9807 * 55 / 100);
    ck_assert_int_lt(mm[0], 9807 * 70 / 100);
    for (int k = 0; k < 200; k++) {
        raw[1] = (int16_t)(k & 1);
        fw_accel_update(&a, raw);
    }
    fw_accel_read_mm_s2(&a, mm);
    ck_assert_int_le(absi(mm[0] - 9807), 2);
    /* a single spike is attenuated */
    raw[0] = 32000;
    fw_accel_update(&a, raw);
    raw[0] = LSB_G;
    fw_accel_read_mm_s2(&a, mm);
    ck_assert_int_lt(mm[0], 9807 * 2);
}
END_TEST

START_TEST(test_stuck_detected_noise_not)
{
    fw_accel_t a;
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    fw_accel_init(&a, &cal, 1000u);
    int16_t raw[3] = {12, -40, LSB_G};
    for (int k = 0; k < 5 * FW_CFG_ACCEL_STUCK_SAMPLES; k++) {
        raw[0] = (int16_t)(12 + (k % 3) - 1); /* one noisy axis is enough */
        ck_assert_uint_eq(fw_accel_update(&a, raw), 0);
    }
    raw[0] = 13;
    fw_accel_update(&a, raw);
    raw[0] = 12; /* one change, then FW_CFG_ACCEL_STUCK_SAMPLES - 1 repeats */
    for (int k = 0; k < FW_CFG_ACCEL_STUCK_SAMPLES; k++) {
        ck_assert_uint_eq(fw_accel_update(&a, raw) & FW_ACCEL_STUCK, 0);
    }
    ck_assert(fw_accel_update(&a, raw) & FW_ACCEL_STUCK);
    raw[0] = 50;
    ck_assert(fw_accel_update(&a, raw) & FW_ACCEL_STUCK); /* latched */
    fw_accel_clear(&a);
    ck_assert_uint_eq(fw_accel_update(&a, raw), 0);
}
END_TEST

START_TEST(test_saturation_detected)
{
    fw_accel_t a;
    fw_accel_cal_t cal;
    fw_accel_cal_identity(&cal);
    fw_accel_init(&a, &cal, 1000u);
    int16_t raw[3] = {0, 0, -32768};
    for (int k = 0; k < FW_CFG_ACCEL_SAT_SAMPLES - 1; k++) {
        raw[0] = (int16_t)(k & 1);
        ck_assert_uint_eq(fw_accel_update(&a, raw) & FW_ACCEL_SATURATED, 0);
    }
    raw[0] = 7;
    ck_assert(fw_accel_update(&a, raw) & FW_ACCEL_SATURATED);
    /* a short shock is not a failure */
    fw_accel_clear(&a);
    raw[2] = 32767;
    fw_accel_update(&a, raw);
    raw[2] = 100;
    for (int k = 0; k < 3 * FW_CFG_ACCEL_SAT_SAMPLES; k++) {
        raw[0] = (int16_t)(k & 1);
        ck_assert_uint_eq(fw_accel_update(&a, raw), 0);
    }
}
END_TEST

static Suite *fw_accel_suite(void)
{
    Suite *s = suite_create("fw_accel");
    TCase *tc = tcase_create("accel");
    tcase_add_test(tc, test_gravity_at_rest_in_si);
    tcase_add_test(tc, test_calibration_offset_gain_map_sign);
    tcase_add_test(tc, test_cal_refusals);
    tcase_add_test(tc, test_low_pass_step);
    tcase_add_test(tc, test_stuck_detected_noise_not);
    tcase_add_test(tc, test_saturation_detected);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_accel_suite)
