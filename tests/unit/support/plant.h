/*
 * plant.h -- the reference plant of each actuator type (docs/firmware.md):
 * acceleration proportional to current, viscous friction, an optional load
 * and an optional wall (an obstacle the output cannot pass).
 *
 *   dv/dt = k_acc * i - v / tau - load,   dp/dt = v
 */
#ifndef PLANT_H
#define PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_types.h"

typedef struct plant {
    double pos_mdeg;
    double vel_mdeg_s;
    double k_acc;        /* mdeg/s^2 per mA */
    double tau_s;        /* friction time constant */
    double load_mdeg_s2; /* constant disturbance (gravity, a push) */
    bool frozen;         /* output disconnected: nothing moves */
    bool wall_on;
    double wall_mdeg;    /* the output cannot pass this (from below) */
} plant_t;

void plant_init(plant_t *p, fw_actuator_type_t type, int32_t pos_mdeg);
void plant_step(plant_t *p, int32_t current_mA, double dt_s);

#endif /* PLANT_H */
