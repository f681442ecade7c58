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
