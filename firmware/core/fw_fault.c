/*
 * fw_fault.c -- names and suggested EMCY codes of faults and limits.
 */
#include "fw_fault.h"

#include <stddef.h>

static const char *const fault_names[FW_FAULT_CODE_COUNT] = {
    "over_temp", "over_current", "following_error", "encoder",
    "current_sensor", "temp_sensor", "accelerometer", "torque_sensor"};

static const char *const limit_names[FW_LIMIT_CODE_COUNT] = {
    "pos_min", "pos_max", "speed_cap", "current_cap",
    "derating", "stall", "cmd_timeout", "outside_range", "following_error"};

static const uint16_t fault_emcy[FW_FAULT_CODE_COUNT] = {
    0x4310u, 0x2310u, 0x8611u, 0x7305u, 0x5210u, 0x4210u, 0x7300u, 0x7300u};

static const uint16_t limit_emcy[FW_LIMIT_CODE_COUNT] = {
    0x8612u, 0x8612u, 0x0000u, 0x2310u, 0x4310u, 0x8400u, 0x8250u, 0x8612u, 0x8611u};

const char *fw_fault_name(fw_fault_code_t code)
{
    return ((unsigned)code < (unsigned)FW_FAULT_CODE_COUNT) ? fault_names[code] : "?";
}

const char *fw_limit_name(fw_limit_code_t code)
{
    return ((unsigned)code < (unsigned)FW_LIMIT_CODE_COUNT) ? limit_names[code] : "?";
}

uint16_t fw_fault_emcy_hint(fw_fault_code_t code)
{
    return ((unsigned)code < (unsigned)FW_FAULT_CODE_COUNT) ? fault_emcy[code] : 0u;
}

uint16_t fw_limit_emcy_hint(fw_limit_code_t code)
{
    return ((unsigned)code < (unsigned)FW_LIMIT_CODE_COUNT) ? limit_emcy[code] : 0u;
}

int fw_fault_first(uint32_t mask)
{
    for (int i = 0; i < 32; i++) {
        if ((mask & (1u << (unsigned)i)) != 0u) {
            return i;
        }
    }
    return -1;
}
