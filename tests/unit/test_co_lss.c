/* test_co_lss.c -- the LSS slave (CiA 305) inside a node: every service, bad
 * frames, selective switching, fast scan bit by bit, node-ID configuration
 * within and outside the node's kind, the pending ID taking effect at reset. */
#include <check.h>

#include "co_402.h"
#include "co_fake.h"
#include "support/fake_hal.h"
#include "unit.h"

#define RX 0x7E5u
#define TX 0x7E4u

static co_node_t node;
static fake_bus_t bus;
static int store_rc;
static int stores;
static uint8_t stored_id, stored_bt;

static int store(void *ctx, uint8_t id, uint8_t bt)
{
    (void)ctx;
    stores++;
    stored_id = id;
    stored_bt = bt;
    return store_rc;
}

static void setup(void)
{
    store_rc = 0;
    stores = 0;
    node_up(&node, &bus, 2, CO_OD_KIND_BIG, NULL);
    fake_clear(&bus);
}

/* Sends one LSS request (cs, 32-bit value in bytes 1..4, bytes 5..7). */
static const co_frame_t *lss(uint8_t cs, uint32_t v, uint8_t b5, uint8_t b6, uint8_t b7)
{
    co_frame_t f = frame8(RX, cs, (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16),
                          (uint8_t)(v >> 24), b5, b6, b7);
    fake_clear(&bus);
    co_node_rx(&node, &f, 1000);
    return fake_last(&bus, TX);
}

static void to_config(void) { ck_assert_ptr_null(lss(CO_LSS_SWITCH_GLOBAL, 1, 0, 0, 0)); }

static uint32_t ident(unsigned i) { return co_od_get_at(&node.od, 0x1018u, (uint8_t)(i + 1u)); }

START_TEST(switch_global_and_inquire)
{
    /* Waiting: inquire is not answered. */
    ck_assert_ptr_null(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0));
    ck_assert_uint_eq(node.lss.cnt.not_for_us, 1);
    to_config();
    const co_frame_t *r = lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->len, 8);
    ck_assert_uint_eq(r->data[0], CO_LSS_INQ_NODE_ID);
    ck_assert_uint_eq(r->data[1], 2);
    for (uint8_t i = 0; i < 4u; i++) {
        r = lss((uint8_t)(CO_LSS_INQ_VENDOR + i), 0, 0, 0, 0);
        ck_assert_ptr_nonnull(r);
        ck_assert_uint_eq(r->data[0], CO_LSS_INQ_VENDOR + i);
        ck_assert_uint_eq(co_od_decode(&r->data[1], 4), ident(i));
    }
    ck_assert_uint_eq(ident(1), 1);            /* product code: big actuator */
    ck_assert_uint_eq(ident(3), 2);            /* serial: the node ID it booted with */
    ck_assert_ptr_null(lss(CO_LSS_SWITCH_GLOBAL, 0, 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0));
}
END_TEST

START_TEST(lss_served_in_every_nmt_state)
{
    nmt(&node, CO_NMT_CS_STOP, 0, 10);
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_STOPPED);
    to_config();
    ck_assert_ptr_nonnull(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0));
    nmt(&node, CO_NMT_CS_START, 0, 10);
    ck_assert_ptr_nonnull(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0));
}
END_TEST

START_TEST(bad_frames_counted_never_answered)
{
    to_config();
    co_frame_t f = {.id = RX, .len = 7, .data = {CO_LSS_INQ_NODE_ID}};
    fake_clear(&bus);
    co_node_rx(&node, &f, 1);
    ck_assert_int_eq(bus.n, 0);
    ck_assert_uint_eq(node.lss.cnt.bad_len, 1);
    ck_assert_ptr_null(lss(0x99, 0, 0, 0, 0));
    ck_assert_ptr_null(lss(0x00, 0, 0, 0, 0));
    ck_assert_uint_eq(node.lss.cnt.unknown_cs, 2);
    ck_assert_ptr_null(lss(CO_LSS_SWITCH_GLOBAL, 2, 0, 0, 0));   /* no such state */
    ck_assert_uint_eq(node.lss.cnt.bad_arg, 1);
    ck_assert(node.lss.configuration);
    ck_assert_ptr_null(lss(CO_LSS_IDENT_NON_CONF, 0, 0, 0, 0));  /* always configured */
    ck_assert_uint_eq(node.lss.cnt.unknown_cs, 2);
}
END_TEST

static bool select_node(uint32_t v, uint32_t p, uint32_t r, uint32_t s)
{
    ck_assert_ptr_null(lss(CO_LSS_SEL_VENDOR, v, 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_SEL_VENDOR + 1, p, 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_SEL_VENDOR + 2, r, 0, 0, 0));
    const co_frame_t *a = lss(CO_LSS_SEL_SERIAL, s, 0, 0, 0);
    if (a != NULL) {
        ck_assert_uint_eq(a->data[0], CO_LSS_SEL_ANSWER);
    }
    return a != NULL;
}

START_TEST(switch_selective_matching_and_not)
{
    ck_assert(!select_node(ident(0), ident(1), ident(2), ident(3) + 1u));
    ck_assert(!node.lss.configuration);
    ck_assert(!select_node(ident(0), ident(1) + 1u, ident(2), ident(3)));
    ck_assert(!node.lss.configuration);
    /* Out of order: the serial number alone does not select. */
    ck_assert_ptr_null(lss(CO_LSS_SEL_SERIAL, ident(3), 0, 0, 0));
    ck_assert(!node.lss.configuration);
    ck_assert(select_node(ident(0), ident(1), ident(2), ident(3)));
    ck_assert(node.lss.configuration);
    /* In configuration, selective switching is not for it. */
    ck_assert_ptr_null(lss(CO_LSS_SEL_VENDOR, ident(0), 0, 0, 0));
    ck_assert_uint_eq(node.lss.cnt.not_for_us, 1);
}
END_TEST

START_TEST(configure_node_id_within_and_outside_kind)
{
    ck_assert_ptr_null(lss(CO_LSS_CONF_NODE_ID, 3, 0, 0, 0));     /* waiting: not answered */
    ck_assert_uint_eq(co_lss_pending_id(&node.lss), 2);
    to_config();
    const uint8_t bad[] = {0, 4, 7, 9, 10, 127, 0xFF};
    for (unsigned i = 0; i < sizeof bad; i++) {
        const co_frame_t *r = lss(CO_LSS_CONF_NODE_ID, bad[i], 0, 0, 0);
        ck_assert_ptr_nonnull(r);
        ck_assert_uint_eq(r->data[0], CO_LSS_CONF_NODE_ID);
        ck_assert_uint_eq(r->data[1], CO_LSS_ERR_RANGE);
        ck_assert_uint_eq(co_lss_pending_id(&node.lss), 2);
    }
    const co_frame_t *r = lss(CO_LSS_CONF_NODE_ID, 3, 0, 0, 0);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->data[1], CO_LSS_OK);
    ck_assert_uint_eq(r->data[2], 0);
    ck_assert_uint_eq(co_lss_pending_id(&node.lss), 3);
    /* Inquire gives the active ID, not the pending one. */
    ck_assert_uint_eq(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0)->data[1], 2);
}
END_TEST

START_TEST(pending_id_takes_effect_at_reset_communication_only)
{
    to_config();
    ck_assert_uint_eq(lss(CO_LSS_CONF_NODE_ID, 3, 0, 0, 0)->data[1], CO_LSS_OK);
    ck_assert_ptr_null(lss(CO_LSS_SWITCH_GLOBAL, 0, 0, 0, 0));
    nmt(&node, CO_NMT_CS_START, 2, 10);
    nmt(&node, CO_NMT_CS_PREOP, 2, 10);
    uint32_t v = 0;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1014, 0, &v, 20), 0);      /* still node 2 */
    ck_assert_uint_eq(v, 0x82);
    fake_clear(&bus);
    nmt(&node, CO_NMT_CS_RESET_COMM, 2, 30);
    ck_assert_uint_eq(node.od.node_id, 3);
    ck_assert_int_eq(fake_count(&bus, 0x703), 1);                       /* boot-up as 3 */
    ck_assert_int_eq(fake_count(&bus, 0x702), 0);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1014, 0, &v, 40), 0);      /* 0x583 answers */
    ck_assert_uint_eq(v, 0x83);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1018, 4, &v, 40), 0);
    ck_assert_uint_eq(v, 2);                   /* the serial number stays the board's */
    nmt(&node, CO_NMT_CS_STOP, 2, 50);         /* the old ID is no longer its own */
    ck_assert_int_eq(co_node_nmt(&node), CO_NMT_PRE_OPERATIONAL);
}
END_TEST

START_TEST(pending_id_takes_effect_at_reset_node)
{
    to_config();
    ck_assert_uint_eq(lss(CO_LSS_CONF_NODE_ID, 1, 0, 0, 0)->data[1], CO_LSS_OK);
    fake_clear(&bus);
    nmt(&node, CO_NMT_CS_RESET_NODE, 0, 30);
    ck_assert_uint_eq(node.od.node_id, 1);
    ck_assert_int_eq(fake_count(&bus, 0x701), 1);
    ck_assert_uint_eq(co_od_get_at(&node.od, 0x1018, 4), 2);
}
END_TEST

START_TEST(bit_timing_configure_and_activate)
{
    to_config();
    const uint8_t ok[] = {0, 2, 3, 4};          /* 1000, 500, 250, 125 kbit/s */
    const uint8_t no[] = {1, 5, 6, 7, 8, 9, 10, 200};
    for (unsigned i = 0; i < sizeof ok; i++) {
        const co_frame_t *r = lss(CO_LSS_CONF_BIT_TIMING, (uint32_t)ok[i] << 8, 0, 0, 0);
        ck_assert_uint_eq(r->data[0], CO_LSS_CONF_BIT_TIMING);
        ck_assert_uint_eq(r->data[1], CO_LSS_OK);
        ck_assert_uint_eq(node.lss.pending_bt, ok[i]);
    }
    for (unsigned i = 0; i < sizeof no; i++) {
        ck_assert_uint_eq(lss(CO_LSS_CONF_BIT_TIMING, (uint32_t)no[i] << 8, 0, 0, 0)->data[1],
                          CO_LSS_ERR_RANGE);
    }
    ck_assert_uint_eq(lss(CO_LSS_CONF_BIT_TIMING, 1u | (2u << 8), 0, 0, 0)->data[1],
                      CO_LSS_ERR_RANGE);        /* table selector 1: no such table */
    ck_assert_uint_eq(node.lss.pending_bt, 4);
    ck_assert_ptr_null(lss(CO_LSS_ACTIVATE_BIT_TIMING, 100, 0, 0, 0));   /* no answer */
    ck_assert_uint_eq(node.lss.active_bt, 4);
}
END_TEST

START_TEST(store_configuration_answers)
{
    to_config();
    ck_assert_uint_eq(lss(CO_LSS_STORE, 0, 0, 0, 0)->data[1], CO_LSS_ERR_RANGE);  /* no hook */
    co_app_t app = {.lss_store = store};
    node_up(&node, &bus, 2, CO_OD_KIND_BIG, &app);
    to_config();
    ck_assert_uint_eq(lss(CO_LSS_CONF_NODE_ID, 1, 0, 0, 0)->data[1], CO_LSS_OK);
    const co_frame_t *r = lss(CO_LSS_STORE, 0, 0, 0, 0);
    ck_assert_uint_eq(r->data[0], CO_LSS_STORE);
    ck_assert_uint_eq(r->data[1], CO_LSS_OK);
    ck_assert_int_eq(stores, 1);
    ck_assert_uint_eq(stored_id, 1);
    ck_assert_uint_eq(stored_bt, 0);
    store_rc = -1;
    ck_assert_uint_eq(lss(CO_LSS_STORE, 0, 0, 0, 0)->data[1], CO_LSS_ERR_MEDIA);
}
END_TEST

/* Identify remote slave: vendor, product, revision low/high, serial low/high. */
static const co_frame_t *identify(uint32_t rl, uint32_t rh, uint32_t sl, uint32_t sh)
{
    ck_assert_ptr_null(lss(CO_LSS_IDENT_VENDOR, ident(0), 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_IDENT_VENDOR + 1, ident(1), 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_IDENT_VENDOR + 2, rl, 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_IDENT_VENDOR + 3, rh, 0, 0, 0));
    ck_assert_ptr_null(lss(CO_LSS_IDENT_VENDOR + 4, sl, 0, 0, 0));
    return lss(CO_LSS_IDENT_SERIAL_HIGH, sh, 0, 0, 0);
}

START_TEST(identify_remote_slave_ranges)
{
    uint32_t rev = ident(2);
    const co_frame_t *r = identify(rev, rev, 1, 3);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->data[0], CO_LSS_IDENT_ANSWER);
    ck_assert_ptr_null(identify(rev, rev, 3, 9));      /* serial 2 below the range */
    ck_assert_ptr_null(identify(rev + 1u, rev + 5u, 0, 9));
    ck_assert_ptr_null(identify(0, rev, 0, 1));        /* serial 2 above the range */
    to_config();                                       /* in configuration too */
    ck_assert_ptr_nonnull(identify(0, 0xFFFFFFFFu, 0, 0xFFFFFFFFu));
}
END_TEST

/* A fast scan as CiA 305 drives it, bit by bit: the bits where no one answers
 * are 1. Returns whether the node was found; the address found in id[]. */
static bool fast_scan(uint32_t id[4])
{
    const co_frame_t *r = lss(CO_LSS_FAST_SCAN, 0, 0x80, 0, 0);
    if (r == NULL) {
        return false;
    }
    ck_assert_uint_eq(r->data[0], CO_LSS_IDENT_ANSWER);
    for (uint8_t sub = 0; sub < 4u; sub++) {
        id[sub] = 0;
        for (int bit = 31; bit >= 0; bit--) {
            if (lss(CO_LSS_FAST_SCAN, id[sub], (uint8_t)bit, sub, sub) == NULL) {
                id[sub] |= 1u << bit;
            }
        }
        uint8_t next = (uint8_t)((sub + 1u) & 3u);
        if (lss(CO_LSS_FAST_SCAN, id[sub], 0, sub, next) == NULL) {
            return false;
        }
    }
    return true;
}

START_TEST(fast_scan_bit_by_bit)
{
    uint32_t id[4];
    ck_assert(fast_scan(id));
    for (unsigned i = 0; i < 4u; i++) {
        ck_assert_uint_eq(id[i], ident(i));
    }
    ck_assert(node.lss.configuration);
    /* Found and in configuration: it no longer takes part. */
    ck_assert(!fast_scan(id));
    ck_assert_uint_eq(lss(CO_LSS_INQ_NODE_ID, 0, 0, 0, 0)->data[1], 2);
}
END_TEST

START_TEST(fast_scan_mismatch_and_bad_arguments)
{
    ck_assert_ptr_nonnull(lss(CO_LSS_FAST_SCAN, 0, 0x80, 0, 0));
    ck_assert_ptr_nonnull(lss(CO_LSS_FAST_SCAN, 0, 0, 0, 1));  /* vendor 0: all 32 bits match */
    ck_assert_uint_eq(node.lss.fs_pos, 1);
    ck_assert_ptr_null(lss(CO_LSS_FAST_SCAN, 0, 0, 1, 2));     /* product 1: bit 0 differs */
    ck_assert_uint_eq(node.lss.fs_pos, 1);
    ck_assert_ptr_nonnull(lss(CO_LSS_FAST_SCAN, 0, 1, 1, 1));  /* bits 1..31 match */
    ck_assert_ptr_null(lss(CO_LSS_FAST_SCAN, 0, 0, 0, 1));     /* past the vendor-ID now */
    ck_assert_uint_eq(node.lss.cnt.bad_arg, 0);
    ck_assert_ptr_null(lss(CO_LSS_FAST_SCAN, 0, 32, 1, 1));
    ck_assert_ptr_null(lss(CO_LSS_FAST_SCAN, 0, 0, 4, 0));
    ck_assert_ptr_null(lss(CO_LSS_FAST_SCAN, 0, 0, 1, 4));
    ck_assert_uint_eq(node.lss.cnt.bad_arg, 3);
    ck_assert(!node.lss.configuration);
}
END_TEST

/* ---- the drive's store hook: the HAL's storage ------------------------------------- */
static co_402_t drive;
static fake_hal_t fh;
static fw_can_frame_t last_tx;

static fw_err_t drive_tx(void *ctx, const fw_can_frame_t *f)
{
    (void)ctx;
    last_tx = *f;
    return FW_OK;
}

/* One LSS request to the drive; the answer's byte 1 or -1 when none. */
static int drive_lss(uint8_t b0, uint8_t b1)
{
    fw_can_frame_t f = {.id = RX, .len = 8, .data = {b0, b1}};
    memset(&last_tx, 0, sizeof last_tx);
    co_402_rx(&drive, &f, 1000);
    return last_tx.id == TX ? last_tx.data[1] : -1;
}

static void drive_up(bool storage)
{
    fake_hal_init(&fh, 0);
    fw_hal_t hal = fake_hal_table(&fh, storage);
    ck_assert_int_eq(co_402_init_tx(&drive, 5, &hal, drive_tx, NULL, 0), CO_OK);
    ck_assert_int_eq(drive_lss(CO_LSS_SWITCH_GLOBAL, 1), -1);
}

START_TEST(drive_stores_in_the_hal_storage)
{
    drive_up(true);
    ck_assert_int_eq(drive_lss(CO_LSS_CONF_NODE_ID, 6), CO_LSS_OK);
    ck_assert_int_eq(drive_lss(CO_LSS_STORE, 0), CO_LSS_OK);
    fw_hal_t hal = fake_hal_table(&fh, true);
    uint8_t id = 0, bt = 0xFF;
    ck_assert(co_402_lss_stored(&hal, &id, &bt));
    ck_assert_uint_eq(id, 6);
    ck_assert_uint_eq(bt, 0);
    ck_assert_uint_eq(fh.nvm[0], 0);                    /* the calibration record untouched */
    fh.nvm[CO_402_LSS_NVM_OFFSET + 4u] ^= 1u;           /* a changed byte: no record */
    ck_assert(!co_402_lss_stored(&hal, &id, &bt));
    fh.nvm_rc = FW_ERR_HAL;
    ck_assert_int_eq(drive_lss(CO_LSS_STORE, 0), CO_LSS_ERR_MEDIA);
}
END_TEST

START_TEST(drive_without_storage_cannot_store)
{
    drive_up(false);
    ck_assert_int_eq(drive_lss(CO_LSS_STORE, 0), CO_LSS_ERR_RANGE);
    fw_hal_t hal = fake_hal_table(&fh, false);
    uint8_t id = 0, bt = 0;
    ck_assert(!co_402_lss_stored(&hal, &id, &bt));
}
END_TEST

static Suite *co_lss_suite(void)
{
    Suite *s = suite_create("co_lss");
    TCase *t = tcase_create("lss");
    tcase_add_checked_fixture(t, setup, NULL);
    tcase_add_test(t, switch_global_and_inquire);
    tcase_add_test(t, lss_served_in_every_nmt_state);
    tcase_add_test(t, bad_frames_counted_never_answered);
    tcase_add_test(t, switch_selective_matching_and_not);
    tcase_add_test(t, configure_node_id_within_and_outside_kind);
    tcase_add_test(t, pending_id_takes_effect_at_reset_communication_only);
    tcase_add_test(t, pending_id_takes_effect_at_reset_node);
    tcase_add_test(t, bit_timing_configure_and_activate);
    tcase_add_test(t, store_configuration_answers);
    tcase_add_test(t, identify_remote_slave_ranges);
    tcase_add_test(t, fast_scan_bit_by_bit);
    tcase_add_test(t, fast_scan_mismatch_and_bad_arguments);
    tcase_add_test(t, drive_stores_in_the_hal_storage);
    tcase_add_test(t, drive_without_storage_cannot_store);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_lss_suite)
