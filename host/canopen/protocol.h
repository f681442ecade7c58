/*
 * protocol.h -- CiA 301 / CiA 402 constants and pure encoders/decoders.
 *
 * Nothing here performs I/O; everything is unit-testable on its own.
 * Identifiers follow the CiA 301 pre-defined connection set.
 */
#ifndef JACO2_CANOPEN_PROTOCOL_H
#define JACO2_CANOPEN_PROTOCOL_H

#include <linux/can.h>

#include <cstddef>
#include <cstdint>

#include "jaco2_od_host.hpp"

namespace jaco2::canopen {

/* ---- COB-IDs of the pre-defined connection set ---------------------------- */
constexpr uint32_t kCobNmt = 0x000;
constexpr uint32_t kCobSync = 0x080;
constexpr uint32_t kCobEmcy = 0x080;      /* + node */
constexpr uint32_t kCobTpdo1 = 0x180;     /* + node; TPDOn = 0x180 + 0x100*(n-1) */
constexpr uint32_t kCobRpdo1 = 0x200;     /* + node; RPDOn = 0x200 + 0x100*(n-1) */
constexpr uint32_t kCobSdoTx = 0x580;     /* server -> client, + node */
constexpr uint32_t kCobSdoRx = 0x600;     /* client -> server, + node */
constexpr uint32_t kCobHeartbeat = 0x700; /* + node */

constexpr uint8_t kMaxNodeId = 127;
/* The host's own node ID: its heartbeat is 0x77F (the nodes' 0x1016 sub 1). */
constexpr uint8_t kHostNodeId = 0x7F;

/* ---- NMT -------------------------------------------------------------------- */
enum class NmtCommand : uint8_t {
    start = 0x01,
    stop = 0x02,
    enter_preop = 0x80,
    reset_node = 0x81,
    reset_comm = 0x82,
};

/* NMT states as heartbeats carry them. */
enum class NmtState : uint8_t {
    bootup = 0x00,
    stopped = 0x04,
    operational = 0x05,
    preop = 0x7F,
    unknown = 0xFF,   /* not a wire value: nothing heard yet */
};

const char *nmt_state_text(NmtState s);
/* node 0 addresses every node. */
can_frame nmt_frame(NmtCommand cmd, uint8_t node);
/* counter 1..240: the SYNC carries it (CiA 301, 0x1019); 0: no data. */
can_frame sync_frame(uint8_t counter = 0);
can_frame heartbeat_frame(uint8_t node, NmtState s);

/* ---- SDO -------------------------------------------------------------------- */
/* Client command specifiers (bits 7..5 of byte 0). */
constexpr uint8_t kSdoCcsDownloadSegment = 0;
constexpr uint8_t kSdoCcsDownloadInitiate = 1;
constexpr uint8_t kSdoCcsUploadInitiate = 2;
constexpr uint8_t kSdoCcsUploadSegment = 3;
constexpr uint8_t kSdoCsAbort = 4;
/* Server command specifiers. */
constexpr uint8_t kSdoScsUploadSegment = 0;
constexpr uint8_t kSdoScsDownloadSegment = 1;
constexpr uint8_t kSdoScsUploadInitiate = 2;
constexpr uint8_t kSdoScsDownloadInitiate = 3;

/* Abort codes (CiA 301 table): generated from firmware/od/jaco2_od.py, the one
 * source of the codes both sides use (build/gen/jaco2_od_host.hpp). */
namespace abort = ::jaco2::od::abort;

/* The standard text of an abort code ("Object does not exist in the object
 * dictionary"), or "Unknown abort code" for a code the table does not list. */
const char *sdo_abort_text(uint32_t code);

/* ---- EMCY ------------------------------------------------------------------- */
struct Emcy {
    uint8_t node;
    uint16_t code;            /* CiA 301 error code; 0x0000 = error reset */
    uint8_t error_register;   /* object 0x1001 */
    uint8_t vendor[5];
};

/* Decodes an EMCY frame (0x081..0x0FF, 8 bytes). False for any other frame. */
bool emcy_decode(const can_frame &f, Emcy &out);
/* The meaning of an EMCY code from the node's table (generated), or
 * "unknown EMCY code" for a code the table does not have. */
const char *emcy_code_text(uint16_t code);
/* What the drive does when it sends the code (firmware/od/jaco2_od.py):
 * fault, limit (it keeps running), comm (it stops and holds, powered), or
 * unknown for a code the table does not have. */
using EmcyClass = ::jaco2::od::EmcyClass;
EmcyClass emcy_class(uint16_t code);
/* "fault", "limit", "comm", "unknown". */
const char *emcy_class_text(EmcyClass c);
/* True for the codes of class fault only: the drive has faulted. A code of
 * another class, and an unknown code, is not a fault. */
bool emcy_is_fault(uint16_t code);
/* "generic current temperature" style text of the error register bits. */
void error_register_text(uint8_t reg, char *buf, size_t cap);

/* ---- CiA 402 ---------------------------------------------------------------- */
enum class DriveState : uint8_t {
    not_ready,
    switch_on_disabled,
    ready_to_switch_on,
    switched_on,
    operation_enabled,
    quick_stop_active,
    fault_reaction_active,
    fault,
};

DriveState drive_state(uint16_t statusword);
const char *drive_state_text(DriveState s);

namespace cw {
constexpr uint16_t disable_voltage = 0x0000;
constexpr uint16_t quick_stop = 0x0002;
constexpr uint16_t shutdown = 0x0006;
constexpr uint16_t switch_on = 0x0007;
constexpr uint16_t enable_operation = 0x000F;
constexpr uint16_t fault_reset = 0x0080;
}  // namespace cw

namespace sw {
constexpr uint16_t fault = 1u << 3;
constexpr uint16_t warning = 1u << 7;
constexpr uint16_t target_reached = 1u << 10;
constexpr uint16_t internal_limit = 1u << 11;
constexpr uint16_t following_error = 1u << 13;
}  // namespace sw

constexpr int8_t kModeProfilePosition = 1;
constexpr int8_t kModeCsp = 8;
constexpr uint32_t kDeviceTypeServo402 = 0x00020192;

/* ---- little-endian helpers --------------------------------------------------- */
inline uint32_t get_le(const uint8_t *p, size_t n)
{
    uint32_t v = 0;
    for (size_t i = 0; i < n; i++) v |= static_cast<uint32_t>(p[i]) << (8 * i);
    return v;
}
inline void put_le(uint8_t *p, uint32_t v, size_t n)
{
    for (size_t i = 0; i < n; i++) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

/* A PDO mapping entry: index << 16 | sub << 8 | bit length. */
constexpr uint32_t pdo_map_entry(uint16_t index, uint8_t sub, uint8_t bits)
{
    return (static_cast<uint32_t>(index) << 16) | (static_cast<uint32_t>(sub) << 8) | bits;
}

}  // namespace jaco2::canopen

#endif
