/* plant.c -- see plant.h. */
#include "plant.h"

#include <string.h>

void plant_init(plant_t *p, uint8_t node_id, double pos_mdeg)
{
    memset(p, 0, sizeof *p);
    p->pos_mdeg = pos_mdeg;
    /* The reference plants of the core's gains (docs/firmware.md). */
    p->acc_per_mA = node_id <= 3 ? 1000.0 : (node_id <= 6 ? 1500.0 : 300000.0);
    p->damping_1_s = 2.0;
}

void plant_step(plant_t *p, double dt_s)
{
    double i = p->on ? (double)p->cmd_mA : 0.0;
    p->vel_mdeg_s += (p->acc_per_mA * i - p->damping_1_s * p->vel_mdeg_s) * dt_s;
    p->pos_mdeg += p->vel_mdeg_s * dt_s;
}
