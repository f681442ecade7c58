/*
 * fake_hal.h -- a HAL for the unit tests: the test drives the sensors,
 * the fake records what the core did (outputs, call counts), and an
 * optional plant model closes the loop.
 */
#ifndef FAKE_HAL_H
#define FAKE_HAL_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_actuator.h"
#include "ref_plant.h"

typedef struct fake_hal {
    /* sensors, set by the test (or the plant) */
    int32_t pos_mdeg;
    fw_err_t enc_rc;
    int32_t current_mA;
    fw_err_t cur_rc;
    bool current_is_cmd; /* measured current = the last command (default) */
    int16_t temp_dC;
    fw_err_t temp_rc;
    int16_t accel_raw[3];
    fw_err_t accel_rc;
    bool accel_noise;    /* add a +-1 LSB dither (a real sensor's noise) */
    int32_t torque_mNm;
    fw_err_t torque_rc;
    /* storage */
    uint8_t nvm[128];
    fw_err_t nvm_rc;
    /* what the core did */
    int32_t out_mA;
    bool out_enabled;
    int32_t max_abs_out_mA;
    unsigned n_output_set;
    unsigned n_enable_on;
    unsigned n_enable_off;
    unsigned n_encoder_reads;
    unsigned n_nvm_writes;
    unsigned n_accel_reads;
    /* time and plant */
    uint32_t now_us;
    bool plant_on;
    sp_ref_plant_t plant; /* the reference plant of the type (sim/physics/ref_plant.h) */
    uint32_t dither;
} fake_hal_t;

/* Defaults: every sensor OK, 25.0 degC, accelerometer lying flat (+1 g on
 * z), torque 0, no plant. */
void fake_hal_init(fake_hal_t *f, int32_t pos_mdeg);

/* The HAL table; with_optional adds temperature, accelerometer, torque,
 * storage. */
fw_hal_t fake_hal_table(fake_hal_t *f, bool with_optional);

/* Switch the plant of the node's type on, starting at pos. */
void fake_hal_plant(fake_hal_t *f, fw_actuator_type_t type, int32_t pos_mdeg);

/* One tick: advance time by FW_CFG_TICK_US, run fw_actuator_tick, step the
 * plant with the current command. */
void fake_hal_step(fake_hal_t *f, fw_actuator_t *act);

/* n ticks. */
void fake_hal_run(fake_hal_t *f, fw_actuator_t *act, unsigned n);

/* Set up a node with the fake: default config, init, plant on at pos. */
void fake_hal_setup(fake_hal_t *f, fw_actuator_t *act, uint8_t node, int32_t pos_mdeg,
                    bool with_optional);

#endif /* FAKE_HAL_H */
