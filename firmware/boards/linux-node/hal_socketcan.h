/*
 * hal_socketcan.h -- the linux-node board's HAL: CAN through the project's
 * CAN library on a SocketCAN interface or the simulated bus
 * (firmware/can/canbus.h; classic frames, sends that never wait), the sensors and output through the node's
 * plant: the reference plant of its type (sim/physics/ref_plant.h) behind a
 * power stage. Its torque sensor reads kt times the current; no temperature
 * sensor (the core's thermal model runs alone) and no accelerometer.
 */
#ifndef LINUX_NODE_HAL_SOCKETCAN_H
#define LINUX_NODE_HAL_SOCKETCAN_H

#include "canbus.h"
#include "fw_hal.h"
#include "ref_plant.h"

typedef struct plant {
    sp_ref_plant_t ref;
    int32_t cmd_mA;    /* last command of the core */
    bool on;           /* power stage */
    bool encoder_fail; /* injected fault (SIGUSR1) */
    int32_t torque_offset_mNm; /* the torque sensor's reading at rest (--torque-offset) */
} plant_t;

typedef struct hal_socketcan {
    canbus_t *bus;
    plant_t *plant;
    unsigned long tx_errors;
} hal_socketcan_t;

/* Opens the bus socketcan:IFNAME or sim:PATH (the simulated bus, real time);
 * 0, or -1 after saying on stderr what failed. */
int hal_socketcan_open(hal_socketcan_t *h, const char *spec);
void hal_socketcan_close(hal_socketcan_t *h);
/* Fills the core's HAL table with this board's functions. */
void hal_socketcan_fill(fw_hal_t *hal, hal_socketcan_t *h, plant_t *plant);

#endif
