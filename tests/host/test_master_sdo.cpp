/* test_master_sdo.cpp -- the master's SDO client against a scripted node:
 * expedited and segmented, upload and download, aborts, timeouts, toggle
 * errors, malformed answers. */
#include "rig.h"
#include "unit.h"

#include "canopen/protocol.h"
#include "canopen/sdo_client.h"

#include <cstring>
#include <string>

using namespace jaco2::canopen;
using fake::Rig;

namespace {

/* The last frame the master sent on 0x600 + node. */
bool last_request(Rig &r, uint8_t node, can_frame &out)
{
    for (size_t i = r.bus.sent_count(); i-- > 0;) {
        if ((r.bus.sent(i).can_id & CAN_SFF_MASK) == 0x600u + node) {
            out = r.bus.sent(i);
            return true;
        }
    }
    return false;
}

}  // namespace

START_TEST(expedited_upload_reads_device_type)
{
    Rig r({3});
    uint32_t v = 0;
    SdoResult res = r.m().sdo().read_u32(3, 0x1000, 0, v);
    ck_assert(res.ok());
    ck_assert_uint_eq(v, 0x00020192);
    can_frame q{};
    ck_assert(last_request(r, 3, q));
    ck_assert_uint_eq(q.data[0], 0x40);
    ck_assert_uint_eq(q.data[1], 0x00);
    ck_assert_uint_eq(q.data[2], 0x10);
    ck_assert_uint_eq(q.data[3], 0x00);
    ck_assert_uint_eq(q.can_dlc, 8);
}
END_TEST

START_TEST(expedited_download_sizes_and_value)
{
    Rig r({5});
    SdoResult res = r.m().sdo().write_u16(5, 0x1017, 0, 250);
    ck_assert(res.ok());
    ck_assert_uint_eq(r.node(5).get(0x1017, 0), 250);
    can_frame q{};
    ck_assert(last_request(r, 5, q));
    ck_assert_uint_eq(q.data[0], 0x2B);   /* expedited, size indicated, 2 bytes */
    ck_assert_uint_eq(q.data[4], 250);
    res = r.m().sdo().write_u32(5, 0x1016, 1, 0x007F0123);
    ck_assert(res.ok());
    ck_assert(last_request(r, 5, q));
    ck_assert_uint_eq(q.data[0], 0x23);
    ck_assert_uint_eq(r.node(5).get(0x1016, 1), 0x007F0123);
    res = r.m().sdo().write_u8(5, 0x2030, 0, 1);
    ck_assert(res.ok());
    ck_assert(last_request(r, 5, q));
    ck_assert_uint_eq(q.data[0], 0x2F);
}
END_TEST

START_TEST(segmented_upload_of_a_string)
{
    Rig r({7});
    char buf[64] = {};
    size_t len = 0;
    SdoResult res = r.m().sdo().upload(7, 0x1008, 0, reinterpret_cast<uint8_t *>(buf),
                                       sizeof buf - 1, len);
    ck_assert(res.ok());
    ck_assert_uint_eq(len, std::strlen("JACO2 finger actuator (fingers 1-3)"));
    ck_assert_str_eq(buf, "JACO2 finger actuator (fingers 1-3)");
    /* toggle alternates: segment requests 0x60, 0x70, 0x60, ... */
    unsigned seen = 0;
    uint8_t expect = 0x60;
    for (size_t i = 0; i < r.bus.sent_count(); i++) {
        const can_frame &f = r.bus.sent(i);
        if ((f.can_id & CAN_SFF_MASK) != 0x607 || (f.data[0] >> 5) != 3) continue;
        ck_assert_uint_eq(f.data[0], expect);
        expect ^= 0x10;
        seen++;
    }
    ck_assert_uint_eq(seen, (len + 6) / 7);
}
END_TEST

START_TEST(segmented_upload_without_size)
{
    Rig r({7});
    r.node(7).announce_size = false;
    char buf[64] = {};
    size_t len = 0;
    SdoResult res = r.m().sdo().upload(7, 0x1008, 0, reinterpret_cast<uint8_t *>(buf),
                                       sizeof buf - 1, len);
    ck_assert(res.ok());
    ck_assert_str_eq(buf, "JACO2 finger actuator (fingers 1-3)");
}
END_TEST

START_TEST(segmented_download_of_twenty_bytes)
{
    Rig r({2});
    const std::string text = "twenty bytes, exact!";
    ck_assert_uint_eq(text.size(), 20);
    SdoResult res = r.m().sdo().download(2, 0x2100, 0,
                                         reinterpret_cast<const uint8_t *>(text.data()),
                                         text.size());
    ck_assert(res.ok());
    ck_assert_str_eq(r.node(2).obj(0x2100, 0)->str.c_str(), text.c_str());
    /* initiate with size, then 3 segments: toggles 0,1,0; last with c and n=1 */
    std::vector<can_frame> q;
    for (size_t i = 0; i < r.bus.sent_count(); i++)
        if ((r.bus.sent(i).can_id & CAN_SFF_MASK) == 0x602) q.push_back(r.bus.sent(i));
    ck_assert_uint_eq(q.size(), 4);
    ck_assert_uint_eq(q[0].data[0], 0x21);
    ck_assert_uint_eq(get_le(&q[0].data[4], 4), 20);
    ck_assert_uint_eq(q[1].data[0], 0x00);
    ck_assert_uint_eq(q[2].data[0], 0x10);
    ck_assert_uint_eq(q[3].data[0], 0x03);   /* toggle 0, n = 1, c */
}
END_TEST

START_TEST(abort_from_the_node_is_decoded)
{
    Rig r({1});
    uint32_t v = 0;
    SdoResult res = r.m().sdo().read_u32(1, 0x1234, 0, v);
    ck_assert(res.error == SdoError::aborted);
    ck_assert_uint_eq(res.abort_code, 0x06020000);
    char text[256];
    sdo_result_text(res, 1, 0x1234, 0, true, text, sizeof text);
    ck_assert_str_eq(text, "node 1 0x1234:00 upload: aborted by the node: 0x06020000 Object "
                           "does not exist in the object dictionary");
    res = r.m().sdo().read_u32(1, 0x1018, 9, v);
    ck_assert_uint_eq(res.abort_code, 0x06090011);
    res = r.m().sdo().write_u32(1, 0x1000, 0, 5);
    ck_assert(res.error == SdoError::aborted);
    ck_assert_uint_eq(res.abort_code, 0x06010002);
    ck_assert_str_eq(sdo_abort_text(res.abort_code), "Attempt to write a read only object");
    res = r.m().sdo().write_u32(1, 0x1017, 0, 5);   /* 4 bytes into UNSIGNED16 */
    ck_assert_uint_eq(res.abort_code, 0x06070010);
    /* the client did not answer an abort with an abort */
    ck_assert_uint_eq(r.node(1).aborts_received, 0);
}
END_TEST

START_TEST(abort_texts_cover_the_standard)
{
    ck_assert_str_eq(sdo_abort_text(0x05030000), "Toggle bit not alternated");
    ck_assert_str_eq(sdo_abort_text(0x05040000), "SDO protocol timed out");
    ck_assert_str_eq(sdo_abort_text(0x06090031), "Value of parameter written too high (download only)");
    ck_assert_str_eq(sdo_abort_text(0x06090036), "Maximum value is less than minimum value");
    ck_assert_str_eq(sdo_abort_text(0x08000022),
                     "Data cannot be transferred or stored to the application because of the "
                     "present device state");
    ck_assert_str_eq(sdo_abort_text(0x12345678), "Unknown abort code");
}
END_TEST

START_TEST(timeout_sends_abort_and_takes_the_timeout)
{
    Rig r({4});
    r.node(4).mute_sdo = true;
    r.m().sdo().set_timeout_us(150000);
    const int64_t t0 = r.bus.now_us();
    uint32_t v = 0;
    SdoResult res = r.m().sdo().read_u32(4, 0x1000, 0, v);
    const int64_t dt = r.bus.now_us() - t0;
    ck_assert(res.error == SdoError::timeout);
    ck_assert_uint_eq(res.abort_code, 0x05040000);
    ck_assert_int_ge(dt, 150000);
    ck_assert_int_lt(dt, 160000);
    can_frame q{};
    ck_assert(last_request(r, 4, q));
    ck_assert_uint_eq(q.data[0], 0x80);
    ck_assert_uint_eq(get_le(&q.data[4], 4), 0x05040000);
    ck_assert_uint_eq(get_le(&q.data[1], 2), 0x1000);
}
END_TEST

START_TEST(timeout_in_the_middle_of_a_segmented_upload)
{
    Rig r({7});
    fake::FakeNode &n = r.node(7);
    char buf[64] = {};
    size_t len = 0;
    /* answer the initiate, then go silent */
    struct Muter : jaco2::canopen::FakePeer {
        fake::FakeNode *n;
        int seen = 0;
        void on_frame(FakeBus &, const can_frame &f) override
        {
            if ((f.can_id & CAN_SFF_MASK) == 0x607 && ++seen == 2) n->mute_sdo = true;
        }
        void on_time(FakeBus &, int64_t) override {}
        int64_t next_wake_us() const override { return INT64_MAX; }
    } muter;
    muter.n = &n;
    /* the muter must see a frame before the node does: attach order is fixed,
     * so mute after the first answer instead */
    r.bus.attach(muter);
    SdoResult res = r.m().sdo().upload(7, 0x1008, 0, reinterpret_cast<uint8_t *>(buf), 63, len);
    ck_assert(res.error == SdoError::timeout);
    ck_assert_uint_eq(res.abort_code, 0x05040000);
}
END_TEST

START_TEST(wrong_toggle_in_upload_is_aborted)
{
    Rig r({7});
    r.node(7).bad_toggle = true;
    uint8_t buf[64];
    size_t len = 0;
    SdoResult res = r.m().sdo().upload(7, 0x1008, 0, buf, sizeof buf, len);
    ck_assert(res.error == SdoError::toggle);
    ck_assert_uint_eq(r.node(7).aborts_received, 1);
    ck_assert_uint_eq(r.node(7).last_abort_code, 0x05030000);
}
END_TEST

START_TEST(wrong_toggle_in_download_is_aborted)
{
    Rig r({7});
    r.node(7).bad_toggle = true;
    const uint8_t data[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    SdoResult res = r.m().sdo().download(7, 0x2100, 0, data, sizeof data);
    ck_assert(res.error == SdoError::toggle);
    ck_assert_uint_eq(r.node(7).last_abort_code, 0x05030000);
}
END_TEST

START_TEST(malformed_answer_is_aborted)
{
    Rig r({6});
    r.node(6).malformed = true;   /* answers for index + 1 */
    uint32_t v = 0;
    SdoResult res = r.m().sdo().read_u32(6, 0x1000, 0, v);
    ck_assert(res.error == SdoError::malformed);
    ck_assert_uint_eq(r.node(6).last_abort_code, 0x05040001);
    res = r.m().sdo().write_u16(6, 0x1017, 0, 10);
    ck_assert(res.error == SdoError::malformed);
    r.node(6).malformed = false;
    r.node(6).short_answer = true;   /* dlc 4 */
    res = r.m().sdo().read_u32(6, 0x1000, 0, v);
    ck_assert(res.error == SdoError::malformed);
    /* an answer with a server command specifier that makes no sense here */
    r.node(6).short_answer = false;
    can_frame bogus{};
    bogus.can_id = 0x586;
    bogus.can_dlc = 8;
    bogus.data[0] = 0xE0;   /* scs 7 */
    r.node(6).mute_sdo = true;
    r.bus.inject(bogus);
    res = r.m().sdo().read_u32(6, 0x1000, 0, v);
    ck_assert(res.error == SdoError::malformed);
}
END_TEST

START_TEST(value_larger_than_buffer)
{
    Rig r({7});
    uint8_t buf[8];
    size_t len = 0;
    SdoResult res = r.m().sdo().upload(7, 0x1008, 0, buf, sizeof buf, len);
    ck_assert(res.error == SdoError::overflow);
    ck_assert_uint_eq(r.node(7).last_abort_code, 0x05040005);
    /* a typed read of the wrong size */
    uint16_t v = 0;
    res = r.m().sdo().read_u16(7, 0x1000, 0, v);
    ck_assert(res.error == SdoError::size_mismatch);
}
END_TEST

START_TEST(bad_arguments_and_bus_failure)
{
    Rig r({1});
    uint32_t v = 0;
    ck_assert(r.m().sdo().read_u32(0, 0x1000, 0, v).error == SdoError::bad_argument);
    ck_assert(r.m().sdo().read_u32(128, 0x1000, 0, v).error == SdoError::bad_argument);
    ck_assert(r.m().sdo().download(1, 0x1017, 0, nullptr, 0).error == SdoError::bad_argument);
    r.bus.fail_sends(BusStatus::full);
    ck_assert(r.m().sdo().read_u32(1, 0x1000, 0, v).error == SdoError::bus);
}
END_TEST

START_TEST(other_traffic_is_dispatched_while_waiting)
{
    Rig r({1, 2});
    r.node(2).mute_sdo = true;
    r.m().sdo().set_timeout_us(300000);
    uint32_t v = 0;
    (void)r.m().sdo().read_u32(2, 0x1000, 0, v);
    /* boot-ups and heartbeats of both nodes went through meanwhile */
    ck_assert(r.m().find(1)->present);
    ck_assert(r.m().find(1)->last_heartbeat_us > 0);
    ck_assert_uint_ge(r.count_sent(0x77F), 3);   /* our heartbeat kept going */
}
END_TEST

static Suite *master_sdo_suite(void)
{
    Suite *s = suite_create("master_sdo");
    TCase *tc = tcase_create("sdo");
    tcase_add_test(tc, expedited_upload_reads_device_type);
    tcase_add_test(tc, expedited_download_sizes_and_value);
    tcase_add_test(tc, segmented_upload_of_a_string);
    tcase_add_test(tc, segmented_upload_without_size);
    tcase_add_test(tc, segmented_download_of_twenty_bytes);
    tcase_add_test(tc, abort_from_the_node_is_decoded);
    tcase_add_test(tc, abort_texts_cover_the_standard);
    tcase_add_test(tc, timeout_sends_abort_and_takes_the_timeout);
    tcase_add_test(tc, timeout_in_the_middle_of_a_segmented_upload);
    tcase_add_test(tc, wrong_toggle_in_upload_is_aborted);
    tcase_add_test(tc, wrong_toggle_in_download_is_aborted);
    tcase_add_test(tc, malformed_answer_is_aborted);
    tcase_add_test(tc, value_larger_than_buffer);
    tcase_add_test(tc, bad_arguments_and_bus_failure);
    tcase_add_test(tc, other_traffic_is_dispatched_while_waiting);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_sdo_suite)
