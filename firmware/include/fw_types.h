/*
 * fw_types.h -- basic types of the actuator firmware core: the one error
 * enum every refusing function returns, the three actuator types, and the
 * assertion macro for broken contracts.
 *
 * Errors come in three kinds in this core:
 *   - a broken contract (NULL instance, a HAL without a mandatory function,
 *     an out-of-range index the caller had to check) is FW_ASSERT, which a
 *     build may override (default: trap, i.e. a
 *     hard fault on Cortex-M and SIGILL on a host);
 *   - a request the core refuses (a value too high, too low, not allowed in
 *     the present state) returns a negative fw_err_t, 0 being FW_OK; the
 *     actuator also remembers the last refusal (fw_actuator_last_refusal());
 *   - a runtime anomaly (a failed HAL read that did not yet become a fault,
 *     a clipped value) increments a counter in the instance.
 *
 * The refusal codes are chosen so that a CANopen SDO server can map each to
 * one abort code (suggested mapping in the comment of each value).
 */
#ifndef FW_TYPES_H
#define FW_TYPES_H

#include <stdbool.h>
#include <stdint.h>

/* Result of every function that may refuse. 0 is success, negative refuses. */
typedef enum fw_err {
    FW_OK = 0,
    FW_ERR_TOO_HIGH = -1,  /* value above the allowed range   (SDO 0609 0031) */
    FW_ERR_TOO_LOW = -2,   /* value below the allowed range   (SDO 0609 0032) */
    FW_ERR_INVALID = -3,   /* malformed value: min > max, unknown index,
                              inconsistent set of parameters  (SDO 0609 0030) */
    FW_ERR_STATE = -4,     /* not allowed in the present state (SDO 0800 0022) */
    FW_ERR_FAULT = -5,     /* refused because a fault is latched (0800 0022) */
    FW_ERR_MOVING = -6,    /* refused because the actuator is not still (0800 0022) */
    FW_ERR_POSITION = -7,  /* refused because the actuator is not at the
                              required position               (SDO 0800 0022) */
    FW_ERR_TOO_HOT = -8,   /* fault reset refused: not yet cooled below the
                              hysteresis threshold            (SDO 0800 0022) */
    FW_ERR_AWAY = -9,      /* target refused: the actuator is outside its
                              position limits and the target leads further
                              away from the range            (SDO 0609 0030) */
    FW_ERR_NO_HAL = -10,   /* the board's HAL lacks the function needed
                              (optional sensor, storage)      (SDO 0800 0020) */
    FW_ERR_HAL = -11,      /* a HAL call failed               (SDO 0800 0020) */
    FW_ERR_NVM = -12,      /* stored calibration missing or corrupt (CRC,
                              version)                        (SDO 0800 0020) */
    FW_ERR_SENSOR = -13,   /* refused because the sensor involved has
                              failed                          (SDO 0800 0020) */
    FW_ERR_BUSY = -14      /* the HAL cannot take it now, try again later
                              (CAN transmit mailboxes full)   (SDO 0800 0020) */
} fw_err_t;

/* A short, constant name of an error code ("FW_ERR_TOO_HIGH"); never NULL
 * ("FW_ERR_?" for a value outside the enum). Any context, O(1). */
const char *fw_err_str(fw_err_t err);

/* The three actuator types of the arm, each with its own table from the
 * vendor's specification (fw_config.h). */
typedef enum fw_actuator_type {
    FW_TYPE_BIG = 0,    /* joints 1-3, 75 mm actuators */
    FW_TYPE_SMALL = 1,  /* joints 4-6, 58 mm actuators */
    FW_TYPE_FINGER = 2, /* fingers 1-3 (linear, through the finger motor) */
    FW_TYPE_COUNT = 3
} fw_actuator_type_t;

/* "big", "small", "finger"; "?" outside the enum. */
const char *fw_type_name(fw_actuator_type_t type);

/* a - b, saturated at the int32 range (a 64-bit difference, an int32
 * result: no 64-bit conversion to float, a library call on a Cortex-M4). */
static inline int32_t fw_sub_sat_i32(int32_t a, int32_t b)
{
    const int64_t d = (int64_t)a - (int64_t)b;
    return d > INT32_MAX ? INT32_MAX : (d < INT32_MIN ? INT32_MIN : (int32_t)d);
}

/* x rounded half away from zero, for |x| within the int32 range (a float
 * past it converted to int32 is undefined in C; the callers' values are
 * bounded where they are made: the velocity estimate by the encoder's step
 * check, the sensors by their integer readings). */
static inline int32_t fw_round_i32(float x)
{
    return (int32_t)(x < 0.0f ? x - 0.5f : x + 0.5f);
}

/* Assertion for broken contracts. A build overrides it by defining
 * FW_ASSERT(cond) itself (-D'FW_ASSERT(c)=...' or a prefix header). */
#if !defined(FW_ASSERT)
/* The default: trap (undefined instruction: HardFault on Cortex-M, SIGILL on
 * a host). fw_assert_trap_ does not return, so code after a failed FW_ASSERT
 * is known to be unreachable. */
#if defined(__GNUC__) || defined(__clang__)
static inline _Noreturn void fw_assert_trap_(void)
{
    __builtin_trap();
}
#else
/* Other compilers (and static analysers): the C library's abort(). */
#include <stdlib.h>
static inline _Noreturn void fw_assert_trap_(void)
{
    abort();
}
#endif
#define FW_ASSERT(cond)                                                        \
    do {                                                                       \
        if (!(cond)) {                                                         \
            fw_assert_trap_();                                                 \
        }                                                                      \
    } while (0)
#endif

#endif /* FW_TYPES_H */
