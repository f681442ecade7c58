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
#include <stddef.h>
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
 * command (mA) and returns true when the cap clipped it. Inline: the tick's
 * one call (its eight arguments cost more than a call is worth). */
static inline bool fw_ctrl_step(fw_ctrl_t *c, const fw_ctrl_gains_t *g, float err_mdeg,
                                float v_ref_mdeg_s, float a_ref_mdeg_s2, float v_mdeg_s,
                                float cap_mA, float dt_s, float *i_mA)
{
    FW_ASSERT(c != NULL && g != NULL && i_mA != NULL);
    FW_ASSERT(cap_mA >= 0.0f && dt_s > 0.0f);

    const float v_cmd = v_ref_mdeg_s + g->kp_pos_1_s * err_mdeg;
    const float v_err = v_cmd - v_mdeg_s;
    const float ff = g->kff_mA_per_mdeg_s2 * a_ref_mdeg_s2;
    const float p = ff + g->kv_mA_per_mdeg_s * v_err;
    const float di = g->ki_mA_per_mdeg * v_err * dt_s;
    float integ = c->integ_mA + di;

    /* the integrator alone never exceeds the cap */
    if (integ > cap_mA) {
        integ = cap_mA;
    } else if (integ < -cap_mA) {
        integ = -cap_mA;
    }
    float i = p + integ;
    bool clipped = false;
    if (i > cap_mA) {
        i = cap_mA;
        clipped = true;
        if (di > 0.0f) { /* conditional integration: do not wind up */
            integ = c->integ_mA < integ ? c->integ_mA : integ;
        }
    } else if (i < -cap_mA) {
        i = -cap_mA;
        clipped = true;
        if (di < 0.0f) {
            integ = c->integ_mA > integ ? c->integ_mA : integ;
        }
    }
    /* keep the frozen integrator within a cap that may have fallen */
    if (integ > cap_mA) {
        integ = cap_mA;
    } else if (integ < -cap_mA) {
        integ = -cap_mA;
    }
    c->integ_mA = integ;
    *i_mA = i;
    return clipped;
}

#endif /* FW_CTRL_H */
