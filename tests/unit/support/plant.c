/*
 * plant.c -- reference plants for the closed-loop unit tests.
 */
#include "plant.h"

void plant_init(plant_t *p, fw_actuator_type_t type, int32_t pos_mdeg)
{
    p->pos_mdeg = (double)pos_mdeg;
    p->vel_mdeg_s = 0.0;
    switch (type) {
    case FW_TYPE_BIG: p->k_acc = 1000.0; break;
    case FW_TYPE_SMALL: p->k_acc = 1500.0; break;
    case FW_TYPE_FINGER:
    case FW_TYPE_COUNT:
    default: p->k_acc = 300000.0; break;
    }
    p->tau_s = 0.2;
    p->load_mdeg_s2 = 0.0;
    p->frozen = false;
    p->wall_on = false;
    p->wall_mdeg = 0.0;
}

void plant_step(plant_t *p, int32_t current_mA, double dt_s)
{
    if (p->frozen) {
        p->vel_mdeg_s = 0.0;
        return;
    }
    /* ten sub-steps per tick: the plant is continuous, the controller not */
    const double h = dt_s / 10.0;
    for (int k = 0; k < 10; k++) {
        const double a = p->k_acc * (double)current_mA - p->vel_mdeg_s / p->tau_s - p->load_mdeg_s2;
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
