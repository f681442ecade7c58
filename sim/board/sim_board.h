/*
 * sim_board.h -- the simulated board: the firmware core's HAL (fw_hal.h)
 * implemented against the simulated arm's physics (sim/physics), so that a
 * simulated actuator runs exactly the core a real board would.
 *
 * One sb_board_t per node (1..9) of an sp_world_t. The board converts
 * between the plant's SI units and the HAL's integers exactly as a real
 * board's drivers would:
 *   encoder_read      motor-shaft counts -> absolute output mdeg (rounded)
 *   current_read      winding current -> mA (rounded)
 *   temperature_read  sensor sample -> 0.1 degC (rounded)
 *   accel_read        specific force in the actuator frame -> raw counts,
 *                     FW_CFG_ACCEL_LSB_PER_G per g, chip axes = actuator
 *                     axes (identity calibration), seeded noise of a few
 *                     counts (a real chip is never bit-still; the core
 *                     takes a frozen reading for a stuck sensor), saturated
 *                     at +-32767; joints only
 *   torque_read       torque-sensor sample -> mNm (rounded); joints only
 *   output_set        mA -> the plant's current command
 *   output_enable     the plant's power stage
 *   time_us           the board's clock (sb_board_set_time)
 *   nvm_read/write    SB_NVM_SIZE bytes of RAM per board
 * can_send / can_receive are left NULL: the bus is the protocol layer's
 * (sim/bus). A failure of any sensor can be injected (sb_board_fail()).
 *
 * Pure C11, no I/O, no heap, no globals. The caller steps the world and
 * ticks the firmware: per period, set the time, fw_actuator_tick() on every
 * node, then sp_world_step().
 */
#ifndef SB_BOARD_H
#define SB_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_hal.h"
#include "world.h"

#define SB_NVM_SIZE 256u

/* Injectable failures (sb_board_fail): the read returns FW_ERR_SENSOR. */
#define SB_FAIL_ENCODER 0x01u
#define SB_FAIL_CURRENT 0x02u
#define SB_FAIL_TEMP 0x04u
#define SB_FAIL_ACCEL 0x08u
#define SB_FAIL_TORQUE 0x10u
#define SB_FAIL_NVM 0x20u

typedef struct sb_board {
    sp_world_t *world;
    unsigned node;          /* 1..9 */
    uint32_t now_us;
    uint64_t rng;
    double accel_noise_lsb; /* standard deviation in raw counts, default 2 */
    uint32_t fail;          /* SB_FAIL_* */
    uint8_t nvm[SB_NVM_SIZE];
    /* what the firmware did, for tests and telemetry */
    int32_t last_output_mA;
    bool output_on;
    uint32_t output_sets;
} sb_board_t;

/* Bind a board to node 1..9 of a world. SP_ERR_NULL, SP_ERR_RANGE. The NVM
 * starts erased (0xFF). seed feeds the accelerometer noise. */
sp_err_t sb_board_init(sb_board_t *b, sp_world_t *w, unsigned node, uint64_t seed);

/* Fill a HAL table for this board (accel_read and torque_read NULL on a
 * finger: not fitted). */
void sb_board_hal(sb_board_t *b, fw_hal_t *hal);

void sb_board_set_time(sb_board_t *b, uint32_t now_us);

/* Make the reads in mask fail (FW_ERR_SENSOR; NVM: FW_ERR_HAL) from now
 * on; 0 heals them. */
void sb_board_fail(sb_board_t *b, uint32_t mask);

#endif /* SB_BOARD_H */
