/*
 * fw_ctrl.h -- the cascaded position/velocity controller: a proportional
 * position loop with velocity feed-forward feeds a PI velocity loop with
 * acceleration feed-forward, whose output is the current command, clipped
 * at the cap given by the caller (with anti-windup).
 *
 *   v_cmd = v_ref + kp * (p_ref - p)
 *   i     = kff * a_ref + kv * (v_cmd - v) + I,   I += ki * (v_cmd - v) * dt
 *   i     = clip(i, -cap, +cap)   (I is frozen while clipping would grow)
 *
 * Pure logic; O(1).
 */
#ifndef FW_CTRL_H
#define FW_CTRL_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_types.h"

typedef struct fw_ctrl_gains {
    float kp_pos_1_s;         /* (mdeg/s) of velocity command per mdeg of error */
    float kv_mA_per_mdeg_s;   /* mA per (mdeg/s) of velocity error */
    float ki_mA_per_mdeg;     /* mA per mdeg of integrated velocity error */
    float kff_mA_per_mdeg_s2; /* mA per (mdeg/s^2) of reference acceleration */
} fw_ctrl_gains_t;

typedef struct fw_ctrl {
    float integ_mA; /* integrator state, within +-cap */
} fw_ctrl_t;

/* Clear the integrator. */
void fw_ctrl_reset(fw_ctrl_t *c);

/* FW_OK when every gain is finite and >= 0 and kv > 0; FW_ERR_TOO_LOW for a
 * negative or zero-where-needed gain, FW_ERR_INVALID for NaN/inf. */
fw_err_t fw_ctrl_check_gains(const fw_ctrl_gains_t *g);

/* One step. err_mdeg = p_ref - p; cap_mA >= 0. Writes the capped current
 * command (mA) and returns true when the cap clipped it. */
bool fw_ctrl_step(fw_ctrl_t *c, const fw_ctrl_gains_t *g, float err_mdeg, float v_ref_mdeg_s,
                  float a_ref_mdeg_s2, float v_mdeg_s, float cap_mA, float dt_s, float *i_mA);

#endif /* FW_CTRL_H */
