/* test_co_od.c -- the generated object dictionary: lookup, factory values,
 * ranges, encoding. */
#include <check.h>
#include <string.h>

#include "co_od.h"
#include "jaco2_arm.h"
#include "unit.h"

START_TEST(table_is_sorted_and_unique)
{
    ck_assert_uint_gt(co_od_count(), 100);
    for (size_t i = 1; i < co_od_count(); i++) {
        const co_od_entry_t *a = co_od_at(i - 1), *b = co_od_at(i);
        uint32_t ka = ((uint32_t)a->index << 8) | a->sub, kb = ((uint32_t)b->index << 8) | b->sub;
        ck_assert_uint_lt(ka, kb);
    }
    ck_assert_ptr_null(co_od_at(co_od_count()));
}
END_TEST

START_TEST(find_every_entry_and_say_why_not)
{
    for (size_t i = 0; i < co_od_count(); i++) {
        const co_od_entry_t *e = co_od_at(i);
        ck_assert_ptr_eq(co_od_find(e->index, e->sub, NULL), e);
    }
    uint32_t ab = 0;
    ck_assert_ptr_null(co_od_find(0x1234, 0, &ab));
    ck_assert_uint_eq(ab, CO_SDO_AB_NO_OBJECT);
    ck_assert_ptr_null(co_od_find(0x1018, 9, &ab));
    ck_assert_uint_eq(ab, CO_SDO_AB_NO_SUB);
    ck_assert_ptr_null(co_od_find(0x6041, 1, &ab));
    ck_assert_uint_eq(ab, CO_SDO_AB_NO_SUB);
    ck_assert_ptr_null(co_od_find(0x0000, 0, &ab));
    ck_assert_uint_eq(ab, CO_SDO_AB_NO_OBJECT);
    ck_assert_ptr_null(co_od_find(0xFFFF, 0xFF, &ab));
    ck_assert_uint_eq(ab, CO_SDO_AB_NO_OBJECT);
}
END_TEST

START_TEST(factory_values_per_kind_and_node)
{
    co_od_t od;
    co_od_reset(&od, CO_OD_KIND_BIG, 2, 0, 0xFFFF);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1000, 0), 0x00020192u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1014, 0), 0x82u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1200, 1), 0x602u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1800, 1), 0x40000182u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1402, 1), 0x80000402u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6075, 0), JACO2_BIG_CURRENT_CAP_MA);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6080, 0), JACO2_BIG_SPEED_CAP_RPM);
    /* Seed: joint 2 is limited to 50 ... 310 deg: a node-specific value of
     * its kind's table. */
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 1), JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 2), JACO2_NODE2_POS_MAX_MDEG);
    co_od_reset(&od, CO_OD_KIND_BIG, 3, 0, 0xFFFF);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 1), JACO2_NODE3_POS_MIN_MDEG);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 2), JACO2_NODE3_POS_MAX_MDEG);
    co_od_reset(&od, CO_OD_KIND_BIG, 1, 0, 0xFFFF);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 1), JACO2_NODE1_POS_MIN_MDEG);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 2), JACO2_NODE1_POS_MAX_MDEG);
    ck_assert_int_ne(JACO2_NODE1_POS_MIN_MDEG, JACO2_NODE2_POS_MIN_MDEG); /* the case is real */
    co_od_reset(&od, CO_OD_KIND_SMALL, 5, 0, 0xFFFF);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6075, 0), JACO2_SMALL_CURRENT_CAP_MA);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6080, 0), JACO2_SMALL_SPEED_CAP_RPM);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1018, 2), 2u);
    co_od_reset(&od, CO_OD_KIND_FINGER, 8, 0, 0xFFFF);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6075, 0), JACO2_FINGER_CURRENT_CAP_MA);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 1), 0);
    ck_assert_int_eq((int32_t)co_od_get_at(&od, 0x607D, 2), JACO2_FINGER_TRAVEL_MDEG);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6502, 0), 0x81u);
}
END_TEST

START_TEST(reset_of_a_range_leaves_the_rest)
{
    co_od_t od;
    co_od_reset(&od, CO_OD_KIND_BIG, 1, 0, 0xFFFF);
    ck_assert(co_od_set_at(&od, 0x1017, 0, 777));
    ck_assert(co_od_set_at(&od, 0x6073, 0, 500));
    co_od_reset(&od, CO_OD_KIND_BIG, 1, 0x1000, 0x1FFF);
    ck_assert_uint_eq(co_od_get_at(&od, 0x1017, 0), 100u);
    ck_assert_uint_eq(co_od_get_at(&od, 0x6073, 0), 500u);
    ck_assert(!co_od_set_at(&od, 0x1008, 0, 1));   /* a constant string */
    ck_assert(!co_od_set_at(&od, 0x4444, 0, 1));
}
END_TEST

START_TEST(range_checks)
{
    co_od_t od;
    co_od_reset(&od, CO_OD_KIND_SMALL, 4, 0, 0xFFFF);
    const co_od_entry_t *e = co_od_find(0x6073, 0, NULL);
    ck_assert_uint_eq(co_od_check_range(&od, e, 1000), 0);
    ck_assert_uint_eq(co_od_check_range(&od, e, 1001), CO_SDO_AB_VALUE_HIGH);
    e = co_od_find(0x6080, 0, NULL);
    ck_assert_uint_eq(co_od_check_range(&od, e, 8), 0);
    ck_assert_uint_eq(co_od_check_range(&od, e, 9), CO_SDO_AB_VALUE_HIGH);
    e = co_od_find(0x6007, 0, NULL);   /* INTEGER16 0..3 */
    ck_assert_uint_eq(co_od_check_range(&od, e, 0xFFFF), CO_SDO_AB_VALUE_LOW);
    ck_assert_uint_eq(co_od_check_range(&od, e, 4), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(co_od_check_range(&od, e, 3), 0);
    e = co_od_find(0x607A, 0, NULL);
    ck_assert_uint_eq(co_od_check_range(&od, e, 0x80000000u), 0);
    ck_assert_int_eq(co_od_to_int(e, 0xFFFFFFFFu), -1);
}
END_TEST

START_TEST(encoding_is_little_endian)
{
    co_od_t od;
    co_od_reset(&od, CO_OD_KIND_BIG, 1, 0, 0xFFFF);
    uint8_t buf[64];
    const co_od_entry_t *e = co_od_find(0x1000, 0, NULL);
    ck_assert_uint_eq(co_od_read(&od, e, buf, sizeof buf), 4);
    ck_assert_uint_eq(buf[0], 0x92);
    ck_assert_uint_eq(buf[1], 0x01);
    ck_assert_uint_eq(buf[2], 0x02);
    ck_assert_uint_eq(buf[3], 0x00);
    ck_assert_uint_eq(co_od_read(&od, e, buf, 3), 0);   /* no room */
    e = co_od_find(0x1008, 0, NULL);
    size_t n = co_od_read(&od, e, buf, sizeof buf);
    ck_assert_uint_gt(n, 4);
    ck_assert_int_eq(memcmp(buf, "JACO2 big", 9), 0);
}
END_TEST

static Suite *co_od_suite(void)
{
    Suite *s = suite_create("co_od");
    TCase *t = tcase_create("od");
    tcase_add_test(t, table_is_sorted_and_unique);
    tcase_add_test(t, find_every_entry_and_say_why_not);
    tcase_add_test(t, factory_values_per_kind_and_node);
    tcase_add_test(t, reset_of_a_range_leaves_the_rest);
    tcase_add_test(t, range_checks);
    tcase_add_test(t, encoding_is_little_endian);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_od_suite)
