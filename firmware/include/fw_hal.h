/*
 * fw_hal.h -- the hardware abstraction a board implements. The whole
 * contract between the portable core and a board is in this header.
 *
 * A board fills one fw_hal_t per actuator instance: a table of function
 * pointers plus a context pointer that the core passes back, unchanged, as
 * the first argument of every call. Several instances (the nine nodes of a
 * simulated arm) can therefore live in one process, each with its own
 * context. The core never stores anything of the board but this table.
 *
 * Calling context: the core calls the HAL only from the function the board
 * calls (fw_actuator_tick(), the setters); it never calls the HAL from an
 * interrupt by itself. Every function must return promptly (no blocking):
 * a sensor read returns the latest sample the board has (a DMA buffer, a
 * shadow register), it does not start and wait for a conversion.
 *
 * Mandatory functions (fw_actuator_init() asserts they are set):
 *   encoder_read, current_read, output_set, output_enable.
 * Optional functions (NULL = not fitted): temperature_read, accel_read,
 * torque_read, can_send, can_receive, can_status, time_us, nvm_read/nvm_write. Without a temperature sensor the thermal model runs
 * on its own from the configured ambient (fw_thermal_params_t); without an
 * accelerometer or torque sensor those readings stay 0 and the related
 * commands are refused with FW_ERR_NO_HAL.
 *
 * Sensor read functions return FW_OK (0) and write the value, or a negative
 * fw_err_t (FW_ERR_HAL, FW_ERR_SENSOR) when the sensor failed; the core
 * latches the matching sensor fault (fw_fault.h) and turns the output off.
 */
#ifndef FW_HAL_H
#define FW_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "fw_types.h"

/* ---- CAN frames (the project's own layout, classic and FD) ------------- */

#define FW_CAN_CLASSIC_MAX_LEN 8u
#define FW_CAN_FD_MAX_LEN 64u

#define FW_CAN_FLAG_EXT 0x01u /* 29-bit identifier (else 11-bit) */
#define FW_CAN_FLAG_RTR 0x02u /* remote request (classic only) */
#define FW_CAN_FLAG_FD 0x04u  /* CAN FD frame (len up to 64) */
#define FW_CAN_FLAG_BRS 0x08u /* FD: bit-rate switch */
#define FW_CAN_FLAG_ESI 0x10u /* FD: error state indicator of the sender */
#define FW_CAN_FLAG_ERR 0x20u /* error frame reported by the controller */

/* One CAN or CAN FD frame. id holds 11 bits, or 29 with FW_CAN_FLAG_EXT.
 * len is the payload length in bytes: 0..8 for classic frames, one of
 * 0..8, 12, 16, 20, 24, 32, 48, 64 for FD frames. Bytes beyond len are
 * unspecified. */
typedef struct fw_can_frame {
    uint32_t id;
    uint8_t flags;
    uint8_t len;
    uint8_t data[FW_CAN_FD_MAX_LEN];
} fw_can_frame_t;

/* ---- the CAN controller's error state (ISO 11898-1 fault confinement) --- */

#define FW_CAN_ERROR_ACTIVE 0u  /* both error counters below 128 */
#define FW_CAN_ERROR_PASSIVE 1u /* a counter at 128 or more */
#define FW_CAN_BUS_OFF 2u       /* the transmit counter passed 255: off the bus */
#define FW_CAN_PASSIVE_AT 128u  /* error passive from this count on */

typedef struct fw_can_status {
    uint8_t state;          /* FW_CAN_ERROR_ACTIVE, FW_CAN_ERROR_PASSIVE, FW_CAN_BUS_OFF */
    uint16_t tec;           /* transmit error counter, as last reported */
    uint16_t rec;           /* receive error counter */
    uint32_t bus_off_count; /* bus-offs since the controller started (wraps): a bus-off
                               that ended between two reads still counts */
} fw_can_status_t;

/* ---- the HAL table ----------------------------------------------------- */

typedef struct fw_hal {
    /* Passed back unchanged as the first argument of every function. */
    void *ctx;

    /* CAN (used by the protocol layer, not by the control core; the node
     * loop, firmware/node/node_loop.h, drains its TX queue into can_send).
     * can_send hands one frame to the controller: FW_OK when taken;
     * FW_ERR_BUSY when it cannot take one now (mailboxes full: the caller
     * keeps the frame and tries again later); FW_ERR_HAL when the frame is
     * lost (bus-off, a failed write: the caller counts it).
     * can_receive takes one received frame: 1 = a frame was written,
     * 0 = none pending, negative fw_err_t on a controller error. A board
     * whose receive interrupt pushes into the node loop's RX queue
     * (node_loop_rx) leaves it NULL. */
    fw_err_t (*can_send)(void *ctx, const fw_can_frame_t *frame);
    int (*can_receive)(void *ctx, fw_can_frame_t *frame);

    /* Absolute position of the actuator output in mdeg (a finger: of the
     * finger motor, 0..6 800 000 = 0..18.9 mm). Multi-turn, so joints with
     * +-10 000 deg of travel read their true angle; the board applies its
     * gear ratio and mounting offset. Mandatory. */
    fw_err_t (*encoder_read)(void *ctx, int32_t *pos_mdeg);

    /* Measured motor current in mA, signed like the output command
     * (positive current drives the position up). Mandatory. */
    fw_err_t (*current_read)(void *ctx, int32_t *current_mA);

    /* Temperature of the actuator's sensor (near the winding) in 0.1 degC. */
    fw_err_t (*temperature_read)(void *ctx, int16_t *temp_dC);

    /* Raw accelerometer counts of the chip's three axes, in the chip's own
     * axis order and sign; the core maps them into the actuator frame with
     * the calibration (fw_accel.h). Full scale is +-32767 counts. Called
     * every tick: return the latest sample; a sensor whose output rate is
     * below the tick rate repeats samples, which count toward "stuck"
     * (FW_CFG_ACCEL_STUCK_SAMPLES ticks, 1 s by default). */
    fw_err_t (*accel_read)(void *ctx, int16_t raw[3]);

    /* Output torque measured by the actuator's torque sensor in mNm, before
     * the zero offset (the core subtracts the offset it stores). */
    fw_err_t (*torque_read)(void *ctx, int32_t *torque_mNm);

    /* Current (torque) command to the power stage in mA, already capped by
     * the core. A board without a current loop converts it to a PWM duty.
     * Mandatory. */
    void (*output_set)(void *ctx, int32_t current_mA);

    /* Power stage on/off (gate drivers, brake). The core turns it off on
     * every fault and on disable, and calls output_set(ctx, 0) first. */
    void (*output_enable)(void *ctx, bool on);

    /* A free-running microsecond counter, wrapping at 2^32 (71.6 min).
     * The core does not call it (time is passed in); it is here so that a
     * board's main loop and the protocol layer read time the same way. */
    uint32_t (*time_us)(void *ctx);

    /* No critical sections: the one hand-off between an interrupt and the
     * main loop, the node loop's RX queue (firmware/node/canq.h), is
     * lock-free; everything else runs in the main loop. */

    /* Non-volatile storage for calibration (accelerometer calibration,
     * torque zero): a private area of at least FW_HAL_NVM_MIN_SIZE bytes
     * per instance, addressed from 0. FW_OK or FW_ERR_HAL. A write may
     * take milliseconds (flash); the core only writes on request
     * (fw_actuator_calib_save()), never in the tick. Offsets 0..39: the
     * calibration record; 48..55: the LSS configuration (co_402.h). */
    fw_err_t (*nvm_read)(void *ctx, uint32_t offset, void *buf, size_t len);
    fw_err_t (*nvm_write)(void *ctx, uint32_t offset, const void *buf, size_t len);

    /* The CAN controller's error state (its status register, or what the
     * driver last reported): FW_OK and *st, or FW_ERR_HAL when it cannot
     * say now (nothing is changed then). Optional: NULL = not known; the
     * node then raises no EMCY 0x8120 / 0x8140 and never reacts to a
     * bus-off (firmware/node/node_loop.h calls it once per step). */
    fw_err_t (*can_status)(void *ctx, fw_can_status_t *st);

    /* Whether the CAN controller is on a CAN FD bus (FD frames enabled, a
     * data bitrate set): the node then maps PDOs up to 64 bytes and sends
     * every PDO as an FD frame with BRS (docs/protocol.md, "CAN FD").
     * Asked once, when the node starts. Optional: NULL = classic CAN. */
    bool (*can_fd)(void *ctx);
} fw_hal_t;

/* Smallest storage area the core needs per instance (bytes). */
#define FW_HAL_NVM_MIN_SIZE 64u

#endif /* FW_HAL_H */
