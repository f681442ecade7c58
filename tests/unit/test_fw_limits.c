/*
 * test_fw_limits.c -- software position limits and the "only motion back"
 * ratchet.
 */
#include "fw_fault.h"
#include "fw_limits.h"
#include "jaco2_arm.h"
#include "unit.h"

START_TEST(test_clamp_inside_and_beyond)
{
    fw_limits_t l;
    fw_limits_init(&l, JACO2_NODE2_POS_MIN_MDEG, JACO2_NODE2_POS_MAX_MDEG, 180000);
    int32_t out = 0;
    ck_assert_uint_eq(fw_limits_clamp(&l, 200000, &out), 0);
    ck_assert_int_eq(out, 200000);
    ck_assert_uint_eq(fw_limits_clamp(&l, 400000, &out), FW_LIMIT_POS_MAX);
    ck_assert_int_eq(out, JACO2_NODE2_POS_MAX_MDEG);
    ck_assert_uint_eq(fw_limits_clamp(&l, -5, &out), FW_LIMIT_POS_MIN);
    ck_assert_int_eq(out, JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_uint_eq(fw_limits_clamp(&l, JACO2_NODE2_POS_MAX_MDEG, &out), 0); /* the limit itself is inside */
    ck_assert_uint_eq(fw_limits_clamp(&l, INT32_MAX, &out), FW_LIMIT_POS_MAX);
    ck_assert_int_eq(out, JACO2_NODE2_POS_MAX_MDEG);
    ck_assert_uint_eq(fw_limits_clamp(&l, INT32_MIN, &out), FW_LIMIT_POS_MIN);
    ck_assert_int_eq(out, JACO2_NODE2_POS_MIN_MDEG);
}
END_TEST

START_TEST(test_set_never_wider_than_seed)
{
    fw_limits_t l;
    fw_limits_init(&l, JACO2_NODE3_POS_MIN_MDEG, JACO2_NODE3_POS_MAX_MDEG, 180000);
    ck_assert_int_eq(fw_limits_set(&l, 18999, 300000, 180000), FW_ERR_TOO_LOW);
    ck_assert_int_eq(fw_limits_set(&l, 20000, 341001, 180000), FW_ERR_TOO_HIGH);
    ck_assert_int_eq(fw_limits_set(&l, 200000, 100000, 180000), FW_ERR_INVALID);
    ck_assert_int_eq(fw_limits_set(&l, 100000, 100000, 180000), FW_ERR_INVALID);
    ck_assert_int_eq(l.min_mdeg, JACO2_NODE3_POS_MIN_MDEG); /* unchanged on refusal */
    ck_assert_int_eq(l.max_mdeg, JACO2_NODE3_POS_MAX_MDEG);
    ck_assert_int_eq(fw_limits_set(&l, 100000, 200000, 180000), FW_OK);
    int32_t out;
    ck_assert_uint_eq(fw_limits_clamp(&l, 250000, &out), FW_LIMIT_POS_MAX);
    ck_assert_int_eq(out, 200000);
    ck_assert_int_eq(fw_limits_set(&l, JACO2_NODE3_POS_MIN_MDEG, JACO2_NODE3_POS_MAX_MDEG, 180000), FW_OK); /* back to the seed's */
    ck_assert_uint_eq(fw_limits_clamp(&l, 250000, &out), 0);
}
END_TEST

START_TEST(test_outside_only_motion_back)
{
    fw_limits_t l;
    fw_limits_init(&l, JACO2_NODE2_POS_MIN_MDEG, JACO2_NODE2_POS_MAX_MDEG, 330000); /* powered up 20 deg above */
    ck_assert(fw_limits_outside(&l, 330000));
    ck_assert_int_eq(fw_limits_check_target(&l, 331000, 330000), FW_ERR_AWAY);
    ck_assert_int_eq(fw_limits_check_target(&l, 330000, 330000), FW_OK); /* hold */
    ck_assert_int_eq(fw_limits_check_target(&l, 320000, 330000), FW_OK);
    int32_t out;
    ck_assert_uint_eq(fw_limits_clamp(&l, 320000, &out), 0);
    ck_assert_int_eq(out, 320000);
    /* the ratchet follows the actuator in, never out */
    fw_limits_track(&l, 325000);
    ck_assert_int_eq(l.hi_mdeg, 325000);
    fw_limits_track(&l, 328000);
    ck_assert_int_eq(l.hi_mdeg, 325000);
    ck_assert_uint_eq(fw_limits_clamp(&l, 330000, &out), FW_LIMIT_POS_MAX);
    ck_assert_int_eq(out, 325000);
    fw_limits_track(&l, 300000); /* inside: the normal limit again */
    ck_assert_int_eq(l.hi_mdeg, JACO2_NODE2_POS_MAX_MDEG);
    ck_assert(!fw_limits_outside(&l, 300000));
    ck_assert_int_eq(fw_limits_check_target(&l, 400000, 300000), FW_OK);
}
END_TEST

START_TEST(test_outside_below)
{
    fw_limits_t l;
    fw_limits_init(&l, 0, JACO2_FINGER_TRAVEL_MDEG, -50000); /* a finger below 0 */
    ck_assert_int_eq(fw_limits_check_target(&l, -60000, -50000), FW_ERR_AWAY);
    ck_assert_int_eq(fw_limits_check_target(&l, 100000, -50000), FW_OK);
    fw_limits_track(&l, -10000);
    ck_assert_int_eq(l.lo_mdeg, -10000);
    fw_limits_track(&l, 5);
    ck_assert_int_eq(l.lo_mdeg, 0);
}
END_TEST

static Suite *fw_limits_suite(void)
{
    Suite *s = suite_create("fw_limits");
    TCase *tc = tcase_create("limits");
    tcase_add_test(tc, test_clamp_inside_and_beyond);
    tcase_add_test(tc, test_set_never_wider_than_seed);
    tcase_add_test(tc, test_outside_only_motion_back);
    tcase_add_test(tc, test_outside_below);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_limits_suite)
