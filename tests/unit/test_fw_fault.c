/*
 * test_fw_fault.c -- fault and limit codes: distinct, named, mapped.
 */
#include <string.h>

#include "fw_fault.h"
#include "fw_types.h"
#include "unit.h"

START_TEST(test_codes_distinct_and_named)
{
    for (int a = 0; a < FW_FAULT_CODE_COUNT; a++) {
        ck_assert_str_ne(fw_fault_name((fw_fault_code_t)a), "?");
        ck_assert_uint_ne(fw_fault_emcy_hint((fw_fault_code_t)a), 0); /* every fault reportable */
        for (int b = a + 1; b < FW_FAULT_CODE_COUNT; b++) {
            ck_assert_str_ne(fw_fault_name((fw_fault_code_t)a), fw_fault_name((fw_fault_code_t)b));
        }
    }
    for (int a = 0; a < FW_LIMIT_CODE_COUNT; a++) {
        ck_assert_str_ne(fw_limit_name((fw_limit_code_t)a), "?");
        for (int b = a + 1; b < FW_LIMIT_CODE_COUNT; b++) {
            ck_assert_str_ne(fw_limit_name((fw_limit_code_t)a), fw_limit_name((fw_limit_code_t)b));
        }
    }
    ck_assert_str_eq(fw_fault_name(FW_FAULT_CODE_COUNT), "?");
    ck_assert_str_eq(fw_limit_name((fw_limit_code_t)99), "?");
    ck_assert_uint_eq(fw_fault_emcy_hint((fw_fault_code_t)99), 0);
}
END_TEST

START_TEST(test_masks)
{
    ck_assert_uint_eq(FW_FAULT_ALL, 0xFFu);
    ck_assert_uint_eq(FW_FAULT_SENSORS & (FW_FAULT_OVER_TEMP | FW_FAULT_OVER_CURRENT | FW_FAULT_FOLLOWING), 0);
    ck_assert_uint_eq(FW_LIMIT_POS_MAX, 1u << FW_LIMIT_CODE_POS_MAX);
    ck_assert_int_eq(fw_fault_first(0), -1);
    ck_assert_int_eq(fw_fault_first(FW_FAULT_ACCEL | FW_FAULT_FOLLOWING), FW_FAULT_CODE_FOLLOWING);
    ck_assert_uint_eq(fw_fault_emcy_hint(FW_FAULT_CODE_OVER_TEMP), 0x4310);
    ck_assert_uint_eq(fw_fault_emcy_hint(FW_FAULT_CODE_FOLLOWING), 0x8611);
    /* the following error is a limit: the drive holds (docs/decisions.md) */
    ck_assert_str_eq(fw_limit_name(FW_LIMIT_CODE_FOLLOWING), "following_error");
    ck_assert_uint_eq(fw_limit_emcy_hint(FW_LIMIT_CODE_FOLLOWING), 0x8611);
    ck_assert_uint_eq(FW_LIMIT_ALL & FW_LIMIT_FOLLOWING, FW_LIMIT_FOLLOWING);
}
END_TEST

START_TEST(test_err_names)
{
    ck_assert_str_eq(fw_err_str(FW_OK), "FW_OK");
    ck_assert_str_eq(fw_err_str(FW_ERR_TOO_HIGH), "FW_ERR_TOO_HIGH");
    ck_assert_str_eq(fw_err_str(FW_ERR_SENSOR), "FW_ERR_SENSOR");
    ck_assert_str_eq(fw_err_str((fw_err_t)-99), "FW_ERR_?");
    for (int e = FW_ERR_SENSOR; e < 0; e++) {
        ck_assert(strncmp(fw_err_str((fw_err_t)e), "FW_ERR_", 7) == 0);
        ck_assert_str_ne(fw_err_str((fw_err_t)e), "FW_ERR_?");
    }
    ck_assert_str_eq(fw_type_name(FW_TYPE_FINGER), "finger");
    ck_assert_str_eq(fw_type_name(FW_TYPE_COUNT), "?");
}
END_TEST

static Suite *fw_fault_suite(void)
{
    Suite *s = suite_create("fw_fault");
    TCase *tc = tcase_create("codes");
    tcase_add_test(tc, test_codes_distinct_and_named);
    tcase_add_test(tc, test_masks);
    tcase_add_test(tc, test_err_names);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_fault_suite)
