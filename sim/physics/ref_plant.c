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

int32_t sp_ref_stage_current_mA(const sp_ref_stage_t *s) { return s->on ? s->cmd_mA : 0; }

void sp_ref_stage_step(sp_ref_stage_t *s, double dt_s)
{
    sp_ref_plant_step(&s->plant, sp_ref_stage_current_mA(s), dt_s);
}

static fw_err_t stage_encoder(void *ctx, int32_t *pos_mdeg)
{
    const sp_ref_stage_t *s = ctx;
    if (s->encoder_fail) {
        return FW_ERR_SENSOR;
    }
    *pos_mdeg = (int32_t)s->plant.pos_mdeg;
    return FW_OK;
}

static fw_err_t stage_current(void *ctx, int32_t *mA)
{
    *mA = sp_ref_stage_current_mA(ctx);
    return FW_OK;
}

static fw_err_t stage_torque(void *ctx, int32_t *mNm)
{
    const sp_ref_stage_t *s = ctx;
    *mNm = sp_ref_plant_torque_mNm(&s->plant, sp_ref_stage_current_mA(s)) + s->torque_offset_mNm;
    return FW_OK;
}

static void stage_output_set(void *ctx, int32_t mA) { ((sp_ref_stage_t *)ctx)->cmd_mA = mA; }
static void stage_output_enable(void *ctx, bool on) { ((sp_ref_stage_t *)ctx)->on = on; }

void sp_ref_stage_hal(fw_hal_t *hal)
{
    hal->encoder_read = stage_encoder;
    hal->current_read = stage_current;
    hal->torque_read = stage_torque;
    hal->output_set = stage_output_set;
    hal->output_enable = stage_output_enable;
}
