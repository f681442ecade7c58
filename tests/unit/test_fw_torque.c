/*
 * test_fw_torque.c -- torque reading, zero offset and range check.
 */
#include "fw_torque.h"
#include "unit.h"

START_TEST(test_offset_subtracted)
{
    fw_torque_t t;
    fw_torque_init(&t, 250, 30000, 1000u);
    ck_assert(fw_torque_update(&t, 1250));
    ck_assert_int_eq(fw_torque_mNm(&t), 1000);
}
END_TEST

START_TEST(test_zero_stores_reading)
{
    fw_torque_t t;
    fw_torque_init(&t, 0, 30000, 1000u);
    ck_assert_int_eq(fw_torque_zero(&t), FW_ERR_SENSOR); /* no sample yet */
    for (int k = 0; k < 200; k++) {
        fw_torque_update(&t, (k & 1) ? 801 : 799); /* noisy 800 */
    }
    ck_assert_int_eq(fw_torque_zero(&t), FW_OK);
    ck_assert_int_eq(t.offset_mNm, 800);
    ck_assert_int_eq(fw_torque_mNm(&t), 0);
}
END_TEST

START_TEST(test_range_and_failure)
{
    fw_torque_t t;
    fw_torque_init(&t, 0, 30000, 1000u);
    ck_assert(fw_torque_update(&t, 100));
    ck_assert(!fw_torque_update(&t, 30001));
    ck_assert(!fw_torque_update(&t, -30001));
    ck_assert_int_eq(fw_torque_mNm(&t), 100); /* the bad samples were not used */
    fw_torque_fail(&t);
    ck_assert_int_eq(fw_torque_zero(&t), FW_ERR_SENSOR);
    ck_assert_int_eq(t.offset_mNm, 0);
    fw_torque_clear(&t);
    ck_assert_int_eq(fw_torque_zero(&t), FW_OK);
}
END_TEST

START_TEST(test_filter_settles)
{
    fw_torque_t t;
    fw_torque_init(&t, 0, 30000, 1000u);
    fw_torque_update(&t, 0);
    for (int k = 0; k < 10; k++) {
        fw_torque_update(&t, 1000);
    }
    /* tau 10 ms: about 63 % after 10 samples */
    ck_assert_int_gt(fw_torque_mNm(&t), 550);
    ck_assert_int_lt(fw_torque_mNm(&t), 700);
    for (int k = 0; k < 200; k++) {
        fw_torque_update(&t, 1000);
    }
    ck_assert_int_eq(fw_torque_mNm(&t), 1000);
}
END_TEST

static Suite *fw_torque_suite(void)
{
    Suite *s = suite_create("fw_torque");
    TCase *tc = tcase_create("torque");
    tcase_add_test(tc, test_offset_subtracted);
    tcase_add_test(tc, test_zero_stores_reading);
    tcase_add_test(tc, test_range_and_failure);
    tcase_add_test(tc, test_filter_settles);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_torque_suite)
