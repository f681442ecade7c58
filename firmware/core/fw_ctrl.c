/*
 * fw_ctrl.c -- cascaded position (P) / velocity (PI) controller with
 * feed-forward and anti-windup.
 */
#include "fw_ctrl.h"

#include <stddef.h>

/* finite: not NaN (x == x) and not infinite */
static bool finite_f(float x)
{
    return (x == x) && x < 3.0e38f && x > -3.0e38f;
}

void fw_ctrl_reset(fw_ctrl_t *c)
{
    FW_ASSERT(c != NULL);
    c->integ_mA = 0.0f;
}

fw_err_t fw_ctrl_check_gains(const fw_ctrl_gains_t *g)
{
    FW_ASSERT(g != NULL);
    if (!finite_f(g->kp_pos_1_s) || !finite_f(g->kv_mA_per_mdeg_s) ||
        !finite_f(g->ki_mA_per_mdeg) || !finite_f(g->kff_mA_per_mdeg_s2)) {
        return FW_ERR_INVALID;
    }
    if (g->kp_pos_1_s < 0.0f || g->kv_mA_per_mdeg_s <= 0.0f || g->ki_mA_per_mdeg < 0.0f ||
        g->kff_mA_per_mdeg_s2 < 0.0f) {
        return FW_ERR_TOO_LOW;
    }
    return FW_OK;
}

bool fw_ctrl_step(fw_ctrl_t *c, const fw_ctrl_gains_t *g, float err_mdeg, float v_ref_mdeg_s,
                  float a_ref_mdeg_s2, float v_mdeg_s, float cap_mA, float dt_s, float *i_mA)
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
