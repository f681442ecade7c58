/* test_co_emcy.c -- the EMCY producer on its own (co_emcy.h): it needs only
 * the node's objects and a way out, no co_node_t. Frame layout, error
 * register and history, the inhibit time, the NMT gate, the COB-ID's valid
 * bit, a full active list counted. */
#include <check.h>
#include <string.h>

#include "co_emcy.h"
#include "co_fake.h"
#include "unit.h"

static co_od_t od;
static fake_bus_t bus;
static uint32_t failed;
static co_tx_t tx;
static co_emcy_t e;

static void up(void)
{
    memset(&bus, 0, sizeof bus);
    failed = 0;
    co_od_reset(&od, CO_OD_KIND_SMALL, 4, 0x0000u, 0xFFFFu);
    tx = (co_tx_t){.send = fake_send, .ctx = &bus, .failed = &failed};
    co_emcy_init(&e, &od, &tx);
    e.may_send = true;
    e.now_us = 1000;
}

START_TEST(test_raise_sends_and_records)
{
    up();
    ck_assert_int_eq(co_emcy_raise(&e, CO_EMCY_OVER_TEMP, CO_EMCY_OVER_TEMP_ER, 7), CO_OK);
    const co_frame_t *f = fake_last(&bus, 0x084);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 8);
    ck_assert_uint_eq(f->data[0] | (f->data[1] << 8), CO_EMCY_OVER_TEMP);
    ck_assert_uint_eq(f->data[2], CO_EMCY_OVER_TEMP_ER | 0x01u);
    ck_assert_uint_eq(f->data[3], 7);
    ck_assert_uint_eq(od.ram.error_register, CO_EMCY_OVER_TEMP_ER | 0x01u);
    ck_assert_uint_eq(od.ram.error_count, 1);
    ck_assert_uint_eq(od.ram.error_field[0], CO_EMCY_OVER_TEMP | (7u << 16));
    ck_assert(co_emcy_active(&e, CO_EMCY_OVER_TEMP));
    /* raised again while active: nothing new */
    ck_assert_int_eq(co_emcy_raise(&e, CO_EMCY_OVER_TEMP, CO_EMCY_OVER_TEMP_ER, 7), CO_OK);
    ck_assert_int_eq(fake_count(&bus, 0x084), 1);
    co_emcy_clear(&e, CO_EMCY_OVER_TEMP);
    f = fake_last(&bus, 0x084);
    ck_assert_uint_eq(f->data[0] | (f->data[1] << 8), 0x0000u);
    ck_assert_uint_eq(od.ram.error_register, 0);
    ck_assert_uint_eq(co_emcy_register(&e), 0);
}
END_TEST

START_TEST(test_inhibit_time_and_nmt_gate)
{
    up();
    od.ram.emcy_inhibit_100us = 100;   /* 10 ms */
    (void)co_emcy_raise(&e, 0x1000, 0x01, 0);
    (void)co_emcy_raise(&e, 0x2310, 0x02, 0);
    ck_assert_int_eq(fake_count(&bus, 0x084), 1);   /* the second waits */
    e.now_us += 9999;
    co_emcy_process(&e);
    ck_assert_int_eq(fake_count(&bus, 0x084), 1);
    e.now_us += 1;
    co_emcy_process(&e);
    ck_assert_int_eq(fake_count(&bus, 0x084), 2);
    /* stopped: queued, sent when allowed again */
    e.may_send = false;
    e.now_us += 20000;
    (void)co_emcy_raise(&e, 0x8400, 0x20, 0);
    ck_assert_int_eq(fake_count(&bus, 0x084), 2);
    e.may_send = true;
    co_emcy_process(&e);
    ck_assert_int_eq(fake_count(&bus, 0x084), 3);
}
END_TEST

START_TEST(test_invalid_cob_sends_nothing)
{
    up();
    od.ram.cob_id_emcy |= 0x80000000u;
    (void)co_emcy_raise(&e, 0x1000, 0x01, 0);
    ck_assert_int_eq(bus.n, 0);
    ck_assert_uint_eq(e.q_len, 0);
    ck_assert(co_emcy_active(&e, 0x1000));   /* still recorded */
}
END_TEST

START_TEST(test_full_list_counted_and_send_failure_counted)
{
    up();
    for (unsigned i = 0; i < CO_CFG_EMCY_ACTIVE; i++) {
        ck_assert_int_eq(co_emcy_raise(&e, (uint16_t)(0x1000u + i), 0x01, 0), CO_OK);
    }
    ck_assert_int_eq(co_emcy_raise(&e, 0x2310, 0x02, 0), CO_ERR_FULL);
    ck_assert_uint_eq(e.dropped, 1);
    ck_assert_uint_eq(od.ram.error_register & 0x02u, 0x02u);   /* the register still shows it */
    bus.fail = 1;
    co_emcy_clear(&e, 0x1000);
    ck_assert_uint_eq(failed, 1);
}
END_TEST

static Suite *co_emcy_suite(void)
{
    Suite *s = suite_create("co_emcy");
    TCase *tc = tcase_create("emcy");
    tcase_add_test(tc, test_raise_sends_and_records);
    tcase_add_test(tc, test_inhibit_time_and_nmt_gate);
    tcase_add_test(tc, test_invalid_cob_sends_nothing);
    tcase_add_test(tc, test_full_list_counted_and_send_failure_counted);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(co_emcy_suite)
