/*
 * fw_actuator.h -- one actuator: the public API of the firmware core.
 *
 * An fw_actuator_t is owned by the caller (static storage of a board, a
 * member of a simulation's node); the core allocates nothing and keeps no
 * global state, so the nine nodes of the arm can run in one process.
 *
 *   fw_actuator_cfg_t cfg;
 *   fw_actuator_config_default(&cfg, node_index);  // 1..6 joints, 7..9 fingers
 *   fw_actuator_init(&act, &cfg, &hal, now_us);
 *   fw_actuator_enable(&act, now_us);
 *   every 1/FW_CFG_TICK_HZ:  fw_actuator_tick(&act, now_us);
 *   from the protocol layer: fw_actuator_set_target(&act, mdeg, now_us), ...
 *
 * One tick runs the chain
 *   sensors -> target -> position limits -> speed cap + acceleration limit
 *   (trajectory) -> position/velocity control -> current command ->
 *   current cap (lowered by thermal derating) -> HAL output
 * and the supervision (faults: over-temperature, over-current, sensor
 * failures; limits, among them the following error: see fw_fault.h).
 *
 * Time: now_us is a free-running uint32 microsecond counter that wraps at
 * 2^32 (71.6 min); the core only ever uses differences (now - then, modulo
 * 2^32), so every interval below 35 minutes is measured correctly; now_us
 * must not go backwards (pass one clock to every call). Ticks
 * are expected every FW_CFG_TICK_US; the control loop uses that nominal
 * period, the thermal model and the timeouts use the measured one.
 *
 * Context: the functions of one instance are not re-entrant. Call them all
 * from one context (the control loop: firmware/node's node loop), or
 * serialize them. None calls the HAL from an interrupt by itself.
 * Every setter is O(1); the tick is O(1) (a few hundred float operations;
 * figure in docs/firmware.md).
 *
 * Refusals: every setter returns FW_OK or a negative fw_err_t and leaves
 * the state unchanged on refusal; the last refusal is kept
 * (fw_actuator_last_refusal()). NULL instance or config pointers are broken
 * contracts (FW_ASSERT).
 */
#ifndef FW_ACTUATOR_H
#define FW_ACTUATOR_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_accel.h"
#include "fw_config.h"
#include "fw_ctrl.h"
#include "fw_fault.h"
#include "fw_hal.h"
#include "fw_limits.h"
#include "fw_thermal.h"
#include "fw_torque.h"
#include "fw_traj.h"
#include "fw_types.h"

/* The configuration of one actuator, checked by fw_actuator_init(). Start
 * from fw_actuator_config_default() and change what the board needs. */
typedef struct fw_actuator_cfg {
    uint8_t node_index;          /* 1..9: joints 1-6, fingers 1-3 */
    fw_actuator_type_t type;     /* must match the node index */
    int32_t pos_min_mdeg;        /* within the seed's limits of the node */
    int32_t pos_max_mdeg;
    int32_t speed_cap_mdeg_s;    /* 1 .. type's cap */
    int32_t accel_limit_mdeg_s2; /* 1 .. type's accel_max */
    int32_t current_cap_mA;      /* 0 .. type's cap */
    fw_thermal_params_t thermal;
    fw_ctrl_gains_t gains;
    int32_t following_window_mdeg; /* > stall window, <= 360 deg (finger: 6800) */
    uint32_t following_time_us;
    int32_t stall_window_mdeg;   /* > 0 */
    uint32_t stall_time_us;
    uint32_t cmd_timeout_us;     /* 0 = off, <= FW_CFG_CMD_TIMEOUT_MAX_US */
    int32_t still_speed_mdeg_s;  /* > 0 */
    uint32_t still_time_us;
    int32_t overcurrent_mA;      /* trip level, > current cap of the type */
    uint32_t overcurrent_time_us;
    fw_accel_cal_t accel_cal;
    int32_t torque_offset_mNm;   /* initial zero offset */
    bool torque_zero_check_pose; /* require the seed's zero pose (default on) */
    bool accel_stuck_check;      /* fault a stuck accelerometer (default on; a
                                    simulated sensor must then add >= 1 LSB of
                                    noise, as a real one has) */
} fw_actuator_cfg_t;

/* Counters of runtime anomalies (never reset by the core; they wrap). */
typedef struct fw_actuator_counters {
    uint32_t ticks;
    uint32_t late_ticks;        /* a tick more than 2 periods after the last */
    uint32_t encoder_errors;    /* failed or implausible encoder reads */
    uint32_t current_errors;
    uint32_t temp_errors;
    uint32_t accel_errors;
    uint32_t torque_errors;
    uint32_t targets_clipped;   /* set_target values clipped at a limit */
    uint32_t refusals;          /* setters that refused */
    uint32_t faults_latched;    /* fault bits that went from 0 to 1 */
} fw_actuator_counters_t;

/* The instance. Its fields are the core's; read them through the getters. */
typedef struct fw_actuator {
    fw_actuator_cfg_t cfg;
    const fw_type_params_t *type;
    fw_hal_t hal;
    fw_limits_t limits;
    fw_traj_t traj;
    fw_ctrl_t ctrl;
    fw_thermal_t thermal;
    fw_accel_t accel;
    fw_torque_t torque;
    fw_actuator_counters_t counters;

    int32_t target_mdeg;        /* as commanded */
    int32_t eff_target_mdeg;    /* after the limits */
    int32_t pos_mdeg;           /* measured */
    int32_t prev_pos_mdeg;
    float vel_mdeg_s;           /* estimated (filtered) */
    float vel_alpha;
    float vel_slow_mdeg_s;      /* slower estimate for still / stall (10 Hz) */
    float vel_slow_alpha;
    int32_t current_mA;         /* measured */
    int32_t current_cmd_mA;     /* sent to the HAL */
    int32_t cap_mA;             /* effective current cap of the last tick */

    uint32_t faults;            /* latched FW_FAULT_* */
    uint32_t limits_active;     /* FW_LIMIT_* of the last tick */
    fw_err_t last_refusal;

    uint32_t last_tick_us;
    uint32_t last_cmd_us;
    uint32_t following_since_us;
    uint32_t stall_since_us;
    uint32_t still_since_us;
    uint32_t overcurrent_since_us;
    bool following_over;
    bool stall_over;
    bool still;
    bool overcurrent_over;
    bool saturated;             /* current clipped at the cap last tick */
    bool enabled;
    bool timed_out;             /* command timeout stop in progress/held */
    bool following_hold;        /* following error: stop in progress/held */
    bool started;               /* first tick seen */
    bool holding;               /* reference held back by a stall */
    /* consecutive failed reads per sensor (a sensor fault latches at
     * FW_ACTUATOR_SENSOR_FAIL_TICKS) */
    uint8_t enc_fail;
    uint8_t cur_fail;
    uint8_t temp_fail;
    uint8_t accel_fail;
    uint8_t torque_fail;
} fw_actuator_t;

/* Consecutive failed (or implausible) reads of one sensor that latch its
 * fault; one or two are counted (fw_actuator_counters_t) and ridden out. */
#define FW_ACTUATOR_SENSOR_FAIL_TICKS 3u

/* ---- set-up ------------------------------------------------------------ */

/* Fill cfg with the seed's values and this core's defaults for a node
 * (1..6 joints 1-6, 7..9 fingers 1-3). FW_ERR_INVALID for another index
 * (cfg untouched). */
fw_err_t fw_actuator_config_default(fw_actuator_cfg_t *cfg, uint8_t node_index);

/* Check a configuration without using it: FW_OK or the first refusal
 * (FW_ERR_TOO_HIGH / TOO_LOW / INVALID). */
fw_err_t fw_actuator_config_check(const fw_actuator_cfg_t *cfg);

/* Initialise an instance: checks cfg (refusal: the instance is unusable and
 * must be initialised again), copies cfg and hal, reads the encoder to
 * start the reference where the actuator is (arming "only motion back"
 * when it is outside its limits) and leaves the output disabled. Asserts
 * the HAL's mandatory functions. An encoder read failure latches
 * FW_FAULT_ENCODER (init still returns FW_OK: the state is reportable). */
fw_err_t fw_actuator_init(fw_actuator_t *act, const fw_actuator_cfg_t *cfg, const fw_hal_t *hal,
                          uint32_t now_us);

/* ---- the control tick -------------------------------------------------- */

/* One control tick at now_us: reads the sensors, runs the chain and the
 * supervision, writes the HAL output. Disabled or faulted: the output is 0
 * and the power stage off, the reference follows the measured position. */
void fw_actuator_tick(fw_actuator_t *act, uint32_t now_us);

/* ---- commands (refusal-returning) -------------------------------------- */

/* New position target (mdeg). Refreshes the command timeout and ends the hold
 * of a command timeout or a following error. A target beyond
 * a limit is accepted and clipped (the actuator goes to the limit, stops
 * there, FW_LIMIT_POS_MIN/MAX). Refused: FW_ERR_FAULT while a fault is
 * latched, FW_ERR_AWAY when outside the range and leading further away.
 * While disabled the target is stored, but fw_actuator_enable() replaces it
 * with the measured position (the drive never jumps when powered). */
fw_err_t fw_actuator_set_target(fw_actuator_t *act, int32_t target_mdeg, uint32_t now_us);

/* "Still alive" from the master without a new target (refreshes the
 * command timeout; a held timeout stop stays held until a new target). */
void fw_actuator_command_refresh(fw_actuator_t *act, uint32_t now_us);

/* Controlled stop: the target becomes the point where the reference comes
 * to rest braking at the acceleration limit. Always accepted. */
void fw_actuator_stop(fw_actuator_t *act);

/* Set the position limits to [min, max] within the seed's values (narrowing,
 * or widening back up to the seed's). FW_ERR_TOO_LOW / FW_ERR_TOO_HIGH
 * beyond the seed's values, FW_ERR_INVALID for min >= max, FW_ERR_STATE
 * when the actuator (or where it would stop) is outside the new range while
 * enabled. */
fw_err_t fw_actuator_set_pos_limits(fw_actuator_t *act, int32_t min_mdeg, int32_t max_mdeg);

/* Speed cap (mdeg/s): FW_ERR_TOO_HIGH above the type's cap (the seed's),
 * FW_ERR_TOO_LOW below 1. */
fw_err_t fw_actuator_set_speed_cap(fw_actuator_t *act, int32_t mdeg_s);

/* Acceleration limit (mdeg/s^2): FW_ERR_TOO_HIGH above the type's
 * accel_max, FW_ERR_TOO_LOW below 1. */
fw_err_t fw_actuator_set_accel_limit(fw_actuator_t *act, int32_t mdeg_s2);

/* Current cap (mA): FW_ERR_TOO_HIGH above the type's (the seed's max
 * repetitive current), FW_ERR_TOO_LOW below 0. The derated cap applies on
 * top when lower. */
fw_err_t fw_actuator_set_current_cap(fw_actuator_t *act, int32_t mA);

/* Thermal parameters (fw_thermal_check_params(): nothing above 80 degC). */
fw_err_t fw_actuator_set_thermal_params(fw_actuator_t *act, const fw_thermal_params_t *p);

/* Command timeout (us, 0 = off): FW_ERR_TOO_HIGH above
 * FW_CFG_CMD_TIMEOUT_MAX_US. Refreshes the command time. */
fw_err_t fw_actuator_set_cmd_timeout(fw_actuator_t *act, uint32_t timeout_us, uint32_t now_us);

/* Accelerometer calibration (fw_accel_check_cal()). */
fw_err_t fw_actuator_set_accel_cal(fw_actuator_t *act, const fw_accel_cal_t *cal);

/* Power the output: the reference starts where the actuator is, the target
 * too. FW_ERR_FAULT while a fault is latched. Enabling an enabled drive is
 * FW_OK and changes nothing. */
fw_err_t fw_actuator_enable(fw_actuator_t *act, uint32_t now_us);

/* Output off at once (current 0, power stage off). Always accepted. */
void fw_actuator_disable(fw_actuator_t *act);

/* Clear the latched faults whose cause is gone. FW_OK when all are clear;
 * otherwise the faults that remain stay latched and the reason is returned:
 * FW_ERR_TOO_HOT (not cooled below max - hysteresis), FW_ERR_SENSOR (a
 * sensor still fails). The drive stays disabled: enable it again. */
fw_err_t fw_actuator_fault_reset(fw_actuator_t *act);

/* Zero the torque sensor: store the present reading as offset. Refused:
 * FW_ERR_NO_HAL (no torque sensor), FW_ERR_SENSOR (sensor failed),
 * FW_ERR_MOVING (not still for FW_CFG_STILL_TIME_US, or a motion is
 * commanded), FW_ERR_POSITION (not at the seed's zero pose
 * [*, 180, 180, 0|180, 0|180, 180] within 2 deg, when the pose check is on). */
fw_err_t fw_actuator_zero_torque(fw_actuator_t *act);

/* Calibration (accelerometer calibration, torque offset) to and from the
 * HAL's storage, with a version and CRC. FW_ERR_NO_HAL without storage,
 * FW_ERR_HAL when it fails, FW_ERR_NVM (load) when nothing valid is stored;
 * on a failed load the calibration in use is unchanged. */
fw_err_t fw_actuator_calib_save(fw_actuator_t *act);
fw_err_t fw_actuator_calib_load(fw_actuator_t *act);
/* Drops the stored calibration (its record overwritten with zeros: the next
 * load finds nothing valid, FW_ERR_NVM, and the defaults stay); the
 * calibration in use is unchanged. FW_ERR_NO_HAL, FW_ERR_HAL as for save. */
fw_err_t fw_actuator_calib_clear(fw_actuator_t *act);

/* Tolerance of the torque-zero pose check. */
#define FW_ACTUATOR_ZERO_POSE_TOL_MDEG 2000

/* ---- state (getters; any context that owns the instance, O(1)) --------- */

/* The getters the protocol layer reads every tick are inline (no call:
 * the node tick's budget, docs/firmware.md); the others are functions. */
static inline int32_t fw_actuator_position_mdeg(const fw_actuator_t *act) /* measured */
{
    return act->pos_mdeg;
}
static inline int32_t fw_actuator_velocity_mdeg_s(const fw_actuator_t *act) /* estimated */
{
    return fw_round_i32(act->vel_mdeg_s);
}
static inline int32_t fw_actuator_reference_mdeg(const fw_actuator_t *act) /* trajectory */
{
    return act->traj.pos_mdeg;
}
int32_t fw_actuator_ref_velocity_mdeg_s(const fw_actuator_t *act);
static inline int32_t fw_actuator_target_mdeg(const fw_actuator_t *act) /* as commanded */
{
    return act->target_mdeg;
}
/* after the limits */
static inline int32_t fw_actuator_effective_target_mdeg(const fw_actuator_t *act)
{
    return act->eff_target_mdeg;
}
/* Enabled, and the reference at rest on the effective target (the position
 * may still be settling: compare fw_actuator_position_mdeg() with a window
 * for CiA 402 "target reached"). */
static inline bool fw_actuator_target_reached(const fw_actuator_t *act)
{
    return act->enabled && act->traj.vel_mdeg_s == 0.0f && act->traj.frac_mdeg == 0.0f &&
           act->traj.pos_mdeg == act->eff_target_mdeg;
}
static inline int32_t fw_actuator_current_mA(const fw_actuator_t *act) /* measured */
{
    return act->current_mA;
}
int32_t fw_actuator_current_cmd_mA(const fw_actuator_t *act);  /* to the HAL */
int32_t fw_actuator_current_cap_mA(const fw_actuator_t *act);  /* effective cap */
/* type cap x derating */
static inline int32_t fw_actuator_derated_cap_mA(const fw_actuator_t *act)
{
    return fw_round_i32((float)act->type->current_cap_mA * act->thermal.factor);
}
uint16_t fw_actuator_derating_permille(const fw_actuator_t *act); /* 1000 = none */
static inline int32_t fw_actuator_torque_mNm(const fw_actuator_t *act)
{
    return fw_torque_mNm(&act->torque);
}
int16_t fw_actuator_temperature_dC(const fw_actuator_t *act);  /* sensor */
static inline int16_t fw_actuator_winding_temp_dC(const fw_actuator_t *act) /* estimate */
{
    return (int16_t)fw_round_i32(act->thermal.winding_dC);
}
static inline void fw_actuator_accel_mm_s2(const fw_actuator_t *act, int32_t out[3])
{
    fw_accel_read_mm_s2(&act->accel, out);
}
static inline uint32_t fw_actuator_limits(const fw_actuator_t *act) /* FW_LIMIT_* */
{
    return act->limits_active;
}
static inline uint32_t fw_actuator_faults(const fw_actuator_t *act) /* FW_FAULT_* */
{
    return act->faults;
}
static inline bool fw_actuator_is_enabled(const fw_actuator_t *act) { return act->enabled; }
bool fw_actuator_is_still(const fw_actuator_t *act);
fw_err_t fw_actuator_last_refusal(const fw_actuator_t *act);
int32_t fw_actuator_speed_cap_mdeg_s(const fw_actuator_t *act);
int32_t fw_actuator_accel_limit_mdeg_s2(const fw_actuator_t *act);
static inline void fw_actuator_pos_limits(const fw_actuator_t *act, int32_t *min_mdeg,
                                          int32_t *max_mdeg)
{
    *min_mdeg = act->limits.min_mdeg;
    *max_mdeg = act->limits.max_mdeg;
}
uint32_t fw_actuator_cmd_timeout_us(const fw_actuator_t *act);
const fw_thermal_params_t *fw_actuator_thermal_params(const fw_actuator_t *act);
const fw_accel_cal_t *fw_actuator_accel_cal(const fw_actuator_t *act);
int32_t fw_actuator_torque_offset_mNm(const fw_actuator_t *act);
const fw_actuator_cfg_t *fw_actuator_config(const fw_actuator_t *act);
const fw_actuator_counters_t *fw_actuator_counters(const fw_actuator_t *act);

#endif /* FW_ACTUATOR_H */
