/* test_co_hb.c -- the heartbeat service on its own (co_hb.h): it needs only
 * the node's objects and a way out, no co_node_t. Boot-up, the producer's
 * period, a consumer's deadline, loss and return, the 0x1016 checks. */
#include <check.h>
#include <string.h>

#include "co_fake.h"
#include "co_hb.h"
#include "unit.h"

static co_od_t od;
static fake_bus_t bus;
static uint32_t failed;
static co_tx_t tx;
static co_hb_t hb;

static void up(uint32_t watch)
{
    memset(&bus, 0, sizeof bus);
    failed = 0;
    co_od_reset(&od, CO_OD_KIND_BIG, 2, 0x0000u, 0xFFFFu);
    od.ram.consumer_hb[0] = watch;
    tx = (co_tx_t){.send = fake_send, .ctx = &bus, .failed = &failed};
    co_hb_init(&hb, &od, &tx);
    co_hb_comm_reset(&hb, 0);
}

START_TEST(test_bootup_and_producer)
{
    up(0);
    co_hb_bootup(&hb, 0);
    const co_frame_t *f = fake_last(&bus, 0x702);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 1);
    ck_assert_uint_eq(f->data[0], 0);
    od.ram.producer_hb_ms = 100;
    fake_clear(&bus);
    co_hb_produce(&hb, CO_NMT_BOOTUP, 200000);   /* never in boot-up */
    ck_assert_int_eq(bus.n, 0);
    co_hb_produce(&hb, CO_NMT_PRE_OPERATIONAL, 99999);
    ck_assert_int_eq(bus.n, 0);
    co_hb_produce(&hb, CO_NMT_PRE_OPERATIONAL, 100000);
    ck_assert_int_eq(fake_count(&bus, 0x702), 1);
    ck_assert_uint_eq(fake_last(&bus, 0x702)->data[0], CO_NMT_PRE_OPERATIONAL);
    co_hb_produce(&hb, CO_NMT_OPERATIONAL, 150000);
    ck_assert_int_eq(fake_count(&bus, 0x702), 1);
    co_hb_produce(&hb, CO_NMT_OPERATIONAL, 200000);
    ck_assert_int_eq(fake_count(&bus, 0x702), 2);
    ck_assert_uint_eq(fake_last(&bus, 0x702)->data[0], CO_NMT_OPERATIONAL);
}
END_TEST

START_TEST(test_consumer_loss_and_return)
{
    up((0x10u << 16) | 50u);   /* node 0x10 within 50 ms */
    ck_assert_uint_eq(co_hb_rx(&hb, 0x11, 1, 0), 0);          /* not watched */
    ck_assert_uint_eq(co_hb_timeouts(&hb, 1000000), 0);       /* not armed before a first one */
    ck_assert_uint_eq(co_hb_rx(&hb, 0x10, 1, 1000), CO_HB_CONSUMED);
    ck_assert_uint_eq(co_hb_rx(&hb, 0x10, 2, 1000), CO_HB_CONSUMED | CO_HB_BAD_LEN);
    ck_assert_uint_eq(co_hb_timeouts(&hb, 51000), 0);
    ck_assert_uint_eq(co_hb_timeouts(&hb, 51001), 0x1u);
    ck_assert(co_hb_any_lost(&hb));
    ck_assert_uint_eq(co_hb_timeouts(&hb, 900000), 0);        /* reported once */
    ck_assert_uint_eq(co_hb_rx(&hb, 0x10, 1, 900000), CO_HB_CONSUMED | CO_HB_RESUMED);
    ck_assert(!co_hb_any_lost(&hb));
}
END_TEST

START_TEST(test_check_write_1016)
{
    up((0x10u << 16) | 50u);
    ck_assert_uint_eq(co_hb_check_write(&hb, 2, (0x10u << 16) | 80u), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(co_hb_check_write(&hb, 1, (0x10u << 16) | 80u), 0);   /* its own slot */
    ck_assert_uint_eq(co_hb_check_write(&hb, 2, (0x80u << 16) | 80u), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(co_hb_check_write(&hb, 2, 0x01000000u), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(co_hb_check_write(&hb, 2, (0x11u << 16) | 80u), 0);
}
END_TEST

static Suite *co_hb_suite(void)
{
    Suite *s = suite_create("co_hb");
    TCase *tc = tcase_create("hb");
    tcase_add_test(tc, test_bootup_and_producer);
    tcase_add_test(tc, test_consumer_loss_and_return);
    tcase_add_test(tc, test_check_write_1016);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(co_hb_suite)
