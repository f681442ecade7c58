/* test_co_nmt.c -- NMT slave, heartbeat producer/consumer, EMCY producer. */
#include <check.h>

#include "co_fake.h"
#include "unit.h"

static co_node_t node;
static fake_bus_t bus;
static int ev_count[8];
static uint32_t ev_arg[8];

static void on_event(void *ctx, co_node_t *n, co_event_t ev, uint32_t arg)
{
    (void)ctx;
    (void)n;
    ev_count[ev]++;
    ev_arg[ev] = arg;
}

static void setup(void)
{
    memset(ev_count, 0, sizeof ev_count);
    co_app_t app = {.event = on_event};
    node_up(&node, &bus, 3, CO_OD_KIND_BIG, &app);
}

START_TEST(boot_up_then_pre_operational)
{
    ck_assert_int_eq(bus.n, 1);
    ck_assert_uint_eq(bus.f[0].id, 0x703);
    ck_assert_uint_eq(bus.f[0].len, 1);
    ck_assert_uint_eq(bus.f[0].data[0], 0);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
}
END_TEST

START_TEST(init_refuses_bad_ids)
{
    co_node_t n2;
    co_node_cfg_t cfg = {.node_id = 0, .kind = 0, .send = fake_send, .send_ctx = &bus};
    ck_assert_int_eq(co_node_init(&n2, &cfg, 0), CO_ERR_ARG);
    cfg.node_id = 128;
    ck_assert_int_eq(co_node_init(&n2, &cfg, 0), CO_ERR_ARG);
    cfg.node_id = 1;
    cfg.kind = 3;
    ck_assert_int_eq(co_node_init(&n2, &cfg, 0), CO_ERR_ARG);
    cfg.kind = 0;
    cfg.send = NULL;
    ck_assert_int_eq(co_node_init(&n2, &cfg, 0), CO_ERR_ARG);
}
END_TEST

START_TEST(nmt_commands_and_addressing)
{
    nmt(&node, CO_NMT_CS_START, 3, 10);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_OPERATIONAL);
    nmt(&node, CO_NMT_CS_STOP, 4, 20);               /* someone else */
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_OPERATIONAL);
    nmt(&node, CO_NMT_CS_STOP, 0, 30);               /* broadcast */
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_STOPPED);
    nmt(&node, CO_NMT_CS_PREOP, 3, 40);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
    ck_assert_int_ge(ev_count[CO_EV_NMT_STATE], 3);
}
END_TEST

START_TEST(nmt_wrong_length_and_unknown_command_counted)
{
    co_frame_t f = {.id = 0, .len = 1, .data = {CO_NMT_CS_START}};
    co_node_rx(&node, &f, 5);
    f.len = 3;
    co_node_rx(&node, &f, 6);
    nmt(&node, 0x55, 3, 7);
    ck_assert_uint_eq(node.cnt.nmt_bad_len, 3);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
}
END_TEST

START_TEST(stopped_node_answers_nmt_only)
{
    nmt(&node, CO_NMT_CS_STOP, 3, 10);
    fake_clear(&bus);
    co_frame_t f = frame8(0x603, 0x40, 0x00, 0x10, 0, 0, 0, 0, 0);
    co_node_rx(&node, &f, 20);
    ck_assert_int_eq(fake_count(&bus, 0x583), 0);
    ck_assert_uint_ge(node.cnt.rx_ignored, 1);
    /* The heartbeat goes on, with state 4. */
    co_node_process(&node, 200000);
    const co_frame_t *hb = fake_last(&bus, 0x703);
    ck_assert_ptr_nonnull(hb);
    ck_assert_uint_eq(hb->data[0], 0x04);
}
END_TEST

START_TEST(heartbeat_producer_period)
{
    fake_clear(&bus);
    for (uint32_t t = 0; t <= 1000000; t += 1000) {
        co_node_process(&node, t);
    }
    /* 0x1017 = 100 ms: 10 heartbeats in one second, state pre-operational. */
    ck_assert_int_eq(fake_count(&bus, 0x703), 10);
    ck_assert_uint_eq(fake_last(&bus, 0x703)->data[0], 0x7F);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1017, 0, 0, 2, 1000000), 0);
    fake_clear(&bus);
    for (uint32_t t = 1000000; t <= 2000000; t += 1000) {
        co_node_process(&node, t);
    }
    ck_assert_int_eq(fake_count(&bus, 0x703), 0);   /* 0 = off */
}
END_TEST

START_TEST(reset_communication_restores_comm_objects_only)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1017, 0, 250, 2, 10), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6073, 0, 500, 2, 20), 0);
    nmt(&node, CO_NMT_CS_START, 3, 30);
    fake_clear(&bus);
    nmt(&node, CO_NMT_CS_RESET_COMM, 3, 40);
    ck_assert_ptr_nonnull(fake_last(&bus, 0x703));   /* boot-up again */
    ck_assert_uint_eq(fake_last(&bus, 0x703)->data[0], 0);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
    ck_assert_uint_eq(node.od.ram.producer_hb_ms, 100);
    ck_assert_uint_eq(node.od.ram.max_current_permille, 500);
    ck_assert_int_eq(ev_count[CO_EV_RESET_COMM], 1);
}
END_TEST

START_TEST(reset_node_restores_everything)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6073, 0, 500, 2, 20), 0);
    nmt(&node, CO_NMT_CS_RESET_NODE, 0, 40);
    ck_assert_uint_eq(node.od.ram.max_current_permille, 1000);
    ck_assert_int_eq(ev_count[CO_EV_RESET_NODE], 1);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
}
END_TEST

START_TEST(heartbeat_consumer_loss_and_resume)
{
    /* Watch node 0x7F (the default of 0x1016:1) with 500 ms. */
    co_frame_t hb = {.id = 0x77F, .len = 1, .data = {0x05}};
    /* No monitoring before the first heartbeat. */
    co_node_process(&node, 2000000);
    ck_assert_int_eq(ev_count[CO_EV_HB_LOSS], 0);
    co_node_rx(&node, &hb, 2000000);
    co_node_process(&node, 2400000);
    ck_assert_int_eq(ev_count[CO_EV_HB_LOSS], 0);
    fake_clear(&bus);
    co_node_process(&node, 2600000);
    ck_assert_int_eq(ev_count[CO_EV_HB_LOSS], 1);
    ck_assert_uint_eq(ev_arg[CO_EV_HB_LOSS], 0x7F);
    const co_frame_t *em = fake_last(&bus, 0x83);
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->data[0] | (em->data[1] << 8), 0x8130);
    ck_assert_uint_eq(em->data[2] & 0x11u, 0x11u);   /* generic + communication */
    co_node_process(&node, 4000000);
    ck_assert_int_eq(ev_count[CO_EV_HB_LOSS], 1);   /* once */
    fake_clear(&bus);
    co_node_rx(&node, &hb, 4100000);
    ck_assert_int_eq(ev_count[CO_EV_HB_RESUMED], 1);
    em = fake_last(&bus, 0x83);
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->data[0] | (em->data[1] << 8), 0x0000);
    ck_assert_uint_eq(node.od.ram.error_register, 0);
    /* A heartbeat of the wrong length is counted, not taken. */
    hb.len = 2;
    co_node_rx(&node, &hb, 4200000);
    ck_assert_uint_eq(node.cnt.hb_bad_len, 1);
}
END_TEST

START_TEST(heartbeat_consumer_config_checks)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1016, 2, (0x7Fu << 16) | 100u, 4, 1),
                      CO_SDO_AB_PARAM_INCOMPAT);   /* node 0x7F already watched */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1016, 2, (0x80u << 16) | 100u, 4, 1),
                      CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1016, 2, (0x10u << 16) | 100u, 4, 1), 0);
    ck_assert_uint_eq(node.hb.slot[1].node_id, 0x10);
    ck_assert_uint_eq(node.hb.slot[1].time_ms, 100);
}
END_TEST

START_TEST(emcy_raise_history_and_clear)
{
    fake_clear(&bus);
    ck_assert_int_eq(co_emcy_raise(&node.emcy, CO_EMCY_OVER_TEMP, CO_EMCY_OVER_TEMP_ER, 0), CO_OK);
    const co_frame_t *em = fake_last(&bus, 0x83);
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->len, 8);
    ck_assert_uint_eq(em->data[0] | (em->data[1] << 8), 0x4310);
    ck_assert_uint_eq(em->data[2], 0x09);
    ck_assert_uint_eq(node.od.ram.error_register, 0x09);
    ck_assert_uint_eq(node.od.ram.error_count, 1);
    ck_assert_uint_eq(node.od.ram.error_field[0] & 0xFFFF, 0x4310);
    /* The same error again: no new frame. */
    fake_clear(&bus);
    ck_assert_int_eq(co_emcy_raise(&node.emcy, CO_EMCY_OVER_TEMP, CO_EMCY_OVER_TEMP_ER, 0), CO_OK);
    ck_assert_int_eq(bus.n, 0);
    co_emcy_raise(&node.emcy, CO_EMCY_POS_LIMIT, CO_EMCY_POS_LIMIT_ER, 1);
    ck_assert_uint_eq(node.od.ram.error_register, 0x29);
    ck_assert_uint_eq(node.od.ram.error_field[0] & 0xFFFF, 0x8612);
    ck_assert_uint_eq(node.od.ram.error_field[1] & 0xFFFF, 0x4310);
    fake_clear(&bus);
    co_emcy_clear(&node.emcy, CO_EMCY_OVER_TEMP);
    em = fake_last(&bus, 0x83);
    ck_assert_uint_eq(em->data[0] | (em->data[1] << 8), 0);
    ck_assert_uint_eq(em->data[2], 0x21);
    co_emcy_clear(&node.emcy, CO_EMCY_POS_LIMIT);
    ck_assert_uint_eq(node.od.ram.error_register, 0);
    /* 0x1003: write 0 clears, anything else is refused. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1003, 0, 3, 1, 5), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1003, 0, 0, 1, 5), 0);
    ck_assert_uint_eq(node.od.ram.error_count, 0);
    ck_assert_uint_eq(node.od.ram.error_field[0], 0);
}
END_TEST

START_TEST(emcy_inhibit_time_queues)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1015, 0, 100, 2, 0), 0);   /* 10 ms */
    fake_clear(&bus);
    co_emcy_raise(&node.emcy, 0x1000, 1, 0);
    co_emcy_raise(&node.emcy, 0x2310, 2, 0);
    ck_assert_int_eq(fake_count(&bus, 0x83), 1);
    co_node_process(&node, 5000);
    ck_assert_int_eq(fake_count(&bus, 0x83), 1);
    co_node_process(&node, 10000);
    ck_assert_int_eq(fake_count(&bus, 0x83), 2);
    ck_assert_uint_eq(fake_last(&bus, 0x83)->data[0], 0x10);
}
END_TEST

START_TEST(emcy_waits_while_stopped)
{
    nmt(&node, CO_NMT_CS_STOP, 3, 0);
    fake_clear(&bus);
    co_emcy_raise(&node.emcy, 0x1000, 1, 0);
    ck_assert_int_eq(fake_count(&bus, 0x83), 0);
    nmt(&node, CO_NMT_CS_PREOP, 3, 10);
    co_node_process(&node, 20);
    ck_assert_int_eq(fake_count(&bus, 0x83), 1);
}
END_TEST

START_TEST(tx_failure_is_counted)
{
    bus.fail = 1;
    co_node_process(&node, 100000);
    ck_assert_uint_eq(node.cnt.tx_failed, 1);
}
END_TEST

static Suite *co_nmt_suite(void)
{
    Suite *s = suite_create("co_nmt");
    TCase *t = tcase_create("nmt");
    tcase_add_checked_fixture(t, setup, NULL);
    tcase_add_test(t, boot_up_then_pre_operational);
    tcase_add_test(t, init_refuses_bad_ids);
    tcase_add_test(t, nmt_commands_and_addressing);
    tcase_add_test(t, nmt_wrong_length_and_unknown_command_counted);
    tcase_add_test(t, stopped_node_answers_nmt_only);
    tcase_add_test(t, heartbeat_producer_period);
    tcase_add_test(t, reset_communication_restores_comm_objects_only);
    tcase_add_test(t, reset_node_restores_everything);
    tcase_add_test(t, heartbeat_consumer_loss_and_resume);
    tcase_add_test(t, heartbeat_consumer_config_checks);
    tcase_add_test(t, emcy_raise_history_and_clear);
    tcase_add_test(t, emcy_inhibit_time_queues);
    tcase_add_test(t, emcy_waits_while_stopped);
    tcase_add_test(t, tx_failure_is_counted);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_nmt_suite)
