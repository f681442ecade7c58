/*
 * hal_socketcan.h -- the linux-node board's HAL: CAN through a SocketCAN raw
 * socket (non-blocking), the sensors and output through the plant (plant.h).
 */
#ifndef LINUX_NODE_HAL_SOCKETCAN_H
#define LINUX_NODE_HAL_SOCKETCAN_H

#include "fw_hal.h"
#include "plant.h"

typedef struct hal_socketcan {
    int fd;
    plant_t *plant;
    unsigned long tx_errors;
} hal_socketcan_t;

/* Opens and binds a raw CAN socket on ifname; 0, or -1 after perror. */
int hal_socketcan_open(hal_socketcan_t *h, const char *ifname);
void hal_socketcan_close(hal_socketcan_t *h);
/* Fills the core's HAL table with this board's functions. */
void hal_socketcan_fill(fw_hal_t *hal, hal_socketcan_t *h, plant_t *plant);

#endif
