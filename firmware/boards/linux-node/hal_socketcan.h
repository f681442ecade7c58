/*
 * hal_socketcan.h -- the linux-node board's HAL: CAN through the project's
 * CAN library on a SocketCAN interface or the simulated bus
 * (firmware/can/canbus.h; classic or FD frames as the spec says, sends that never wait), the sensors and output through the node's
 * plant: the reference plant of its type (sim/physics/ref_plant.h) behind a
 * power stage. Its torque sensor reads kt times the current; no temperature
 * sensor (the core's thermal model runs alone) and no accelerometer.
 */
#ifndef LINUX_NODE_HAL_SOCKETCAN_H
#define LINUX_NODE_HAL_SOCKETCAN_H

#include "canbus.h"
#include "fw_hal.h"
#include "ref_plant.h"

typedef struct hal_socketcan {
    sp_ref_stage_t stage; /* first: the HAL's sensors and output (sp_ref_stage_hal) */
    canbus_t *bus;
    unsigned long tx_errors;
} hal_socketcan_t;

/* Opens the bus: a spec of canbus.h (CANBUS_SPEC_FORMS; sim: in real time);
 * 0, or -1 after saying on stderr what failed. */
int hal_socketcan_open(hal_socketcan_t *h, const char *spec);
void hal_socketcan_close(hal_socketcan_t *h);
/* Fills the core's HAL table with this board's functions: h's bus, and its
 * stage for the sensors and the output (set h->stage up after the open). */
void hal_socketcan_fill(fw_hal_t *hal, hal_socketcan_t *h);

#endif
