/* protocol.cpp -- CiA 301 / CiA 402 constants, texts, encoders, decoders. */
#include "protocol.h"

#include <cstdio>
#include <cstring>

namespace jaco2::canopen {

const char *nmt_state_text(NmtState s)
{
    switch (s) {
    case NmtState::bootup: return "boot-up";
    case NmtState::stopped: return "stopped";
    case NmtState::operational: return "operational";
    case NmtState::preop: return "pre-operational";
    case NmtState::unknown: break;
    }
    return "unknown";
}

can_frame nmt_frame(NmtCommand cmd, uint8_t node)
{
    can_frame f{};
    f.can_id = kCobNmt;
    f.can_dlc = 2;
    f.data[0] = static_cast<uint8_t>(cmd);
    f.data[1] = node;
    return f;
}

can_frame sync_frame()
{
    can_frame f{};
    f.can_id = kCobSync;
    f.can_dlc = 0;
    return f;
}

can_frame heartbeat_frame(uint8_t node, NmtState s)
{
    can_frame f{};
    f.can_id = kCobHeartbeat + node;
    f.can_dlc = 1;
    f.data[0] = static_cast<uint8_t>(s);
    return f;
}

namespace {
struct AbortText {
    uint32_t code;
    const char *text;
};
/* CiA 301, table "SDO abort codes". */
constexpr AbortText kAbortTexts[] = {
    {0x05030000, "Toggle bit not alternated"},
    {0x05040000, "SDO protocol timed out"},
    {0x05040001, "Client/server command specifier not valid or unknown"},
    {0x05040002, "Invalid block size"},
    {0x05040003, "Invalid sequence number"},
    {0x05040004, "CRC error"},
    {0x05040005, "Out of memory"},
    {0x06010000, "Unsupported access to an object"},
    {0x06010001, "Attempt to read a write only object"},
    {0x06010002, "Attempt to write a read only object"},
    {0x06020000, "Object does not exist in the object dictionary"},
    {0x06040041, "Object cannot be mapped to the PDO"},
    {0x06040042, "The number and length of the objects to be mapped would exceed PDO length"},
    {0x06040043, "General parameter incompatibility reason"},
    {0x06040047, "General internal incompatibility in the device"},
    {0x06060000, "Access failed due to a hardware error"},
    {0x06070010, "Data type does not match, length of service parameter does not match"},
    {0x06070012, "Data type does not match, length of service parameter too high"},
    {0x06070013, "Data type does not match, length of service parameter too low"},
    {0x06090011, "Sub-index does not exist"},
    {0x06090030, "Invalid value for parameter (download only)"},
    {0x06090031, "Value of parameter written too high (download only)"},
    {0x06090032, "Value of parameter written too low (download only)"},
    {0x06090036, "Maximum value is less than minimum value"},
    {0x060A0023, "Resource not available: SDO connection"},
    {0x08000000, "General error"},
    {0x08000020, "Data cannot be transferred or stored to the application"},
    {0x08000021, "Data cannot be transferred or stored to the application because of local control"},
    {0x08000022, "Data cannot be transferred or stored to the application because of the present device state"},
    {0x08000023, "Object dictionary dynamic generation fails or no object dictionary is present"},
    {0x08000024, "No data available"},
};

struct EmcyText {
    uint16_t code;
    const char *text;
    bool fault;
};
/* This project's EMCY codes (firmware/od/jaco2_od.py, docs/protocol.md). */
constexpr EmcyText kEmcyTexts[] = {
    {0x0000, "Error reset or no error", false},
    {0x1000, "Generic error", true},
    {0x2310, "Continuous over-current", true},
    {0x2311, "Current held at the cap (stall)", false},
    {0x4210, "Temperature derating active", false},
    {0x4310, "Excess temperature device", true},
    {0x7300, "Sensor fault", true},
    {0x8130, "Life guard error or heartbeat error", true},
    {0x8210, "PDO not processed due to length error", false},
    {0x8250, "RPDO timeout", true},
    {0x8400, "Velocity speed controller (speed held at cap)", false},
    {0x8611, "Following error", true},
    {0x8612, "Reference limit (software position limit)", false},
    {0x8A00, "Command timeout: controlled stop", false},
};
}  // namespace

const char *sdo_abort_text(uint32_t code)
{
    for (const auto &a : kAbortTexts)
        if (a.code == code) return a.text;
    return "Unknown abort code";
}

bool emcy_decode(const can_frame &f, Emcy &out)
{
    const uint32_t id = f.can_id & CAN_SFF_MASK;
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) return false;
    if (id <= kCobEmcy || id > kCobEmcy + kMaxNodeId || f.can_dlc != 8) return false;
    out.node = static_cast<uint8_t>(id - kCobEmcy);
    out.code = static_cast<uint16_t>(get_le(f.data, 2));
    out.error_register = f.data[2];
    std::memcpy(out.vendor, &f.data[3], 5);
    return true;
}

const char *emcy_code_text(uint16_t code)
{
    for (const auto &e : kEmcyTexts)
        if (e.code == code) return e.text;
    switch (code >> 12) {   /* CiA 301 error code classes */
    case 0x1: return "Generic error";
    case 0x2: return "Current";
    case 0x3: return "Voltage";
    case 0x4: return "Temperature";
    case 0x5: return "Device hardware";
    case 0x6: return "Device software";
    case 0x7: return "Additional modules";
    case 0x8: return "Monitoring";
    case 0x9: return "External error";
    case 0xF: return "Additional functions";
    case 0xFF: return "Device specific";
    default: break;
    }
    return "Unknown error code";
}

bool emcy_is_fault(uint16_t code)
{
    for (const auto &e : kEmcyTexts)
        if (e.code == code) return e.fault;
    return code != 0;   /* an unknown code is treated as a fault: safe side */
}

void error_register_text(uint8_t reg, char *buf, size_t cap)
{
    static const char *const kBits[8] = {"generic", "current", "voltage", "temperature",
                                         "communication", "device-profile", "reserved",
                                         "manufacturer"};
    if (cap == 0) return;
    buf[0] = '\0';
    size_t len = 0;
    for (unsigned b = 0; b < 8; b++) {
        if ((reg & (1u << b)) == 0) continue;
        int n = std::snprintf(buf + len, cap - len, "%s%s", len ? " " : "", kBits[b]);
        if (n < 0 || static_cast<size_t>(n) >= cap - len) break;
        len += static_cast<size_t>(n);
    }
    if (len == 0) std::snprintf(buf, cap, "none");
}

DriveState drive_state(uint16_t s)
{
    if ((s & 0x4F) == 0x00) return DriveState::not_ready;
    if ((s & 0x4F) == 0x40) return DriveState::switch_on_disabled;
    if ((s & 0x6F) == 0x21) return DriveState::ready_to_switch_on;
    if ((s & 0x6F) == 0x23) return DriveState::switched_on;
    if ((s & 0x6F) == 0x27) return DriveState::operation_enabled;
    if ((s & 0x6F) == 0x07) return DriveState::quick_stop_active;
    if ((s & 0x4F) == 0x0F) return DriveState::fault_reaction_active;
    if ((s & 0x4F) == 0x08) return DriveState::fault;
    return DriveState::not_ready;
}

const char *drive_state_text(DriveState s)
{
    switch (s) {
    case DriveState::not_ready: return "not ready to switch on";
    case DriveState::switch_on_disabled: return "switch on disabled";
    case DriveState::ready_to_switch_on: return "ready to switch on";
    case DriveState::switched_on: return "switched on";
    case DriveState::operation_enabled: return "operation enabled";
    case DriveState::quick_stop_active: return "quick stop active";
    case DriveState::fault_reaction_active: return "fault reaction active";
    case DriveState::fault: return "fault";
    }
    return "?";
}

}  // namespace jaco2::canopen
