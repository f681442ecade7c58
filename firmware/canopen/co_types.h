/*
 * co_types.h -- what every service of the CANopen stack shares: the error
 * codes, the NMT states, the classic frame and the way out (co_tx_t).
 */
#ifndef CO_TYPES_H
#define CO_TYPES_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_hal.h"

/* Error codes of the functions below (0 is OK). */
typedef enum co_err {
    CO_OK = 0,
    CO_ERR_ARG = -1,        /* bad argument (node ID, kind, NULL) */
    CO_ERR_FULL = -2,       /* no room (active error list, EMCY queue) */
    CO_ERR_STATE = -3       /* not allowed in the present NMT state */
} co_err_t;

/* NMT states; the values are the heartbeat's state byte. */
typedef enum co_nmt_state {
    CO_NMT_BOOTUP = 0x00,
    CO_NMT_STOPPED = 0x04,
    CO_NMT_OPERATIONAL = 0x05,
    CO_NMT_PRE_OPERATIONAL = 0x7F
} co_nmt_state_t;

/* A CAN frame: the HAL's, one type from the controller through every
 * service and back (no copies between layers). 11-bit identifier: classic
 * (len 0..8), or CAN FD with BRS (flags CO_FRAME_FD: len one of the FD
 * lengths up to 64; PDOs only, docs/protocol.md "CAN FD"). The bytes past
 * len are unspecified in a received frame (no service reads them), zero in
 * the frames the node builds. */
#define CO_FRAME_MAX_LEN FW_CAN_FD_MAX_LEN
#define CO_FRAME_FD (FW_CAN_FLAG_FD | FW_CAN_FLAG_BRS)
typedef fw_can_frame_t co_frame_t;

/* The frame is a CAN FD one. */
static inline bool co_frame_is_fd(const co_frame_t *f) { return (f->flags & FW_CAN_FLAG_FD) != 0u; }

/* Sends one frame: FW_OK when queued, a negative fw_err_t when it could not
 * be (the HAL's can_send, fw_hal.h: a node's frames go to it directly). */
typedef fw_err_t (*co_send_fn)(void *ctx, const co_frame_t *frame);

/* The way out of a node, shared by its services: the send function of the
 * configuration and the node's counter of frames it refused. */
typedef struct co_tx {
    co_send_fn send;
    void *ctx;
    uint32_t *failed;
} co_tx_t;

/* Sends one frame through tx; a refusal is counted in *tx->failed. */
static inline void co_tx_send(const co_tx_t *tx, const co_frame_t *frame)
{
    if (tx->send(tx->ctx, frame) != FW_OK) {
        (*tx->failed)++;
    }
}

#endif /* CO_TYPES_H */
