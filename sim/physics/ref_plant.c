/*
 * ref_plant.c -- the reference plant of each actuator type (see ref_plant.h).
 */
#include "ref_plant.h"

void sp_ref_plant_init(sp_ref_plant_t *p, fw_actuator_type_t type, double pos_mdeg)
{
    switch (type) {
    case FW_TYPE_BIG:
        p->k_acc = JACO2_BIG_REF_K_ACC;
        p->kt_mNm_per_mA = JACO2_BIG_REF_KT;
        break;
    case FW_TYPE_SMALL:
        p->k_acc = JACO2_SMALL_REF_K_ACC;
        p->kt_mNm_per_mA = JACO2_SMALL_REF_KT;
        break;
    case FW_TYPE_FINGER:
    case FW_TYPE_COUNT:
    default:
        p->k_acc = JACO2_FINGER_REF_K_ACC;
        p->kt_mNm_per_mA = JACO2_FINGER_REF_KT;
        break;
    }
    p->tau_s = JACO2_REF_TAU_S;
    p->pos_mdeg = pos_mdeg;
    p->vel_mdeg_s = 0.0;
    p->load_mdeg_s2 = 0.0;
    p->frozen = false;
    p->wall_on = false;
    p->wall_mdeg = 0.0;
}

void sp_ref_plant_step(sp_ref_plant_t *p, int32_t current_mA, double dt_s)
{
    if (p->frozen) {
        p->vel_mdeg_s = 0.0;
        return;
    }
    const double h = dt_s / (double)SP_REF_PLANT_SUBSTEPS;
    const double i = (double)current_mA;
    for (int k = 0; k < SP_REF_PLANT_SUBSTEPS; k++) {
        const double a = p->k_acc * i - p->vel_mdeg_s / p->tau_s - p->load_mdeg_s2;
        p->vel_mdeg_s += a * h;
        p->pos_mdeg += p->vel_mdeg_s * h;
        if (p->wall_on && p->pos_mdeg > p->wall_mdeg) {
            p->pos_mdeg = p->wall_mdeg;
            if (p->vel_mdeg_s > 0.0) {
                p->vel_mdeg_s = 0.0;
            }
        }
    }
}

int32_t sp_ref_plant_torque_mNm(const sp_ref_plant_t *p, int32_t current_mA)
{
    return (int32_t)(p->kt_mNm_per_mA * (double)current_mA);
}
