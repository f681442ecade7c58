/* plant.c -- see plant.h. */
#include "plant.h"

#include <string.h>

void plant_init(plant_t *p, uint8_t node_id, double pos_mdeg)
{
    memset(p, 0, sizeof *p);
    p->pos_mdeg = pos_mdeg;
    /* The reference plants the core's gains are tuned on (docs/firmware.md):
     * dv/dt = k * i - v / 0.2 s. */
    p->acc_per_mA = node_id <= 3 ? 1000.0 : (node_id <= 6 ? 1500.0 : 300000.0);
    p->damping_1_s = 5.0;   /* viscous friction, time constant 0.2 s */
    p->kt_mNm_per_mA = node_id <= 6 ? 10.0 : 0.5;
}

int32_t plant_torque_mNm(const plant_t *p)
{
    return p->on ? (int32_t)(p->kt_mNm_per_mA * (double)p->cmd_mA) : 0;
}

void plant_step(plant_t *p, double dt_s)
{
    double i = p->on ? (double)p->cmd_mA : 0.0;
    /* The plant is continuous, the controller is not: sub-steps. */
    const double h = dt_s / 10.0;
    for (int k = 0; k < 10; k++) {
        p->vel_mdeg_s += (p->acc_per_mA * i - p->damping_1_s * p->vel_mdeg_s) * h;
        p->pos_mdeg += p->vel_mdeg_s * h;
    }
}
