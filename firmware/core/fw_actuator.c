/*
 * fw_actuator.c -- one actuator: configuration, the control tick, the
 * commands and the supervision (faults and limits).
 */
#include "fw_actuator.h"

#include <stddef.h>

#include "fw_crc.h"

/* nominal control period */
#define DT_S (1.0f / (float)FW_CFG_TICK_HZ)
/* cut-off of the velocity estimate (Hz) */
#define VEL_LPF_HZ 100.0f
/* cut-off of the slow estimate used to tell "still" and "stalled" */
#define VEL_SLOW_LPF_HZ 10.0f
/* longest step the thermal model takes at once (a late tick) */
#define THERMAL_DT_MAX_US 1000000u
/* bounds of the supervision times */
#define SUPERVISION_TIME_MAX_US 10000000u
/* calibration record in storage */
#define CALIB_MAGIC 0x31435746u /* "FWC1" */
#define CALIB_VERSION 1u
#define CALIB_LEN 40u

static float absf(float x) { return x < 0.0f ? -x : x; }

static int32_t round_i32(float x) { return fw_round_i32(x); }

static int32_t abs_i32(int32_t x)
{
    return x < 0 ? (x == INT32_MIN ? INT32_MAX : -x) : x;
}

static fw_err_t refuse(fw_actuator_t *act, fw_err_t err)
{
    if (err != FW_OK) {
        act->last_refusal = err;
        act->counters.refusals++;
    }
    return err;
}

static void output_off(fw_actuator_t *act)
{
    act->current_cmd_mA = 0;
    act->hal.output_set(act->hal.ctx, 0);
    act->hal.output_enable(act->hal.ctx, false);
}

/* Leave the enabled state: the reference rests where the actuator is. */
static void go_passive(fw_actuator_t *act)
{
    act->enabled = false;
    act->timed_out = false;
    act->following_hold = false;
    act->holding = false;
    act->saturated = false;
    act->following_over = false;
    act->stall_over = false;
    output_off(act);
    fw_traj_init(&act->traj, act->pos_mdeg);
    fw_ctrl_reset(&act->ctrl);
}

/* Latch faults: output off at once, stays off until a fault reset. */
static void latch(fw_actuator_t *act, uint32_t bits)
{
    const uint32_t fresh = bits & ~act->faults & FW_FAULT_ALL;
    if (fresh == 0u) {
        return;
    }
    for (uint32_t m = fresh; m != 0u; m &= m - 1u) {
        act->counters.faults_latched++;
    }
    act->faults |= fresh;
    if ((fresh & FW_FAULT_TORQUE_SENSOR) != 0u) {
        fw_torque_fail(&act->torque);
    }
    go_passive(act);
}

static bool time_reached(uint32_t now_us, uint32_t since_us, uint32_t span_us)
{
    return (uint32_t)(now_us - since_us) >= span_us;
}

/* ---- configuration ------------------------------------------------------ */

fw_err_t fw_actuator_config_default(fw_actuator_cfg_t *cfg, uint8_t node_index)
{
    FW_ASSERT(cfg != NULL);
    fw_actuator_type_t type;
    int32_t min_mdeg;
    int32_t max_mdeg;
    if (fw_config_node_type(node_index, &type) != FW_OK ||
        fw_config_seed_limits(node_index, &min_mdeg, &max_mdeg) != FW_OK) {
        return FW_ERR_INVALID;
    }
    const fw_type_params_t *tp = fw_config_type_params(type);
    *cfg = (fw_actuator_cfg_t){0};
    cfg->node_index = node_index;
    cfg->type = type;
    cfg->pos_min_mdeg = min_mdeg;
    cfg->pos_max_mdeg = max_mdeg;
    cfg->speed_cap_mdeg_s = tp->speed_cap_mdeg_s;
    cfg->accel_limit_mdeg_s2 = tp->accel_default_mdeg_s2;
    cfg->current_cap_mA = tp->current_cap_mA;
    fw_thermal_default_params(&cfg->thermal);
    cfg->gains.kp_pos_1_s = tp->kp_pos_1_s;
    cfg->gains.kv_mA_per_mdeg_s = tp->kv_mA_per_mdeg_s;
    cfg->gains.ki_mA_per_mdeg = tp->ki_mA_per_mdeg;
    cfg->gains.kff_mA_per_mdeg_s2 = tp->kff_mA_per_mdeg_s2;
    cfg->following_window_mdeg = tp->following_window_mdeg;
    cfg->following_time_us = FW_CFG_FOLLOWING_TIME_US;
    cfg->stall_window_mdeg = tp->stall_window_mdeg;
    cfg->stall_time_us = FW_CFG_STALL_TIME_US;
    cfg->cmd_timeout_us = FW_CFG_CMD_TIMEOUT_US;
    cfg->still_speed_mdeg_s = tp->still_speed_mdeg_s;
    cfg->still_time_us = FW_CFG_STILL_TIME_US;
    cfg->overcurrent_mA = tp->current_cap_mA * FW_CFG_OVERCURRENT_PCT / 100;
    cfg->overcurrent_time_us = FW_CFG_OVERCURRENT_TIME_US;
    fw_accel_cal_identity(&cfg->accel_cal);
    cfg->torque_offset_mNm = 0;
    cfg->torque_zero_check_pose = true;
    cfg->accel_stuck_check = true;
    return FW_OK;
}

/* value within [lo, hi]: FW_OK, else which side */
static fw_err_t in_range(int64_t v, int64_t lo, int64_t hi)
{
    if (v > hi) {
        return FW_ERR_TOO_HIGH;
    }
    if (v < lo) {
        return FW_ERR_TOO_LOW;
    }
    return FW_OK;
}

fw_err_t fw_actuator_config_check(const fw_actuator_cfg_t *cfg)
{
    FW_ASSERT(cfg != NULL);
    fw_actuator_type_t type;
    int32_t smin;
    int32_t smax;
    if (fw_config_node_type(cfg->node_index, &type) != FW_OK || type != cfg->type ||
        fw_config_seed_limits(cfg->node_index, &smin, &smax) != FW_OK) {
        return FW_ERR_INVALID;
    }
    const fw_type_params_t *tp = fw_config_type_params(type);
    fw_err_t e;
    if (cfg->pos_min_mdeg < smin) {
        return FW_ERR_TOO_LOW;
    }
    if (cfg->pos_max_mdeg > smax) {
        return FW_ERR_TOO_HIGH;
    }
    if (cfg->pos_min_mdeg >= cfg->pos_max_mdeg) {
        return FW_ERR_INVALID;
    }
    if ((e = in_range(cfg->speed_cap_mdeg_s, 1, tp->speed_cap_mdeg_s)) != FW_OK ||
        (e = in_range(cfg->accel_limit_mdeg_s2, 1, tp->accel_max_mdeg_s2)) != FW_OK ||
        (e = in_range(cfg->current_cap_mA, 0, tp->current_cap_mA)) != FW_OK ||
        (e = fw_thermal_check_params(&cfg->thermal)) != FW_OK ||
        (e = fw_ctrl_check_gains(&cfg->gains)) != FW_OK ||
        (e = in_range(cfg->stall_window_mdeg, 1, tp->following_window_mdeg)) != FW_OK ||
        (e = in_range(cfg->following_window_mdeg, cfg->stall_window_mdeg + 1,
                      type == FW_TYPE_FINGER ? FW_FINGER_TRAVEL_MDEG : 360000)) != FW_OK ||
        (e = in_range(cfg->following_time_us, 0, SUPERVISION_TIME_MAX_US)) != FW_OK ||
        (e = in_range(cfg->stall_time_us, 1000, SUPERVISION_TIME_MAX_US)) != FW_OK ||
        (e = in_range(cfg->cmd_timeout_us, 0, FW_CFG_CMD_TIMEOUT_MAX_US)) != FW_OK ||
        (e = in_range(cfg->still_speed_mdeg_s, 1, tp->speed_cap_mdeg_s)) != FW_OK ||
        (e = in_range(cfg->still_time_us, 1000, SUPERVISION_TIME_MAX_US)) != FW_OK ||
        (e = in_range(cfg->overcurrent_mA, (int64_t)tp->current_cap_mA + 1,
                      (int64_t)tp->current_cap_mA * 4)) != FW_OK ||
        (e = in_range(cfg->overcurrent_time_us, 0, 1000000)) != FW_OK ||
        (e = fw_accel_check_cal(&cfg->accel_cal)) != FW_OK ||
        (e = in_range(cfg->torque_offset_mNm, -(int64_t)tp->torque_range_mNm,
                      tp->torque_range_mNm)) != FW_OK) {
        return e;
    }
    return FW_OK;
}

fw_err_t fw_actuator_init(fw_actuator_t *act, const fw_actuator_cfg_t *cfg, const fw_hal_t *hal,
                          uint32_t now_us)
{
    FW_ASSERT(act != NULL && cfg != NULL && hal != NULL);
    FW_ASSERT(hal->encoder_read != NULL && hal->current_read != NULL);
    FW_ASSERT(hal->output_set != NULL && hal->output_enable != NULL);
    const fw_err_t err = fw_actuator_config_check(cfg);
    if (err != FW_OK) {
        return err;
    }
    *act = (fw_actuator_t){0};
    act->cfg = *cfg;
    act->type = fw_config_type_params(cfg->type);
    act->hal = *hal;
    act->last_refusal = FW_OK;
    act->vel_alpha = DT_S / (1.0f / (6.28318531f * VEL_LPF_HZ) + DT_S);
    act->vel_slow_alpha = DT_S / (1.0f / (6.28318531f * VEL_SLOW_LPF_HZ) + DT_S);
    act->cap_mA = cfg->current_cap_mA;
    act->last_tick_us = now_us;
    act->last_cmd_us = now_us;
    output_off(act);

    uint32_t pending = 0u;
    int32_t pos = 0;
    if (hal->encoder_read(hal->ctx, &pos) != FW_OK) {
        pending |= FW_FAULT_ENCODER;
        act->counters.encoder_errors++;
        act->enc_fail = FW_ACTUATOR_SENSOR_FAIL_TICKS;
        pos = 0;
    }
    act->pos_mdeg = pos;
    act->prev_pos_mdeg = pos;
    act->target_mdeg = pos;
    act->eff_target_mdeg = pos;
    int32_t smin;
    int32_t smax;
    (void)fw_config_seed_limits(cfg->node_index, &smin, &smax);
    fw_limits_init(&act->limits, smin, smax, pos);
    (void)fw_limits_set(&act->limits, cfg->pos_min_mdeg, cfg->pos_max_mdeg, pos);
    fw_traj_init(&act->traj, pos);
    fw_ctrl_reset(&act->ctrl);

    int16_t temp = cfg->thermal.ambient_dC;
    if (hal->temperature_read != NULL) {
        int16_t t = 0;
        if (hal->temperature_read(hal->ctx, &t) == FW_OK && t >= FW_THERMAL_SENSOR_MIN_DC &&
            t <= FW_THERMAL_SENSOR_MAX_DC) {
            temp = t;
        } else {
            act->counters.temp_errors++;
            act->temp_fail = 1u;
        }
    }
    fw_thermal_init(&act->thermal, &cfg->thermal, temp);
    fw_accel_init(&act->accel, &cfg->accel_cal, (uint32_t)FW_CFG_TICK_HZ);
    fw_torque_init(&act->torque, cfg->torque_offset_mNm, act->type->torque_range_mNm,
                   (uint32_t)FW_CFG_TICK_HZ);
    latch(act, pending);
    return FW_OK;
}

/* ---- the tick ------------------------------------------------------------ */

/* One sensor read result into its consecutive-failure counter; true when
 * the sensor's fault is due. */
static bool sensor_failed(uint8_t *fails, uint32_t *counter, bool ok)
{
    if (ok) {
        *fails = 0u;
        return false;
    }
    (*counter)++;
    if (*fails < 255u) {
        (*fails)++;
    }
    return *fails >= FW_ACTUATOR_SENSOR_FAIL_TICKS;
}

/* encoder: a failed read, or a jump no motion could make; the velocity
 * estimates */
static uint32_t read_encoder(fw_actuator_t *act, uint32_t dt_us)
{
    const fw_hal_t *h = &act->hal;
    int32_t p = 0;
    bool ok = h->encoder_read(h->ctx, &p) == FW_OK;
    const float dt_s = (float)dt_us * 1.0e-6f;
    /* the largest step a motion makes in dt: 20 times the speed cap, and noise */
    const float max_step = 20.0f * (float)act->type->speed_cap_mdeg_s * dt_s + 100.0f;
    float step = (float)fw_sub_sat_i32(p, act->pos_mdeg);
    const bool checked = (act->faults & FW_FAULT_ENCODER) == 0u;
    if (ok && checked) {
        ok = absf(step) <= max_step;
    }
    const uint32_t faults =
        sensor_failed(&act->enc_fail, &act->counters.encoder_errors, ok) ? FW_FAULT_ENCODER : 0u;
    if (ok) {
        act->prev_pos_mdeg = act->pos_mdeg;
        act->pos_mdeg = p;
        /* With the encoder fault latched every read is taken unchecked (the
         * position followed): its velocity no more than the largest step, or
         * a jump of the encoder would make an estimate past any range (past
         * int32 in 0x606C: a conversion undefined in C). */
        if (!checked) {
            step = step > max_step ? max_step : (step < -max_step ? -max_step : step);
        }
        const float dt = dt_us > 0u ? dt_s : DT_S;
        const float v_raw = step / dt;
        act->vel_mdeg_s += act->vel_alpha * (v_raw - act->vel_mdeg_s);
        act->vel_slow_mdeg_s += act->vel_slow_alpha * (v_raw - act->vel_slow_mdeg_s);
    }
    return faults;
}

/* temperature and the thermal model */
static uint32_t read_temperature(fw_actuator_t *act, uint32_t dt_us)
{
    const fw_hal_t *h = &act->hal;
    uint32_t faults = 0u;
    int16_t t = act->thermal.sensor_dC;
    if (h->temperature_read != NULL) {
        int16_t r = 0;
        const bool ok = h->temperature_read(h->ctx, &r) == FW_OK &&
                        r >= FW_THERMAL_SENSOR_MIN_DC && r <= FW_THERMAL_SENSOR_MAX_DC;
        if (sensor_failed(&act->temp_fail, &act->counters.temp_errors, ok)) {
            faults |= FW_FAULT_TEMP_SENSOR;
        }
        if (ok) {
            t = r;
        }
    } else {
        t = act->thermal.p.ambient_dC;
    }
    fw_thermal_update(&act->thermal, t, act->current_mA,
                      dt_us > THERMAL_DT_MAX_US ? THERMAL_DT_MAX_US : dt_us);
    if (act->thermal.over_temp) {
        faults |= FW_FAULT_OVER_TEMP;
    }
    return faults;
}

/* the accelerometer and the torque sensor, where fitted */
static uint32_t read_accel_torque(fw_actuator_t *act)
{
    const fw_hal_t *h = &act->hal;
    uint32_t faults = 0u;
    if (h->accel_read != NULL) {
        int16_t raw[3] = {0, 0, 0};
        const bool ok = h->accel_read(h->ctx, raw) == FW_OK;
        if (sensor_failed(&act->accel_fail, &act->counters.accel_errors, ok)) {
            faults |= FW_FAULT_ACCEL;
        }
        const uint32_t bad =
            act->cfg.accel_stuck_check ? (FW_ACCEL_STUCK | FW_ACCEL_SATURATED) : FW_ACCEL_SATURATED;
        if (ok && (fw_accel_update(&act->accel, raw) & bad) != 0u) {
            faults |= FW_FAULT_ACCEL;
        }
    }
    if (h->torque_read != NULL) {
        int32_t tq = 0;
        const bool ok = h->torque_read(h->ctx, &tq) == FW_OK && fw_torque_update(&act->torque, tq);
        if (sensor_failed(&act->torque_fail, &act->counters.torque_errors, ok)) {
            faults |= FW_FAULT_TORQUE_SENSOR;
        }
    }
    return faults;
}

/* over-current on the measured current, for overcurrent_time */
static uint32_t check_overcurrent(fw_actuator_t *act, uint32_t now_us)
{
    if (abs_i32(act->current_mA) <= act->cfg.overcurrent_mA) {
        act->overcurrent_over = false;
        return 0u;
    }
    if (!act->overcurrent_over) {
        act->overcurrent_over = true;
        act->overcurrent_since_us = now_us;
    }
    return time_reached(now_us, act->overcurrent_since_us, act->cfg.overcurrent_time_us)
               ? FW_FAULT_OVER_CURRENT
               : 0u;
}

static uint32_t read_sensors(fw_actuator_t *act, uint32_t now_us, uint32_t dt_us)
{
    const fw_hal_t *h = &act->hal;
    uint32_t faults = read_encoder(act, dt_us);

    int32_t i = 0;
    const bool ok = h->current_read(h->ctx, &i) == FW_OK;
    if (sensor_failed(&act->cur_fail, &act->counters.current_errors, ok)) {
        faults |= FW_FAULT_CURRENT_SENSOR;
    }
    if (ok) {
        act->current_mA = i;
    }
    faults |= read_temperature(act, dt_us);
    faults |= read_accel_torque(act);
    faults |= check_overcurrent(act, now_us);
    return faults;
}

/* still: slow, and (enabled) a reference at rest, for still_time */
static void track_still(fw_actuator_t *act, uint32_t now_us)
{
    const bool slow = absf(act->vel_slow_mdeg_s) < (float)act->cfg.still_speed_mdeg_s &&
                      (!act->enabled || act->traj.vel_mdeg_s == 0.0f);
    if (!slow) {
        act->still = false;
        act->still_since_us = now_us;
        return;
    }
    if (time_reached(now_us, act->still_since_us, act->cfg.still_time_us)) {
        act->still = true;
    }
}

static bool limits_outside_ratchet(const fw_limits_t *l)
{
    return l->hi_mdeg > l->max_mdeg || l->lo_mdeg < l->min_mdeg;
}

/* Passive: no current, the reference follows the actuator. */
static void tick_passive(fw_actuator_t *act, uint32_t lim, uint32_t now_us)
{
    act->current_cmd_mA = 0;
    act->hal.output_set(act->hal.ctx, 0);
    fw_traj_init(&act->traj, act->pos_mdeg);
    (void)fw_limits_set(&act->limits, act->limits.min_mdeg, act->limits.max_mdeg, act->pos_mdeg);
    if (limits_outside_ratchet(&act->limits)) {
        lim |= FW_LIMIT_OUTSIDE;
    }
    act->saturated = false;
    track_still(act, now_us);
    act->limits_active = lim;
}

/* The reference's step: position limits (the ratchet follows the reference
 * back in), then the trajectory within the speed cap and the acceleration
 * limit; a saturated drive that cannot follow does not run its reference
 * further away (stall). The limit bits it met. */
static uint32_t step_reference(fw_actuator_t *act, float vmax, float amax)
{
    uint32_t lim = 0u;
    fw_limits_track(&act->limits,
                    act->traj.frac_mdeg > 0.0f ? act->traj.pos_mdeg + 1 : act->traj.pos_mdeg);
    if (limits_outside_ratchet(&act->limits)) {
        lim |= FW_LIMIT_OUTSIDE;
    }
    const uint32_t clip = fw_limits_clamp(&act->limits, act->target_mdeg, &act->eff_target_mdeg);
    lim |= clip;
    const bool at_limit = clip != 0u || act->eff_target_mdeg == act->limits.hi_mdeg ||
                          act->eff_target_mdeg == act->limits.lo_mdeg;

    const float err_before = fw_traj_offset_from(&act->traj, act->pos_mdeg);
    const fw_traj_t before = act->traj;
    const uint32_t tf = fw_traj_step_bounded(&act->traj, act->eff_target_mdeg, vmax, amax, DT_S,
                                             at_limit);
    const float err_after = fw_traj_offset_from(&act->traj, act->pos_mdeg);
    act->holding = false;
    if (act->saturated && absf(err_after) > (float)act->cfg.stall_window_mdeg &&
        absf(err_after) >= absf(err_before) &&
        ((err_after > 0.0f) == (act->current_cmd_mA > 0))) {
        act->traj = before;
        fw_traj_hold(&act->traj);
        act->holding = true;
    }
    /* last guard: the reference never leaves the effective range */
    if (act->traj.pos_mdeg > act->limits.hi_mdeg ||
        (act->traj.pos_mdeg == act->limits.hi_mdeg && act->traj.frac_mdeg > 0.0f)) {
        fw_traj_init(&act->traj, act->limits.hi_mdeg);
    } else if (act->traj.pos_mdeg < act->limits.lo_mdeg) {
        fw_traj_init(&act->traj, act->limits.lo_mdeg);
    }
    if ((tf & FW_TRAJ_AT_SPEED_CAP) != 0u && !act->holding) {
        lim |= FW_LIMIT_SPEED;
    }
    return lim;
}

/* Following error: the drive cannot follow its reference (a load above the
 * cap, a push). Output off would drop a joint under gravity: a controlled
 * stop instead, then hold, powered, until a new target (docs/decisions.md). */
static uint32_t check_following(fw_actuator_t *act, float err, float amax, uint32_t now_us)
{
    if (absf(err) > (float)act->cfg.following_window_mdeg) {
        if (!act->following_over) {
            act->following_over = true;
            act->following_since_us = now_us;
        }
        if (!act->following_hold &&
            time_reached(now_us, act->following_since_us, act->cfg.following_time_us)) {
            act->following_hold = true;
            act->target_mdeg = fw_traj_stop_point(&act->traj, amax);
        }
    } else {
        act->following_over = false;
    }
    return act->following_hold ? FW_LIMIT_FOLLOWING : 0u;
}

/* Position/velocity control -> current command within the cap (the caller
 * sets the output to it); stall at the cap, not moving, for stall_time. The
 * limit bits. */
static uint32_t control_output(fw_actuator_t *act, float err, uint32_t now_us)
{
    uint32_t lim = 0u;
    float i_mA = 0.0f;
    const bool clipped =
        fw_ctrl_step(&act->ctrl, &act->cfg.gains, err, act->traj.vel_mdeg_s, act->traj.acc_mdeg_s2,
                     act->vel_mdeg_s, (float)act->cap_mA, DT_S, &i_mA);
    int32_t cmd = round_i32(i_mA);
    if (cmd > act->cap_mA) {
        cmd = act->cap_mA;
    } else if (cmd < -act->cap_mA) {
        cmd = -act->cap_mA;
    }
    act->current_cmd_mA = cmd;
    act->saturated = clipped;
    if (clipped) {
        lim |= FW_LIMIT_CURRENT;
    }
    if (clipped && absf(act->vel_slow_mdeg_s) < (float)act->cfg.still_speed_mdeg_s) {
        if (!act->stall_over) {
            act->stall_over = true;
            act->stall_since_us = now_us;
        }
        if (time_reached(now_us, act->stall_since_us, act->cfg.stall_time_us)) {
            lim |= FW_LIMIT_STALL;
        }
    } else {
        act->stall_over = false;
    }
    return lim;
}

void fw_actuator_tick(fw_actuator_t *act, uint32_t now_us)
{
    FW_ASSERT(act != NULL);
    uint32_t dt_us = FW_CFG_TICK_US;
    if (act->started) {
        dt_us = now_us - act->last_tick_us;
        if (dt_us > 2u * FW_CFG_TICK_US) {
            act->counters.late_ticks++;
        }
    }
    act->started = true;
    act->last_tick_us = now_us;
    act->counters.ticks++;

    /* sensors, thermal model, over-current: faults latch here */
    const uint32_t sensed = read_sensors(act, now_us, dt_us);
    if ((sensed & ~act->faults & FW_FAULT_ALL) != 0u) {
        latch(act, sensed);   /* (latch() itself does nothing without a fresh bit) */
    }

    /* the current cap: the configured one, or the derated one when lower */
    uint32_t lim = 0u;
    if (act->thermal.factor < 1.0f) {
        lim |= FW_LIMIT_DERATING;
    }
    const int32_t derated = fw_actuator_derated_cap_mA(act);
    act->cap_mA = derated < act->cfg.current_cap_mA ? derated : act->cfg.current_cap_mA;

    if (!act->enabled) {
        tick_passive(act, lim, now_us);
        return;
    }

    const float amax = (float)act->cfg.accel_limit_mdeg_s2;
    const float vmax = (float)act->cfg.speed_cap_mdeg_s;

    /* command timeout: a controlled stop, then hold */
    if (act->cfg.cmd_timeout_us != 0u && !act->timed_out &&
        time_reached(now_us, act->last_cmd_us, act->cfg.cmd_timeout_us)) {
        act->timed_out = true;
        act->target_mdeg = fw_traj_stop_point(&act->traj, amax);
    }
    if (act->timed_out) {
        lim |= FW_LIMIT_CMD_TIMEOUT;
    }
    lim |= step_reference(act, vmax, amax);
    const float err = fw_traj_offset_from(&act->traj, act->pos_mdeg);
    lim |= check_following(act, err, amax, now_us);
    lim |= control_output(act, err, now_us);
    track_still(act, now_us);
    act->limits_active = lim;
    act->hal.output_set(act->hal.ctx, act->current_cmd_mA);
}

/* ---- commands ------------------------------------------------------------ */

/* where the actuator's commanded motion is: the reference when enabled */
static int32_t ref_pos(const fw_actuator_t *act)
{
    return act->enabled ? act->traj.pos_mdeg : act->pos_mdeg;
}

fw_err_t fw_actuator_set_target(fw_actuator_t *act, int32_t target_mdeg, uint32_t now_us)
{
    FW_ASSERT(act != NULL);
    if (act->faults != 0u) {
        return refuse(act, FW_ERR_FAULT);
    }
    const fw_err_t e = fw_limits_check_target(&act->limits, target_mdeg, ref_pos(act));
    if (e != FW_OK) {
        return refuse(act, e);
    }
    int32_t clipped;
    if (fw_limits_clamp(&act->limits, target_mdeg, &clipped) != 0u) {
        act->counters.targets_clipped++;
    }
    act->target_mdeg = target_mdeg;
    act->last_cmd_us = now_us;
    act->timed_out = false;
    if (act->following_hold) {
        act->following_hold = false;
        act->following_over = false;   /* a fresh following time from here */
    }
    return FW_OK;
}

void fw_actuator_command_refresh(fw_actuator_t *act, uint32_t now_us)
{
    FW_ASSERT(act != NULL);
    act->last_cmd_us = now_us;
}

void fw_actuator_stop(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    act->target_mdeg = act->enabled
                           ? fw_traj_stop_point(&act->traj, (float)act->cfg.accel_limit_mdeg_s2)
                           : act->pos_mdeg;
}

fw_err_t fw_actuator_set_pos_limits(fw_actuator_t *act, int32_t min_mdeg, int32_t max_mdeg)
{
    FW_ASSERT(act != NULL);
    fw_limits_t next = act->limits;
    const fw_err_t e = fw_limits_set(&next, min_mdeg, max_mdeg, ref_pos(act));
    if (e != FW_OK) {
        return refuse(act, e);
    }
    if (act->enabled) {
        const int32_t stop = fw_traj_stop_point(&act->traj, (float)act->cfg.accel_limit_mdeg_s2);
        const int32_t ref = act->traj.pos_mdeg;
        if (ref < min_mdeg || ref > max_mdeg || stop < min_mdeg || stop > max_mdeg ||
            act->pos_mdeg < min_mdeg || act->pos_mdeg > max_mdeg) {
            return refuse(act, FW_ERR_STATE);
        }
    }
    act->limits = next;
    act->cfg.pos_min_mdeg = min_mdeg;
    act->cfg.pos_max_mdeg = max_mdeg;
    return FW_OK;
}

fw_err_t fw_actuator_set_speed_cap(fw_actuator_t *act, int32_t mdeg_s)
{
    FW_ASSERT(act != NULL);
    const fw_err_t e = in_range(mdeg_s, 1, act->type->speed_cap_mdeg_s);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.speed_cap_mdeg_s = mdeg_s;
    return FW_OK;
}

fw_err_t fw_actuator_set_accel_limit(fw_actuator_t *act, int32_t mdeg_s2)
{
    FW_ASSERT(act != NULL);
    const fw_err_t e = in_range(mdeg_s2, 1, act->type->accel_max_mdeg_s2);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.accel_limit_mdeg_s2 = mdeg_s2;
    return FW_OK;
}

fw_err_t fw_actuator_set_current_cap(fw_actuator_t *act, int32_t mA)
{
    FW_ASSERT(act != NULL);
    const fw_err_t e = in_range(mA, 0, act->type->current_cap_mA);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.current_cap_mA = mA;
    return FW_OK;
}

fw_err_t fw_actuator_set_thermal_params(fw_actuator_t *act, const fw_thermal_params_t *p)
{
    FW_ASSERT(act != NULL && p != NULL);
    const fw_err_t e = fw_thermal_set_params(&act->thermal, p);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.thermal = *p;
    return FW_OK;
}

fw_err_t fw_actuator_set_cmd_timeout(fw_actuator_t *act, uint32_t timeout_us, uint32_t now_us)
{
    FW_ASSERT(act != NULL);
    if (timeout_us > FW_CFG_CMD_TIMEOUT_MAX_US) {
        return refuse(act, FW_ERR_TOO_HIGH);
    }
    act->cfg.cmd_timeout_us = timeout_us;
    act->last_cmd_us = now_us;
    return FW_OK;
}

fw_err_t fw_actuator_set_accel_cal(fw_actuator_t *act, const fw_accel_cal_t *cal)
{
    FW_ASSERT(act != NULL && cal != NULL);
    const fw_err_t e = fw_accel_set_cal(&act->accel, cal);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.accel_cal = *cal;
    return FW_OK;
}

fw_err_t fw_actuator_enable(fw_actuator_t *act, uint32_t now_us)
{
    FW_ASSERT(act != NULL);
    if (act->faults != 0u) {
        return refuse(act, FW_ERR_FAULT);
    }
    if (act->enabled) {
        return FW_OK;
    }
    fw_traj_init(&act->traj, act->pos_mdeg);
    fw_ctrl_reset(&act->ctrl);
    (void)fw_limits_set(&act->limits, act->limits.min_mdeg, act->limits.max_mdeg, act->pos_mdeg);
    act->target_mdeg = act->pos_mdeg;
    act->eff_target_mdeg = act->pos_mdeg;
    act->last_cmd_us = now_us;
    act->timed_out = false;
    act->following_hold = false;
    act->holding = false;
    act->saturated = false;
    act->following_over = false;
    act->stall_over = false;
    act->still = false;
    act->still_since_us = now_us;
    act->current_cmd_mA = 0;
    act->enabled = true;
    act->hal.output_set(act->hal.ctx, 0);
    act->hal.output_enable(act->hal.ctx, true);
    return FW_OK;
}

void fw_actuator_disable(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    go_passive(act);
}

fw_err_t fw_actuator_fault_reset(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    uint32_t f = act->faults;
    fw_err_t why = FW_OK;
    if ((f & FW_FAULT_OVER_TEMP) != 0u) {
        if (fw_thermal_cooled(&act->thermal) && !act->thermal.over_temp) {
            f &= ~FW_FAULT_OVER_TEMP;
        } else {
            why = FW_ERR_TOO_HOT;
        }
    }
    struct {
        uint32_t bit;
        uint8_t fails;
    } const sensors[] = {
        {FW_FAULT_ENCODER, act->enc_fail},
        {FW_FAULT_CURRENT_SENSOR, act->cur_fail},
        {FW_FAULT_TEMP_SENSOR, act->temp_fail},
        {FW_FAULT_ACCEL, act->accel_fail},
        {FW_FAULT_TORQUE_SENSOR, act->torque_fail},
    };
    for (size_t k = 0; k < sizeof(sensors) / sizeof(sensors[0]); k++) {
        if ((f & sensors[k].bit) == 0u) {
            continue;
        }
        if (sensors[k].fails == 0u) {
            f &= ~sensors[k].bit;
        } else if (why == FW_OK) {
            why = FW_ERR_SENSOR;
        }
    }
    if ((act->faults & FW_FAULT_ACCEL) != 0u && (f & FW_FAULT_ACCEL) == 0u) {
        fw_accel_clear(&act->accel); /* re-armed; a stuck sensor latches again */
    }
    if ((act->faults & FW_FAULT_TORQUE_SENSOR) != 0u && (f & FW_FAULT_TORQUE_SENSOR) == 0u) {
        fw_torque_clear(&act->torque);
    }
    if ((f & FW_FAULT_OVER_CURRENT) != 0u) {
        if (!act->overcurrent_over) {
            f &= ~FW_FAULT_OVER_CURRENT;
        } else if (why == FW_OK) {
            why = FW_ERR_STATE;
        }
    }
    act->faults = f;
    return refuse(act, why);
}

/* angle difference folded into (-180, 180] deg */
static int32_t fold_mdeg(int32_t d)
{
    int32_t m = d % 360000;
    if (m > 180000) {
        m -= 360000;
    } else if (m <= -180000) {
        m += 360000;
    }
    return m;
}

fw_err_t fw_actuator_zero_torque(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    if (act->hal.torque_read == NULL) {
        return refuse(act, FW_ERR_NO_HAL);
    }
    if ((act->faults & FW_FAULT_TORQUE_SENSOR) != 0u || act->torque.failed ||
        !act->torque.primed) {
        return refuse(act, FW_ERR_SENSOR);
    }
    if (!act->still ||
        (act->enabled && (act->traj.vel_mdeg_s != 0.0f ||
                          act->eff_target_mdeg != act->traj.pos_mdeg))) {
        return refuse(act, FW_ERR_MOVING);
    }
    if (act->cfg.torque_zero_check_pose) {
        int32_t pose[2];
        uint8_t n = 0u;
        (void)fw_config_torque_zero_pose(act->cfg.node_index, pose, &n);
        bool at_pose = n == 0u;
        for (uint8_t k = 0u; k < n && k < 2u; k++) {
            const int32_t d = fw_sub_sat_i32(act->pos_mdeg % 360000, pose[k]);
            if (abs_i32(fold_mdeg(d)) <= FW_ACTUATOR_ZERO_POSE_TOL_MDEG) {
                at_pose = true;
            }
        }
        if (!at_pose) {
            return refuse(act, FW_ERR_POSITION);
        }
    }
    const fw_err_t e = fw_torque_zero(&act->torque);
    if (e != FW_OK) {
        return refuse(act, e);
    }
    act->cfg.torque_offset_mNm = act->torque.offset_mNm;
    return FW_OK;
}

/* ---- calibration storage ------------------------------------------------- */

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

/* the bits of a float (type punning through a union is defined in C11) */
typedef union {
    float f;
    uint32_t u;
} f32_bits_t;

/* Record: magic u32, version u16, length u16, 3 x i16 accel offsets,
 * 3 x f32 gains, 3 x u8 map, 3 x i8 sign, i32 torque offset, u32 CRC-32
 * of everything before it; little-endian. */
static void calib_encode(const fw_accel_cal_t *cal, int32_t torque_offset, uint8_t rec[CALIB_LEN])
{
    for (unsigned k = 0; k < CALIB_LEN; k++) {
        rec[k] = 0u;
    }
    put_u32(&rec[0], CALIB_MAGIC);
    rec[4] = (uint8_t)CALIB_VERSION;
    rec[6] = (uint8_t)CALIB_LEN;
    for (unsigned i = 0; i < 3u; i++) {
        const uint16_t o = (uint16_t)cal->offset[i];
        rec[8u + 2u * i] = (uint8_t)o;
        rec[9u + 2u * i] = (uint8_t)(o >> 8);
        f32_bits_t g;
        g.f = cal->gain[i];
        put_u32(&rec[14u + 4u * i], g.u);
        rec[26u + i] = cal->map[i];
        rec[29u + i] = (uint8_t)cal->sign[i];
    }
    put_u32(&rec[32], (uint32_t)torque_offset);
    put_u32(&rec[36], fw_crc32(rec, 36u));
}

static bool calib_decode(const uint8_t rec[CALIB_LEN], fw_accel_cal_t *cal, int32_t *torque_offset)
{
    if (get_u32(&rec[0]) != CALIB_MAGIC || rec[4] != CALIB_VERSION || rec[5] != 0u ||
        rec[6] != CALIB_LEN || rec[7] != 0u || get_u32(&rec[36]) != fw_crc32(rec, 36u)) {
        return false;
    }
    for (unsigned i = 0; i < 3u; i++) {
        cal->offset[i] = (int16_t)(uint16_t)((unsigned)rec[8u + 2u * i] |
                                             ((unsigned)rec[9u + 2u * i] << 8));
        f32_bits_t g;
        g.u = get_u32(&rec[14u + 4u * i]);
        cal->gain[i] = g.f;
        cal->map[i] = rec[26u + i];
        cal->sign[i] = (int8_t)rec[29u + i];
    }
    *torque_offset = (int32_t)get_u32(&rec[32]);
    return true;
}

fw_err_t fw_actuator_calib_save(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    if (act->hal.nvm_write == NULL) {
        return refuse(act, FW_ERR_NO_HAL);
    }
    uint8_t rec[CALIB_LEN];
    calib_encode(&act->accel.cal, act->torque.offset_mNm, rec);
    if (act->hal.nvm_write(act->hal.ctx, 0u, rec, sizeof(rec)) != FW_OK) {
        return refuse(act, FW_ERR_HAL);
    }
    return FW_OK;
}

fw_err_t fw_actuator_calib_clear(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    if (act->hal.nvm_write == NULL) {
        return refuse(act, FW_ERR_NO_HAL);
    }
    const uint8_t zeros[CALIB_LEN] = {0};
    if (act->hal.nvm_write(act->hal.ctx, 0u, zeros, sizeof(zeros)) != FW_OK) {
        return refuse(act, FW_ERR_HAL);
    }
    return FW_OK;
}

fw_err_t fw_actuator_calib_load(fw_actuator_t *act)
{
    FW_ASSERT(act != NULL);
    if (act->hal.nvm_read == NULL) {
        return refuse(act, FW_ERR_NO_HAL);
    }
    uint8_t rec[CALIB_LEN];
    if (act->hal.nvm_read(act->hal.ctx, 0u, rec, sizeof(rec)) != FW_OK) {
        return refuse(act, FW_ERR_HAL);
    }
    fw_accel_cal_t cal;
    int32_t offset = 0;
    if (!calib_decode(rec, &cal, &offset) || fw_accel_check_cal(&cal) != FW_OK ||
        in_range(offset, -(int64_t)act->type->torque_range_mNm, act->type->torque_range_mNm) !=
            FW_OK) {
        return refuse(act, FW_ERR_NVM);
    }
    (void)fw_accel_set_cal(&act->accel, &cal);
    act->cfg.accel_cal = cal;
    act->torque.offset_mNm = offset;
    act->cfg.torque_offset_mNm = offset;
    return FW_OK;
}

/* ---- getters ------------------------------------------------------------- */

int32_t fw_actuator_ref_velocity_mdeg_s(const fw_actuator_t *act)
{
    return round_i32(act->traj.vel_mdeg_s);
}
int32_t fw_actuator_current_cmd_mA(const fw_actuator_t *act) { return act->current_cmd_mA; }
int32_t fw_actuator_current_cap_mA(const fw_actuator_t *act) { return act->cap_mA; }
uint16_t fw_actuator_derating_permille(const fw_actuator_t *act)
{
    return (uint16_t)round_i32(act->thermal.factor * 1000.0f);
}
int16_t fw_actuator_temperature_dC(const fw_actuator_t *act) { return act->thermal.sensor_dC; }
bool fw_actuator_is_still(const fw_actuator_t *act) { return act->still; }
fw_err_t fw_actuator_last_refusal(const fw_actuator_t *act) { return act->last_refusal; }
int32_t fw_actuator_speed_cap_mdeg_s(const fw_actuator_t *act) { return act->cfg.speed_cap_mdeg_s; }
int32_t fw_actuator_accel_limit_mdeg_s2(const fw_actuator_t *act)
{
    return act->cfg.accel_limit_mdeg_s2;
}
uint32_t fw_actuator_cmd_timeout_us(const fw_actuator_t *act) { return act->cfg.cmd_timeout_us; }
const fw_thermal_params_t *fw_actuator_thermal_params(const fw_actuator_t *act)
{
    return &act->thermal.p;
}
const fw_accel_cal_t *fw_actuator_accel_cal(const fw_actuator_t *act) { return &act->accel.cal; }
int32_t fw_actuator_torque_offset_mNm(const fw_actuator_t *act) { return act->torque.offset_mNm; }
const fw_actuator_cfg_t *fw_actuator_config(const fw_actuator_t *act) { return &act->cfg; }
const fw_actuator_counters_t *fw_actuator_counters(const fw_actuator_t *act)
{
    return &act->counters;
}
