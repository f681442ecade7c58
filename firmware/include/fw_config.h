/*
 * fw_config.h -- build-time configuration (FW_CFG_* macros) and the per-type
 * tables of the vendor's specification (JACO2 advanced specification guide,
 * "Recommended maximum actuators utilization" and "Software position
 * limitations").
 *
 * Every FW_CFG_* macro has a default (#ifndef) and a range check (#error),
 * so a board may override it with -DFW_CFG_...=value and a wrong value stops
 * the build instead of producing an unsafe image.
 *
 * Units: positions mdeg (0.001 deg of the actuator output; for a finger,
 * of the finger motor: 0..6 800 000 mdeg = 0..18.9 mm), velocities mdeg/s,
 * accelerations mdeg/s^2, currents mA, temperatures dC (0.1 degC), times us.
 */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

#include "fw_types.h"
/* The arm's numbers (JACO2_*), generated from firmware/od/jaco2_arm.py. */
#include "jaco2_arm.h"

/* ---- control rate ------------------------------------------------------ */

/* Control ticks per second; the Makefile passes -DFW_CFG_TICK_HZ. */
#ifndef FW_CFG_TICK_HZ
#define FW_CFG_TICK_HZ 1000
#endif
#if (FW_CFG_TICK_HZ < 100) || (FW_CFG_TICK_HZ > 20000)
#error "FW_CFG_TICK_HZ must be within 100..20000"
#endif
/* Nominal tick period (us). */
#define FW_CFG_TICK_US (1000000u / (uint32_t)(FW_CFG_TICK_HZ))

/* ---- temperature (seed: maximum temperature 80 degC on every type) ------ */

/* Fault temperature: output off, latched. The seed's maximum; a build may
 * lower it, never raise it. */
#ifndef FW_CFG_TEMP_MAX_DC
#define FW_CFG_TEMP_MAX_DC JACO2_TEMP_MAX_DC
#endif
#if (FW_CFG_TEMP_MAX_DC > JACO2_TEMP_MAX_DC) || (FW_CFG_TEMP_MAX_DC < 500)
#error "FW_CFG_TEMP_MAX_DC must be within 500 .. JACO2_TEMP_MAX_DC (50 degC .. the seed maximum)"
#endif

/* Default temperature where derating starts (cap 100 % there, 0 % at the
 * fault temperature). Run-time settable within FW_THERMAL_START_MIN_DC ..
 * fault temperature - FW_THERMAL_SPAN_MIN_DC. */
#ifndef FW_CFG_DERATE_START_DC
#define FW_CFG_DERATE_START_DC JACO2_DERATE_START_DC
#endif
#if (FW_CFG_DERATE_START_DC < 400) || (FW_CFG_DERATE_START_DC > (FW_CFG_TEMP_MAX_DC - 20))
#error "FW_CFG_DERATE_START_DC must be within 400 .. FW_CFG_TEMP_MAX_DC - 20"
#endif

/* Default hysteresis: a fault reset is accepted only once the estimated
 * winding temperature is below FW_CFG_TEMP_MAX_DC - hysteresis. */
#ifndef FW_CFG_TEMP_HYST_DC
#define FW_CFG_TEMP_HYST_DC JACO2_TEMP_HYST_DC
#endif
#if (FW_CFG_TEMP_HYST_DC < 10) || (FW_CFG_TEMP_HYST_DC > 300)
#error "FW_CFG_TEMP_HYST_DC must be within 10..300 (1..30 degC)"
#endif

/* Default winding thermal time constant (ms) of the I^2R model. */
#ifndef FW_CFG_THERMAL_TAU_MS
#define FW_CFG_THERMAL_TAU_MS JACO2_THERMAL_TAU_MS
#endif
#if (FW_CFG_THERMAL_TAU_MS < 1000) || (FW_CFG_THERMAL_TAU_MS > 3600000)
#error "FW_CFG_THERMAL_TAU_MS must be within 1000..3600000 (1 s .. 1 h)"
#endif

/* Default steady-state winding rise above the sensor per A^2 (dC/A^2):
 * 80 = 8 degC at 1 A, 18 degC at 1.5 A. */
#ifndef FW_CFG_THERMAL_RISE_DC_PER_A2
#define FW_CFG_THERMAL_RISE_DC_PER_A2 JACO2_THERMAL_RISE_DC_PER_A2
#endif
#if (FW_CFG_THERMAL_RISE_DC_PER_A2 < 0) || (FW_CFG_THERMAL_RISE_DC_PER_A2 > 1000)
#error "FW_CFG_THERMAL_RISE_DC_PER_A2 must be within 0..1000"
#endif

/* ---- accelerometer ----------------------------------------------------- */

/* Raw counts per g of the accelerometer (default: +-2 g full scale on a
 * 16-bit signed reading). */
#ifndef FW_CFG_ACCEL_LSB_PER_G
#define FW_CFG_ACCEL_LSB_PER_G 16384
#endif
#if (FW_CFG_ACCEL_LSB_PER_G < 64) || (FW_CFG_ACCEL_LSB_PER_G > 32767)
#error "FW_CFG_ACCEL_LSB_PER_G must be within 64..32767"
#endif

/* Low-pass cut-off of the accelerometer reading (Hz). */
#ifndef FW_CFG_ACCEL_LPF_HZ
#define FW_CFG_ACCEL_LPF_HZ 20
#endif
#if (FW_CFG_ACCEL_LPF_HZ < 1) || (FW_CFG_ACCEL_LPF_HZ > (FW_CFG_TICK_HZ / 4))
#error "FW_CFG_ACCEL_LPF_HZ must be within 1 .. FW_CFG_TICK_HZ/4"
#endif

/* Consecutive identical raw samples (all three axes) that mean "stuck".
 * A real MEMS sensor has a few LSB of noise; a simulated one must add some. */
#ifndef FW_CFG_ACCEL_STUCK_SAMPLES
#define FW_CFG_ACCEL_STUCK_SAMPLES 1000
#endif
#if (FW_CFG_ACCEL_STUCK_SAMPLES < 10) || (FW_CFG_ACCEL_STUCK_SAMPLES > 100000)
#error "FW_CFG_ACCEL_STUCK_SAMPLES must be within 10..100000"
#endif

/* Consecutive samples with an axis at full scale that mean "saturated". */
#ifndef FW_CFG_ACCEL_SAT_SAMPLES
#define FW_CFG_ACCEL_SAT_SAMPLES 50
#endif
#if (FW_CFG_ACCEL_SAT_SAMPLES < 1) || (FW_CFG_ACCEL_SAT_SAMPLES > 100000)
#error "FW_CFG_ACCEL_SAT_SAMPLES must be within 1..100000"
#endif

/* ---- motion supervision ------------------------------------------------ */

/* Time the following error must exceed its window before the fault (us). */
#ifndef FW_CFG_FOLLOWING_TIME_US
#define FW_CFG_FOLLOWING_TIME_US 50000
#endif
#if (FW_CFG_FOLLOWING_TIME_US < 0) || (FW_CFG_FOLLOWING_TIME_US > 10000000)
#error "FW_CFG_FOLLOWING_TIME_US must be within 0..10000000"
#endif

/* Time the current must sit at the cap, not moving, before "stall" (us). */
#ifndef FW_CFG_STALL_TIME_US
#define FW_CFG_STALL_TIME_US 200000
#endif
#if (FW_CFG_STALL_TIME_US < 1000) || (FW_CFG_STALL_TIME_US > 10000000)
#error "FW_CFG_STALL_TIME_US must be within 1000..10000000"
#endif

/* Time the actuator must be still before a torque zero is accepted (us). */
#ifndef FW_CFG_STILL_TIME_US
#define FW_CFG_STILL_TIME_US 200000
#endif
#if (FW_CFG_STILL_TIME_US < 1000) || (FW_CFG_STILL_TIME_US > 10000000)
#error "FW_CFG_STILL_TIME_US must be within 1000..10000000"
#endif

/* Over-current trip, in percent of the type's current cap, and how long the
 * measured current must exceed it (us). */
#ifndef FW_CFG_OVERCURRENT_PCT
#define FW_CFG_OVERCURRENT_PCT 150
#endif
#if (FW_CFG_OVERCURRENT_PCT < 105) || (FW_CFG_OVERCURRENT_PCT > 400)
#error "FW_CFG_OVERCURRENT_PCT must be within 105..400"
#endif
#ifndef FW_CFG_OVERCURRENT_TIME_US
#define FW_CFG_OVERCURRENT_TIME_US 2000
#endif
#if (FW_CFG_OVERCURRENT_TIME_US < 0) || (FW_CFG_OVERCURRENT_TIME_US > 1000000)
#error "FW_CFG_OVERCURRENT_TIME_US must be within 0..1000000"
#endif

/* Default command timeout (us); 0 = off. Settable at run time up to
 * FW_CFG_CMD_TIMEOUT_MAX_US. */
#ifndef FW_CFG_CMD_TIMEOUT_US
#define FW_CFG_CMD_TIMEOUT_US 0
#endif
#define FW_CFG_CMD_TIMEOUT_MAX_US 60000000u
#if (FW_CFG_CMD_TIMEOUT_US < 0) || (FW_CFG_CMD_TIMEOUT_US > 60000000)
#error "FW_CFG_CMD_TIMEOUT_US must be within 0..60000000"
#endif

/* ---- the seed's tables ------------------------------------------------- */

/* Node indices: 1..6 are joints 1..6, 7..9 fingers 1..3. */
#define FW_NODE_INDEX_MIN 1u
#define FW_NODE_INDEX_MAX 9u

/* Finger travel: 0..18.9 mm is 0..6800 deg of the finger motor. */
#define FW_FINGER_TRAVEL_UM JACO2_FINGER_TRAVEL_UM
#define FW_FINGER_TRAVEL_MDEG JACO2_FINGER_TRAVEL_MDEG

/* Per-type figures. The speed, current and temperature figures are the
 * seed's maxima (JACO2_* of jaco2_arm.h, docs/arm.md); the rest are this
 * core's defaults derived from them (see docs/firmware.md). */
typedef struct fw_type_params {
    fw_actuator_type_t type;
    int32_t speed_cap_mdeg_s;      /* seed: 36 deg/s, 48 deg/s; fingers 1798 rpm
                                      of the finger motor, just below 30 mm/s */
    int32_t current_cap_mA;        /* seed: max repetitive current */
    int16_t temp_max_dC;           /* seed: 80 degC */
    int32_t accel_default_mdeg_s2; /* default acceleration limit (cap / 0.25 s) */
    int32_t accel_max_mdeg_s2;     /* highest settable limit (cap / 0.05 s) */
    int32_t following_window_mdeg; /* default following-error window */
    int32_t stall_window_mdeg;     /* error beyond which a saturated drive
                                      stops advancing its reference */
    int32_t still_speed_mdeg_s;    /* |v| below this counts as still */
    int32_t torque_range_mNm;      /* |raw torque| beyond this = sensor fault */
    /* default control gains, tuned on the reference plant of the type
     * (docs/firmware.md, jaco2_arm.h, sim/physics/ref_plant.h) */
    float kp_pos_1_s;              /* position loop: (mdeg/s) per mdeg */
    float kv_mA_per_mdeg_s;        /* velocity loop P */
    float ki_mA_per_mdeg;          /* velocity loop I: mA per (mdeg/s * s) */
    float kff_mA_per_mdeg_s2;      /* acceleration feed-forward */
} fw_type_params_t;

/* The table of one type; never NULL for a valid type (asserts otherwise).
 * The tables are constant data. Any context, O(1). */
const fw_type_params_t *fw_config_type_params(fw_actuator_type_t type);

/* Type of a node index: 1..3 big, 4..6 small, 7..9 finger.
 * FW_ERR_INVALID outside 1..9. */
fw_err_t fw_config_node_type(uint8_t node_index, fw_actuator_type_t *type);

/* The seed's software position limits of a node (mdeg): joint 1, 4, 5, 6
 * +-10 000 deg, joint 2 50..310 deg, joint 3 19..341 deg, fingers 0..6800
 * deg of the finger motor. FW_ERR_INVALID outside 1..9. */
fw_err_t fw_config_seed_limits(uint8_t node_index, int32_t *min_mdeg, int32_t *max_mdeg);

/* Torque-zero pose of a node, from the seed ("[*, 180, 180, 0, 0, 180]",
 * with [180, 180, 180, 180, 180, 180] also good): up to two accepted angles
 * (mdeg, compared modulo 360 deg). *count = 0 means "any position" (joint 1
 * and the fingers). FW_ERR_INVALID outside 1..9. */
fw_err_t fw_config_torque_zero_pose(uint8_t node_index, int32_t pose_mdeg[2], uint8_t *count);

#endif /* FW_CONFIG_H */
