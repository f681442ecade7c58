/*
 * test_lcmtypes.cpp -- Check suite of the generated C and C++ code of the
 * jaco2 LCM types: what one encodes the other decodes, and both refuse a
 * truncated buffer or another type's message. (Python: test_lcmtypes.py.)
 */
#include "jaco2/arm_status_t.hpp"
#include "jaco2/command_t.hpp"
#include "jaco2/event_t.hpp"

#include "jaco2_arm_status_t.h"
#include "jaco2_command_t.h"
#include "jaco2_event_t.h"

#include "unit.h"

#include <cstring>
#include <string>
#include <vector>

START_TEST(status_cxx_to_c)
{
    jaco2::arm_status_t x{};
    x.utime = 123456789;
    for (int i = 0; i < 6; ++i) {
        x.joint_position_deg[i] = 180.0 - i;
        x.joint_accel_m_s2[i][2] = 9.80665;
        x.joint_drive_state[i] = jaco2::arm_status_t::DRIVE_STATE_OPERATION_ENABLED;
    }
    x.ee_quaternion_xyzw[3] = 1.0;
    x.bus_load_percent = 12.5;
    std::vector<unsigned char> buf(static_cast<std::size_t>(x.getEncodedSize()));
    ck_assert_int_eq(x.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));

    jaco2_arm_status_t c;
    ck_assert_int_eq(jaco2_arm_status_t_decode(buf.data(), 0, static_cast<int>(buf.size()), &c),
                     static_cast<int>(buf.size()));
    ck_assert(c.utime == 123456789);
    ck_assert_double_eq_tol(c.joint_position_deg[5], 175.0, 1e-15);
    ck_assert_double_eq_tol(c.joint_accel_m_s2[3][2], 9.80665, 1e-15);
    ck_assert_int_eq(c.joint_drive_state[0], JACO2_ARM_STATUS_T_DRIVE_STATE_OPERATION_ENABLED);
    ck_assert_double_eq_tol(c.bus_load_percent, 12.5, 1e-15);
    jaco2_arm_status_t_decode_cleanup(&c);

    /* Truncated, and another type's bytes: refused. (LCM's C decoder has
     * allocated the string host_bus before it runs out of bytes: freed here.) */
    std::memset(&c, 0, sizeof c);
    ck_assert_int_lt(jaco2_arm_status_t_decode(buf.data(), 0, static_cast<int>(buf.size()) - 1, &c), 0);
    jaco2_arm_status_t_decode_cleanup(&c);
    jaco2::command_t cmd{};
    std::vector<unsigned char> other(static_cast<std::size_t>(cmd.getEncodedSize()));
    cmd.encode(other.data(), 0, static_cast<int>(other.size()));
    jaco2::arm_status_t y{};
    ck_assert_int_lt(y.decode(other.data(), 0, static_cast<int>(other.size())), 0);
}
END_TEST

START_TEST(event_c_to_cxx)
{
    jaco2_event_t c;
    std::memset(&c, 0, sizeof c);
    c.utime = 42;
    c.kind = JACO2_EVENT_T_KIND_NODE_LOST;
    c.node_id = 4;
    c.emcy_error_code = 0x8130;
    char text[] = "node 4 (joint 4) lost: no heartbeat for 300 ms";
    c.text = text;
    std::vector<unsigned char> buf(static_cast<std::size_t>(jaco2_event_t_encoded_size(&c)));
    ck_assert_int_eq(jaco2_event_t_encode(buf.data(), 0, static_cast<int>(buf.size()), &c),
                     static_cast<int>(buf.size()));
    jaco2::event_t x{};
    ck_assert_int_eq(x.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
    ck_assert_int_eq(x.kind, jaco2::event_t::KIND_NODE_LOST);
    ck_assert_int_eq(x.node_id, 4);
    ck_assert_int_eq(x.emcy_error_code, 0x8130);
    ck_assert_msg(x.text == text, "text: %s", x.text.c_str());
}
END_TEST

START_TEST(command_round_trip)
{
    jaco2::command_t x{};
    x.seq = 99;
    x.kind = jaco2::command_t::KIND_ZERO_TORQUE;
    x.joint_mask[3] = 1;
    x.speed_fraction = 0.25;
    std::vector<unsigned char> buf(static_cast<std::size_t>(x.getEncodedSize()));
    x.encode(buf.data(), 0, static_cast<int>(buf.size()));
    jaco2_command_t c;
    ck_assert_int_gt(jaco2_command_t_decode(buf.data(), 0, static_cast<int>(buf.size()), &c), 0);
    ck_assert(c.seq == 99 && c.kind == JACO2_COMMAND_T_KIND_ZERO_TORQUE);
    ck_assert_int_eq(c.joint_mask[3], 1);
    ck_assert_int_eq(c.joint_mask[2], 0);
    ck_assert_double_eq_tol(c.speed_fraction, 0.25, 1e-15);
    jaco2_command_t_decode_cleanup(&c);
}
END_TEST

static Suite *lcmtypes_suite(void)
{
    Suite *s = suite_create("lcmtypes");
    TCase *tc = tcase_create("lcmtypes");
    tcase_add_test(tc, status_cxx_to_c);
    tcase_add_test(tc, event_c_to_cxx);
    tcase_add_test(tc, command_round_trip);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(lcmtypes_suite)
