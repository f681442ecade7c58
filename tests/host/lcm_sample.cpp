/*
 * lcm_sample.cpp -- prints one encoded message of each jaco2 LCM type, as
 * "TYPE C_HEX CXX_HEX" lines, from the generated C and C++ code, with the
 * field values that tests/host/test_lcmtypes.py expects when it decodes them
 * in Python. A cross-language check of the generated code.
 */
#include "jaco2/arm_status_t.hpp"
#include "jaco2/command_t.hpp"
#include "jaco2/event_t.hpp"

#include "jaco2_arm_status_t.h"
#include "jaco2_command_t.h"
#include "jaco2_event_t.h"

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

std::string hex(const std::vector<unsigned char> &b)
{
    std::string s;
    char d[3];
    for (unsigned char c : b) {
        std::snprintf(d, sizeof d, "%02x", c);
        s += d;
    }
    return s;
}

template <typename T> std::string cxx_hex(const T &m)
{
    std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
    if (m.encode(buf.data(), 0, static_cast<int>(buf.size())) != static_cast<int>(buf.size())) {
        std::fprintf(stderr, "lcm_sample: C++ encode failed\n");
        return "";
    }
    return hex(buf);
}

const char kBus[] = "sim:/tmp/jaco2.bus";

/* The same values in the C struct and the C++ class. */
template <typename S> void fill_status(S &s)
{
    s.utime = 1700000000123456;
    s.sync_count = 42;
    s.cycle_period_us = 10000;
    for (int i = 0; i < 6; ++i) {
        s.joint_position_deg[i] = 180.0 + i;
        s.joint_velocity_deg_s[i] = -1.5 * i;
        s.joint_current_A[i] = 0.25 * i;
        s.joint_torque_Nm[i] = 0.5 - i;
        s.joint_gravity_torque_Nm[i] = -0.125 * i;
        s.joint_temperature_degC[i] = 30.0 + i;
        s.joint_speed_cap_deg_s[i] = i < 3 ? 36.0 : 48.0;
        s.joint_current_cap_A[i] = i < 3 ? 1.5 : 1.6;
        for (int k = 0; k < 3; ++k) {
            s.joint_accel_m_s2[i][k] = i + 0.1 * k;
            s.joint_accel_expected_m_s2[i][k] = -(i + 0.1 * k);
        }
        s.joint_drive_state[i] = static_cast<int8_t>(i == 2 ? 7 : 4);
        s.joint_statusword[i] = static_cast<int16_t>(0x0637);
        s.joint_active_limits[i] = i == 1 ? 1 : 0;
        s.joint_fault_code[i] = i == 2 ? 0x4310 : 0;
    }
    for (int i = 0; i < 3; ++i) {
        s.finger_position_mm[i] = 6.3 * i;
        s.finger_velocity_mm_s[i] = 30.0;
        s.finger_current_A[i] = 0.1 * i;
        s.finger_temperature_degC[i] = 25.0;
        s.finger_speed_cap_mm_s[i] = 30.0;
        s.finger_current_cap_A[i] = 1.4;
        s.finger_drive_state[i] = 4;
        s.finger_statusword[i] = static_cast<int16_t>(0x0237);
        s.finger_active_limits[i] = 2;
        s.finger_fault_code[i] = 0;
    }
    for (int i = 0; i < 9; ++i) {
        s.node_nmt_state[i] = static_cast<int8_t>(i == 8 ? -1 : 5);
        s.node_heartbeat_age_ms[i] = 10 * i;
        s.node_pdo_age_us[i] = i == 8 ? -1 : 1000 * i;
        s.node_can_state[i] = static_cast<int8_t>(i == 3 ? 1 : i == 8 ? 2 : 0);
        s.node_bus_off_count[i] = i == 8 ? 300 : 0;
    }
    s.run_id = static_cast<int64_t>(0xFEDCBA9876543210ull); /* the sign bit set: unsigned in text */
    s.ee_position_m[0] = 0.41;
    s.ee_position_m[1] = 0.2595142;
    s.ee_position_m[2] = 0.0840275;
    s.ee_quaternion_xyzw[0] = 0.0;
    s.ee_quaternion_xyzw[1] = 0.0;
    s.ee_quaternion_xyzw[2] = 0.0;
    s.ee_quaternion_xyzw[3] = 1.0;
    s.bus_load_percent = 37.5;
    s.bus_frames_rx = 123456789012;
    s.bus_frames_tx = 98765;
    s.bus_errors = 3;
    s.host_pid = 4242;
    s.host_bus = const_cast<char *>(kBus); /* a char * in C, a std::string in C++ */
    s.host_accepts_commands = 1;
}

/* ASCII: LCM's Java code (lcm-spy) reads a string byte by byte. */
const char kText[] = "node 3 (joint 3) fault: over-temperature 81.2 degC";

} // namespace

int main()
{
    int rc = 0;
    {
        jaco2_arm_status_t c;
        std::memset(&c, 0, sizeof c);
        fill_status(c);
        std::vector<unsigned char> buf(static_cast<std::size_t>(jaco2_arm_status_t_encoded_size(&c)));
        if (jaco2_arm_status_t_encode(buf.data(), 0, static_cast<int>(buf.size()), &c) < 0) {
            rc = 1;
        }
        jaco2::arm_status_t x{};
        fill_status(x);
        std::printf("arm_status_t %s %s\n", hex(buf).c_str(), cxx_hex(x).c_str());
    }
    {
        jaco2_event_t c;
        std::memset(&c, 0, sizeof c);
        jaco2::event_t x{};
        c.utime = x.utime = 1700000000999999;
        c.clock_us = x.clock_us = 86400000123;
        c.kind = x.kind = jaco2::event_t::KIND_FAULT;
        c.node_id = x.node_id = 3;
        c.emcy_error_code = x.emcy_error_code = 0x4310;
        c.error_register = x.error_register = 0x09;
        const uint8_t data[5] = {1, 2, 3, 0xfe, 0xff};
        std::memcpy(c.emcy_data, data, 5);
        std::memcpy(x.emcy_data, data, 5);
        c.command_seq = x.command_seq = 0;
        c.run_id = x.run_id = 0x0123456789ABCDEF;
        char text[sizeof kText];
        std::memcpy(text, kText, sizeof kText);
        c.text = text;
        x.text = kText;
        std::vector<unsigned char> buf(static_cast<std::size_t>(jaco2_event_t_encoded_size(&c)));
        if (jaco2_event_t_encode(buf.data(), 0, static_cast<int>(buf.size()), &c) < 0) {
            rc = 1;
        }
        std::printf("event_t %s %s\n", hex(buf).c_str(), cxx_hex(x).c_str());
    }
    {
        jaco2_command_t c;
        std::memset(&c, 0, sizeof c);
        jaco2::command_t x{};
        c.utime = x.utime = 1700000001000000;
        c.seq = x.seq = 7;
        c.run_id = x.run_id = -2;
        c.kind = x.kind = jaco2::command_t::KIND_MOVE_JOINTS;
        for (int i = 0; i < 6; ++i) {
            c.joint_target_deg[i] = x.joint_target_deg[i] = 90.0 + 10.0 * i;
            c.joint_mask[i] = static_cast<int8_t>(i % 2 == 0);
            x.joint_mask[i] = static_cast<int8_t>(i % 2 == 0);
        }
        for (int i = 0; i < 3; ++i) {
            c.finger_target_mm[i] = x.finger_target_mm[i] = 18.9;
            c.finger_mask[i] = x.finger_mask[i] = 1;
        }
        c.speed_fraction = x.speed_fraction = 0.5;
        std::vector<unsigned char> buf(static_cast<std::size_t>(jaco2_command_t_encoded_size(&c)));
        if (jaco2_command_t_encode(buf.data(), 0, static_cast<int>(buf.size()), &c) < 0) {
            rc = 1;
        }
        std::printf("command_t %s %s\n", hex(buf).c_str(), cxx_hex(x).c_str());
    }
    return rc;
}
