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

can_frame sync_frame(uint8_t counter)
{
    can_frame f{};
    f.can_id = kCobSync;
    f.can_dlc = counter ? 1 : 0;
    f.data[0] = counter;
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


const char *sdo_abort_text(uint32_t code)
{
    for (const auto &a : od::kSdoAborts)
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

namespace {
const od::EmcyCode *emcy_find(uint16_t code)
{
    for (const auto &e : od::kEmcyCodes)
        if (e.code == code) return &e;
    return nullptr;
}
}  // namespace

const char *emcy_code_text(uint16_t code)
{
    if (const od::EmcyCode *e = emcy_find(code)) return e->text;
    return "unknown EMCY code";
}

EmcyClass emcy_class(uint16_t code)
{
    const od::EmcyCode *e = emcy_find(code);
    return e != nullptr ? e->cls : EmcyClass::unknown;
}

const char *emcy_class_text(EmcyClass c)
{
    switch (c) {
    case EmcyClass::fault: return "fault";
    case EmcyClass::limit: return "limit";
    case EmcyClass::comm: return "comm";
    case EmcyClass::unknown: break;
    }
    return "unknown";
}

bool emcy_is_fault(uint16_t code)
{
    return emcy_class(code) == EmcyClass::fault;
}

void error_register_text(uint8_t reg, char *buf, size_t cap)
{
    if (cap == 0) return;
    buf[0] = '\0';
    size_t len = 0;
    for (unsigned b = 0; b < 8; b++) {
        if ((reg & (1u << b)) == 0) continue;
        int n = std::snprintf(buf + len, cap - len, "%s%s", len ? " " : "", od::kErrorRegisterBits[b]);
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
