/*
 * world.c -- the whole simulated arm stepped together (see world.h).
 */
#include "world.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

static void evaluate(sp_world_t *w)
{
    double pos[SP_ARM_JOINTS], vel[SP_ARM_JOINTS], acc[SP_ARM_JOINTS];
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++) {
        pos[i] = w->plant[i].pos_rad;
        vel[i] = w->plant[i].vel_rad_s;
        acc[i] = w->plant[i].acc_rad_s2;
    }
    (void)sp_arm_eval(&w->model, pos, vel, acc, &w->arm);
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++)
        (void)sp_plant_set_load(&w->plant[i], w->arm.inertia_kgm2[i],
                                w->arm.gravity_Nm[i] + w->external_Nm[i]);
}

sp_err_t sp_world_init(sp_world_t *w, const double pose_rad[SP_ARM_JOINTS],
                       const double finger_rad[SP_WORLD_FINGERS], double ambient_C,
                       uint64_t seed)
{
    if (w == NULL || pose_rad == NULL)
        return SP_ERR_NULL;
    memset(w, 0, sizeof *w);
    sp_arm_model_default(&w->model);
    for (unsigned k = 0; k < SP_WORLD_NODES; k++) {
        sp_plant_params_t p;
        sp_err_t e = sp_plant_params_for_node(k + 1u, &p);
        if (e != SP_OK)
            return e;
        double x0 = k < SP_ARM_JOINTS ? pose_rad[k]
                                      : (finger_rad != NULL ? finger_rad[k - SP_ARM_JOINTS] : 0.0);
        e = sp_plant_init(&w->plant[k], &p, x0, ambient_C,
                          seed * 0x100000001B3ull + (uint64_t)(k + 1u) * 0x9E3779B97F4A7C15ull);
        if (e != SP_OK)
            return e;
    }
    evaluate(w);
    return SP_OK;
}

sp_plant_t *sp_world_plant(sp_world_t *w, unsigned node_id)
{
    if (w == NULL || node_id < 1u || node_id > SP_WORLD_NODES)
        return NULL;
    return &w->plant[node_id - 1u];
}

sp_err_t sp_world_set_external(sp_world_t *w, unsigned joint, double torque_Nm)
{
    if (w == NULL)
        return SP_ERR_NULL;
    if (joint < 1u || joint > SP_ARM_JOINTS)
        return SP_ERR_RANGE;
    if (!isfinite(torque_Nm))
        return SP_ERR_NOT_FINITE;
    w->external_Nm[joint - 1u] = torque_Nm;
    (void)sp_plant_set_load(&w->plant[joint - 1u], w->arm.inertia_kgm2[joint - 1u],
                            w->arm.gravity_Nm[joint - 1u] + torque_Nm);
    return SP_OK;
}

void sp_world_step(sp_world_t *w, uint32_t dt_us)
{
    for (unsigned k = 0; k < SP_WORLD_NODES; k++)
        sp_plant_step(&w->plant[k], dt_us);
    evaluate(w);
    w->time_us += dt_us;
}

sp_err_t sp_world_accel(const sp_world_t *w, unsigned joint, double out[3])
{
    if (w == NULL || out == NULL)
        return SP_ERR_NULL;
    if (joint < 1u || joint > SP_ARM_JOINTS)
        return SP_ERR_RANGE;
    memcpy(out, w->arm.accel_m_s2[joint - 1u], 3 * sizeof out[0]);
    return SP_OK;
}
