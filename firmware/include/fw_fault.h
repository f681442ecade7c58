/*
 * fw_fault.h -- fault and limit codes of the actuator.
 *
 * Two different things, two different bitmasks:
 *   - a FAULT is latched: the drive is made safe at once (current command 0,
 *     power stage off) and stays so until fw_actuator_fault_reset() is
 *     accepted (which needs the cause gone: e.g. cooled below the hysteresis
 *     threshold, sensor reading again);
 *   - a LIMIT is a state: "a limit is active" while a rule is shaping the
 *     motion (a target clipped at a position limit, speed at the cap, current
 *     at the cap, derating, stall, command timeout). The drive keeps
 *     working; the bit clears by itself when the rule no longer acts.
 *
 * Every fault and limit has a code (its bit number); the mask bit is
 * 1 << code. Suggested CANopen EMCY codes (CiA 301/402) are given for the
 * protocol layer; it owns the final mapping.
 *
 *  Faults (fw_actuator_faults())            code  EMCY suggested
 *  FW_FAULT_OVER_TEMP       winding >= 80 degC   0  0x4310 excess temp, drive
 *  FW_FAULT_OVER_CURRENT    |i| > trip           1  0x2310 continuous over-current
 *  (code 2, FW_FAULT_FOLLOWING, is reserved: a following error is the limit
 *   FW_LIMIT_FOLLOWING since issue 9; docs/decisions.md)
 *  FW_FAULT_ENCODER         encoder failed/jump  3  0x7305 incremental sensor 1
 *  FW_FAULT_CURRENT_SENSOR  current read failed  4  0x5210 measurement circuit
 *  FW_FAULT_TEMP_SENSOR     temp failed/implaus. 5  0x4210 temperature device (sensor)
 *  FW_FAULT_ACCEL           accel failed/stuck/  6  0x7300 sensor (manufacturer
 *                           saturated                  specific byte = code)
 *  FW_FAULT_TORQUE_SENSOR   torque failed/range  7  0x7300 sensor
 *
 *  Limits (fw_actuator_limits())            code  EMCY suggested
 *  FW_LIMIT_POS_MIN         at/clipped at min    0  0x8612 reference limit
 *  FW_LIMIT_POS_MAX         at/clipped at max    1  0x8612 reference limit
 *  FW_LIMIT_SPEED           at the speed cap     2  (statusword bit 11 only)
 *  FW_LIMIT_CURRENT         at the current cap   3  0x2310 (warning) / bit 11
 *  FW_LIMIT_DERATING        thermal cap < 100 %  4  0x4310 (warning)
 *  FW_LIMIT_STALL           at the cap, still    5  0x8400 velocity (warning)
 *  FW_LIMIT_CMD_TIMEOUT     no fresh command:    6  0x8250 RPDO timeout
 *                           controlled stop, hold
 *  FW_LIMIT_OUTSIDE         powered up outside   7  0x8612 reference limit
 *                           the range: only motion back accepted
 *  FW_LIMIT_FOLLOWING       |ref - pos| > window 8  0x8611 following error
 *                           for following_time:
 *                           controlled stop, hold
 *
 * The command timeout and the following error are limits, not faults: the
 * drive stops under control and holds position, powered (safe and
 * recoverable by the next target); a latched fault would drop the load of
 * joints 2 and 3.
 */
#ifndef FW_FAULT_H
#define FW_FAULT_H

#include <stdint.h>

typedef enum fw_fault_code {
    FW_FAULT_CODE_OVER_TEMP = 0,
    FW_FAULT_CODE_OVER_CURRENT = 1,
    FW_FAULT_CODE_FOLLOWING = 2,   /* reserved: never latched (FW_LIMIT_FOLLOWING) */
    FW_FAULT_CODE_ENCODER = 3,
    FW_FAULT_CODE_CURRENT_SENSOR = 4,
    FW_FAULT_CODE_TEMP_SENSOR = 5,
    FW_FAULT_CODE_ACCEL = 6,
    FW_FAULT_CODE_TORQUE_SENSOR = 7,
    FW_FAULT_CODE_COUNT = 8
} fw_fault_code_t;

typedef enum fw_limit_code {
    FW_LIMIT_CODE_POS_MIN = 0,
    FW_LIMIT_CODE_POS_MAX = 1,
    FW_LIMIT_CODE_SPEED = 2,
    FW_LIMIT_CODE_CURRENT = 3,
    FW_LIMIT_CODE_DERATING = 4,
    FW_LIMIT_CODE_STALL = 5,
    FW_LIMIT_CODE_CMD_TIMEOUT = 6,
    FW_LIMIT_CODE_OUTSIDE = 7,
    FW_LIMIT_CODE_FOLLOWING = 8,
    FW_LIMIT_CODE_COUNT = 9
} fw_limit_code_t;

#define FW_FAULT_OVER_TEMP (1u << FW_FAULT_CODE_OVER_TEMP)
#define FW_FAULT_OVER_CURRENT (1u << FW_FAULT_CODE_OVER_CURRENT)
#define FW_FAULT_FOLLOWING (1u << FW_FAULT_CODE_FOLLOWING)
#define FW_FAULT_ENCODER (1u << FW_FAULT_CODE_ENCODER)
#define FW_FAULT_CURRENT_SENSOR (1u << FW_FAULT_CODE_CURRENT_SENSOR)
#define FW_FAULT_TEMP_SENSOR (1u << FW_FAULT_CODE_TEMP_SENSOR)
#define FW_FAULT_ACCEL (1u << FW_FAULT_CODE_ACCEL)
#define FW_FAULT_TORQUE_SENSOR (1u << FW_FAULT_CODE_TORQUE_SENSOR)
#define FW_FAULT_ALL ((1u << FW_FAULT_CODE_COUNT) - 1u)
/* The sensor faults together. */
#define FW_FAULT_SENSORS                                                       \
    (FW_FAULT_ENCODER | FW_FAULT_CURRENT_SENSOR | FW_FAULT_TEMP_SENSOR |       \
     FW_FAULT_ACCEL | FW_FAULT_TORQUE_SENSOR)

#define FW_LIMIT_POS_MIN (1u << FW_LIMIT_CODE_POS_MIN)
#define FW_LIMIT_POS_MAX (1u << FW_LIMIT_CODE_POS_MAX)
#define FW_LIMIT_SPEED (1u << FW_LIMIT_CODE_SPEED)
#define FW_LIMIT_CURRENT (1u << FW_LIMIT_CODE_CURRENT)
#define FW_LIMIT_DERATING (1u << FW_LIMIT_CODE_DERATING)
#define FW_LIMIT_STALL (1u << FW_LIMIT_CODE_STALL)
#define FW_LIMIT_CMD_TIMEOUT (1u << FW_LIMIT_CODE_CMD_TIMEOUT)
#define FW_LIMIT_OUTSIDE (1u << FW_LIMIT_CODE_OUTSIDE)
#define FW_LIMIT_FOLLOWING (1u << FW_LIMIT_CODE_FOLLOWING)
#define FW_LIMIT_ALL ((1u << FW_LIMIT_CODE_COUNT) - 1u)

/* Constant names ("over_temp", "pos_max", ...); "?" for an unknown code.
 * Any context, O(1). */
const char *fw_fault_name(fw_fault_code_t code);
const char *fw_limit_name(fw_limit_code_t code);

/* The suggested CANopen EMCY error code of a fault or limit (table above);
 * 0 for an unknown code or a limit that only sets statusword bit 11. */
uint16_t fw_fault_emcy_hint(fw_fault_code_t code);
uint16_t fw_limit_emcy_hint(fw_limit_code_t code);

/* Lowest set code of a mask, or -1 when the mask is 0: the fault to report
 * first when several latch in one tick. */
int fw_fault_first(uint32_t mask);

#endif /* FW_FAULT_H */
