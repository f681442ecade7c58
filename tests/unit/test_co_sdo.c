/* test_co_sdo.c -- SDO server: expedited and segmented transfers, every abort
 * code, and the robustness cases (wrong length, broken-off transfer, request
 * while another is in flight). */
#include <check.h>

#include "co_fake.h"
#include "unit.h"

static co_node_t node;
static fake_bus_t bus;

static void setup(void) { node_up(&node, &bus, 1, CO_OD_KIND_BIG, NULL); }

static const co_frame_t *req(uint8_t b0, uint16_t idx, uint8_t sub, const uint8_t d[4], uint32_t now)
{
    co_frame_t f = frame8(0x601, b0, (uint8_t)idx, (uint8_t)(idx >> 8), sub, d ? d[0] : 0,
                          d ? d[1] : 0, d ? d[2] : 0, d ? d[3] : 0);
    fake_clear(&bus);
    co_node_rx(&node, &f, now);
    return fake_last(&bus, 0x581);
}

static const co_frame_t *seg(uint8_t b0, const uint8_t d[7], uint32_t now)
{
    co_frame_t f = {.id = 0x601, .len = 8, .data = {b0}};
    if (d != NULL) {
        memcpy(&f.data[1], d, 7);
    }
    fake_clear(&bus);
    co_node_rx(&node, &f, now);
    return fake_last(&bus, 0x581);
}

static uint32_t abort_of(const co_frame_t *r)
{
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->data[0], 0x80);
    return co_od_decode(&r->data[4], 4);
}

START_TEST(expedited_upload_and_download)
{
    uint32_t v = 0;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1000, 0, &v, 1), 0);
    ck_assert_uint_eq(v, 0x00020192u);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1001, 0, &v, 1), 0);
    ck_assert_uint_eq(v, 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6073, 0, 700, 2, 2), 0);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x6073, 0, &v, 3), 0);
    ck_assert_uint_eq(v, 700);
    /* Expedited without the size: the object's size is used. */
    const co_frame_t *r = req(0x22, 0x6073, 0, (const uint8_t[4]){0x2C, 0x01, 0, 0}, 4);
    ck_assert_uint_eq(r->data[0], 0x60);
    ck_assert_uint_eq(node.od.ram.max_current_permille, 300);
}
END_TEST

START_TEST(segmented_upload_of_a_string)
{
    const co_frame_t *r = req(0x40, 0x1008, 0, NULL, 1);
    ck_assert_uint_eq(r->data[0], 0x41);
    uint32_t size = co_od_decode(&r->data[4], 4);
    char got[80] = {0};
    unsigned pos = 0;
    uint8_t t = 0;
    for (int i = 0; i < 20; i++) {
        r = seg((uint8_t)(0x60u | ((unsigned)t << 4)), NULL, 2);
        ck_assert_ptr_nonnull(r);
        ck_assert_uint_eq(r->data[0] & 0xE0u, 0x00u);
        ck_assert_uint_eq((r->data[0] >> 4) & 1u, t);
        unsigned n = 7u - ((r->data[0] >> 1) & 7u);
        memcpy(&got[pos], &r->data[1], n);
        pos += n;
        t ^= 1u;
        if (r->data[0] & 1u) {
            break;
        }
    }
    ck_assert_uint_eq(pos, size);
    ck_assert_str_eq(got, "JACO2 big actuator (75 mm, joints 1-3)");
    ck_assert_int_eq(node.sdo.state, CO_SDO_IDLE);
}
END_TEST

START_TEST(segmented_download)
{
    const co_frame_t *r = req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 1);
    ck_assert_uint_eq(r->data[0], 0x60);
    /* 4 bytes in one last segment: n = 3 unused bytes, c = 1, t = 0. */
    r = seg((uint8_t)(0x00u | (3u << 1) | 1u), (const uint8_t[7]){0x10, 0x27, 0, 0}, 2);
    ck_assert_uint_eq(r->data[0], 0x20);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 10000);
    ck_assert_int_eq(node.sdo.state, CO_SDO_IDLE);
}
END_TEST

START_TEST(segmented_download_in_two_segments_checks_length)
{
    /* Announce 4 bytes, send 2 + 3: too many for a 4-byte object. */
    req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 1);
    const co_frame_t *r = seg((uint8_t)(0x00u | (5u << 1)), (const uint8_t[7]){1, 2}, 2);
    ck_assert_uint_eq(r->data[0], 0x20);
    r = seg((uint8_t)(0x10u | (4u << 1) | 1u), (const uint8_t[7]){3, 4, 5}, 3);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_LEN_HIGH);
    /* Size not announced, 2 bytes into a 4-byte object. */
    req(0x20, 0x607A, 0, NULL, 4);
    r = seg((uint8_t)(0x00u | (5u << 1) | 1u), (const uint8_t[7]){1, 2}, 5);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_LEN_LOW);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 0);
}
END_TEST

START_TEST(segmented_download_announced_size_mismatch)
{
    /* 0x1017 is 2 bytes: announcing 4 is refused at once. */
    const co_frame_t *r = req(0x21, 0x1017, 0, (const uint8_t[4]){4, 0, 0, 0}, 1);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_LEN_HIGH);
    /* Without announced size, the bytes sent decide: a mismatch of type length. */
    req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 2);
    seg((uint8_t)(0x00u | (5u << 1)), (const uint8_t[7]){1, 2}, 3);
    r = seg((uint8_t)(0x10u | (6u << 1) | 1u), (const uint8_t[7]){3}, 4);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_TYPE_LEN);
}
END_TEST

START_TEST(abort_codes)
{
    uint32_t v;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1234, 0, &v, 1), CO_SDO_AB_NO_OBJECT);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1018, 7, &v, 1), CO_SDO_AB_NO_SUB);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1000, 0, 1, 4, 1), CO_SDO_AB_READ_ONLY);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6041, 0, 1, 2, 1), CO_SDO_AB_READ_ONLY);
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x2030, 0, &v, 1), CO_SDO_AB_WRITE_ONLY);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6073, 0, 1, 4, 1), CO_SDO_AB_LEN_HIGH);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x607A, 0, 1, 2, 1), CO_SDO_AB_LEN_LOW);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6073, 0, 1001, 2, 1), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x6007, 0, 0xFFFF, 2, 1), CO_SDO_AB_VALUE_LOW);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1003, 0, 2, 1, 1), CO_SDO_AB_VALUE_RANGE);
    /* Block download / upload and command 7: invalid command. */
    const co_frame_t *r = req(0xC0, 0x1000, 0, NULL, 1);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    r = req(0xA0, 0x1000, 0, NULL, 1);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    r = req(0xE0, 0x1000, 0, NULL, 1);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    /* A segment with no transfer open. */
    r = seg(0x60, NULL, 1);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    ck_assert_uint_eq(node.od.ram.max_current_permille, 1000);
}
END_TEST

START_TEST(toggle_bit_error)
{
    req(0x40, 0x1008, 0, NULL, 1);
    seg(0x60, NULL, 2);                       /* t = 0: fine */
    const co_frame_t *r = seg(0x60, NULL, 3);  /* t = 0 again */
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_TOGGLE);
    ck_assert_uint_eq(r->data[1] | (r->data[2] << 8), 0x1008);
    ck_assert_int_eq(node.sdo.state, CO_SDO_IDLE);
    req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 4);
    r = seg((uint8_t)(0x10u | (3u << 1) | 1u), (const uint8_t[7]){1, 2, 3, 4}, 5);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_TOGGLE);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 0);
}
END_TEST

START_TEST(broken_off_transfer_times_out)
{
    req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 1000);
    fake_clear(&bus);
    co_node_process(&node, 1000 + CO_CFG_SDO_TIMEOUT_US);
    ck_assert_int_eq(fake_count(&bus, 0x581), 0);
    co_node_process(&node, 1000 + CO_CFG_SDO_TIMEOUT_US + 1000);
    const co_frame_t *r = fake_last(&bus, 0x581);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_TIMEOUT);
    ck_assert_uint_eq(node.sdo.cnt.timeouts, 1);
    ck_assert_int_eq(node.sdo.state, CO_SDO_IDLE);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 0);
    /* The server works again. */
    uint32_t v;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1000, 0, &v, 3000000), 0);
}
END_TEST

START_TEST(request_while_another_is_in_flight)
{
    req(0x40, 0x1008, 0, NULL, 1);
    const co_frame_t *r = req(0x40, 0x1000, 0, NULL, 2);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    ck_assert_uint_eq(r->data[1] | (r->data[2] << 8), 0x1008);   /* the open one is aborted */
    ck_assert_uint_eq(node.sdo.cnt.interrupted, 1);
    uint32_t v;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1000, 0, &v, 3), 0);
    /* And during a download. */
    req(0x21, 0x607A, 0, (const uint8_t[4]){4, 0, 0, 0}, 4);
    r = req(0x23, 0x607A, 0, (const uint8_t[4]){1, 0, 0, 0}, 5);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_COMMAND);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 0);
}
END_TEST

START_TEST(client_abort_closes_the_transfer)
{
    req(0x40, 0x1008, 0, NULL, 1);
    const co_frame_t *r = req(0x80, 0x1008, 0, NULL, 2);
    ck_assert_ptr_null(r);   /* not answered */
    ck_assert_int_eq(node.sdo.state, CO_SDO_IDLE);
}
END_TEST

START_TEST(wrong_length_frames_are_counted_not_answered)
{
    for (uint8_t len = 0; len < 8; len++) {
        co_frame_t f = frame8(0x601, 0x40, 0x00, 0x10, 0, 0, 0, 0, 0);
        f.len = len;
        fake_clear(&bus);
        co_node_rx(&node, &f, 1);
        ck_assert_int_eq(fake_count(&bus, 0x581), 0);
    }
    ck_assert_uint_eq(node.sdo.cnt.bad_len, 8);
    co_frame_t f = frame8(0x601, 0x40, 0x00, 0x10, 0, 0, 0, 0, 0);
    f.len = 9;   /* not a classic frame */
    co_node_rx(&node, &f, 1);
    ck_assert_uint_ge(node.cnt.rx_ignored, 1);
}
END_TEST

START_TEST(unknown_cob_ids_are_counted)
{
    uint32_t before = node.cnt.rx_ignored;
    co_frame_t f = frame8(0x602, 0x40, 0x00, 0x10, 0, 0, 0, 0, 0);   /* another node's SDO */
    co_node_rx(&node, &f, 1);
    f.id = 0x123;
    co_node_rx(&node, &f, 1);
    f.id = 0x201;   /* RPDO1 in pre-operational */
    co_node_rx(&node, &f, 1);
    ck_assert_uint_eq(node.cnt.rx_ignored, before + 3);
    ck_assert_uint_eq(node.od.ram.controlword, 0);
}
END_TEST

START_TEST(every_readable_entry_answers)
{
    for (size_t i = 0; i < co_od_count(); i++) {
        const co_od_entry_t *e = co_od_at(i);
        if (e->size > 4 || !(e->attr & CO_OD_ATTR_R)) {
            continue;
        }
        uint32_t v = 0;
        ck_assert_uint_eq(sdo_ul(&node, &bus, e->index, e->sub, &v, 1), 0);
        ck_assert_uint_eq(v, co_od_factory(e, CO_OD_KIND_BIG, 1));
    }
}
END_TEST

/* The server as an object alone: only an OD, the object access over it and a
 * way out; no co_node_t. What a write to a communication object changes is
 * told through the access's comm_written. */
static const co_od_entry_t *alone_written;
static void alone_comm_written(void *ctx, const co_od_entry_t *e)
{
    (void)ctx;
    alone_written = e;
}

START_TEST(server_alone_on_an_object_access)
{
    static fake_services_t sv;
    static co_sdo_t sdo;
    services_up(&sv, &bus, 5, CO_OD_KIND_SMALL, alone_comm_written);
    co_sdo_init(&sdo, &sv.acc, &sv.tx, 5);
    alone_written = NULL;
    /* download 0x1017 = 250 ms (expedited, 2 bytes) */
    co_frame_t f = frame8(0x605, 0x2B, 0x17, 0x10, 0, 250, 0, 0, 0);
    fake_clear(&bus);
    co_sdo_rx(&sdo, &f, 10);
    const co_frame_t *r = fake_last(&bus, 0x585);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(r->data[0], 0x60);
    ck_assert_uint_eq(sv.od.ram.producer_hb_ms, 250);
    ck_assert_ptr_nonnull(alone_written);
    ck_assert_uint_eq(alone_written->index, 0x1017);
    /* a refused one: nothing stored, nothing told, the abort counted */
    alone_written = NULL;
    f = frame8(0x605, 0x2F, 0x05, 0x10, 0, 0x02, 0x06, 0, 0);   /* 0x1005 = 0x602 */
    fake_clear(&bus);
    co_sdo_rx(&sdo, &f, 20);
    r = fake_last(&bus, 0x585);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(abort_of(r), CO_SDO_AB_LEN_LOW);
    f = frame8(0x605, 0x23, 0x05, 0x10, 0, 0x02, 0x06, 0, 0);
    fake_clear(&bus);
    co_sdo_rx(&sdo, &f, 30);
    ck_assert_uint_eq(abort_of(fake_last(&bus, 0x585)), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sv.od.ram.cob_id_sync, 0x80u);
    ck_assert_ptr_null(alone_written);
    ck_assert_uint_eq(sdo.cnt.aborts, 2);
    /* a segmented upload left open times out in co_sdo_process */
    f = frame8(0x605, 0x40, 0x08, 0x10, 0, 0, 0, 0, 0);
    fake_clear(&bus);
    co_sdo_rx(&sdo, &f, 40);
    ck_assert_uint_eq(fake_last(&bus, 0x585)->data[0], 0x41);
    co_sdo_process(&sdo, 40 + CO_CFG_SDO_TIMEOUT_US);
    ck_assert_int_eq(sdo.state, CO_SDO_UPLOAD);
    co_sdo_process(&sdo, 41 + CO_CFG_SDO_TIMEOUT_US);
    ck_assert_int_eq(sdo.state, CO_SDO_IDLE);
    ck_assert_uint_eq(sdo.cnt.timeouts, 1);
    ck_assert_uint_eq(abort_of(fake_last(&bus, 0x585)), CO_SDO_AB_TIMEOUT);
    ck_assert_uint_eq(sv.failed, 0);
}
END_TEST

static Suite *co_sdo_suite(void)
{
    Suite *s = suite_create("co_sdo");
    TCase *t = tcase_create("sdo");
    tcase_add_checked_fixture(t, setup, NULL);
    tcase_add_test(t, expedited_upload_and_download);
    tcase_add_test(t, segmented_upload_of_a_string);
    tcase_add_test(t, segmented_download);
    tcase_add_test(t, segmented_download_in_two_segments_checks_length);
    tcase_add_test(t, segmented_download_announced_size_mismatch);
    tcase_add_test(t, abort_codes);
    tcase_add_test(t, toggle_bit_error);
    tcase_add_test(t, broken_off_transfer_times_out);
    tcase_add_test(t, request_while_another_is_in_flight);
    tcase_add_test(t, client_abort_closes_the_transfer);
    tcase_add_test(t, wrong_length_frames_are_counted_not_answered);
    tcase_add_test(t, unknown_cob_ids_are_counted);
    tcase_add_test(t, every_readable_entry_answers);
    tcase_add_test(t, server_alone_on_an_object_access);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_sdo_suite)
