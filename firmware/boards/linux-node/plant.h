/*
 * plant.h -- a trivial actuator plant for the linux-node board: no physics
 * beyond "the output accelerates in proportion to the commanded current",
 * with viscous damping; its torque sensor reads a torque proportional to the
 * current. No temperature sensor (the core's thermal model runs alone) and
 * no accelerometer. Kept apart from the board's HAL (hal_socketcan.c) so
 * the simulator can replace it.
 */
#ifndef LINUX_NODE_PLANT_H
#define LINUX_NODE_PLANT_H

#include <stdbool.h>
#include <stdint.h>

typedef struct plant {
    double pos_mdeg;
    double vel_mdeg_s;
    double acc_per_mA;     /* mdeg/s^2 per mA */
    double damping_1_s;
    double kt_mNm_per_mA;  /* output torque per mA (the torque sensor's reading) */
    int32_t cmd_mA;        /* last command of the core */
    bool on;               /* power stage */
    bool encoder_fail;     /* injected fault (SIGUSR1) */
} plant_t;

/* Plant of node 1..9 starting at pos_mdeg. */
void plant_init(plant_t *p, uint8_t node_id, double pos_mdeg);
/* Torque at the output (mNm), what the torque sensor reads. */
int32_t plant_torque_mNm(const plant_t *p);
/* Advance by dt seconds. */
void plant_step(plant_t *p, double dt_s);

#endif
