/*
 * ref_plant.h -- the reference plant of each actuator type: the plant the
 * firmware core's default gains are tuned on (docs/firmware.md), in one
 * place for every program that closes the core's loop on it: the linux-node
 * board, the unit tests' fake HAL, the self-test scenario (host and
 * Cortex-M4F) and the benches.
 *
 *   dv/dt = k * i - v / tau - load,   dp/dt = v,   torque = kt * i
 *
 * p in mdeg, v in mdeg/s, i in mA; k, tau and kt per type from
 * firmware/od/jaco2_arm.py (REF_PLANT_*, generated into jaco2_arm.h as
 * JACO2_*_REF_*), where fw_config.c takes the same k for the default gains. Optional: a constant load, a wall the output cannot
 * pass from below, a frozen output (disconnected: nothing moves).
 *
 * Not the simulator's actuator physics (sim/physics/plant.h: motor, gears,
 * friction, heat, sensors); a controller tuning model. Pure C11, no heap,
 * no globals, no libm; double precision, the same results on every target
 * built with -ffp-contract=off (the x86-64 host and the Cortex-M4F, whose
 * doubles are computed in software).
 */
#ifndef SP_REF_PLANT_H
#define SP_REF_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "jaco2_arm.h"
#include "fw_hal.h"
#include "fw_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Semi-implicit Euler sub-steps per sp_ref_plant_step(): the plant is
 * continuous, the controller is not. */
#define SP_REF_PLANT_SUBSTEPS 10

typedef struct sp_ref_plant {
    /* parameters (sp_ref_plant_init: the type's reference values) */
    double k_acc;         /* mdeg/s^2 per mA */
    double tau_s;         /* viscous friction time constant */
    double kt_mNm_per_mA; /* output torque per mA */
    /* state */
    double pos_mdeg;
    double vel_mdeg_s;
    /* what a test or a board may set */
    double load_mdeg_s2;  /* constant disturbance (gravity, a push), subtracted */
    bool frozen;          /* output disconnected: nothing moves */
    bool wall_on;
    double wall_mdeg;     /* the output cannot pass this (from below) */
} sp_ref_plant_t;

/* The reference plant of `type` at rest at pos_mdeg, no load, no wall. */
void sp_ref_plant_init(sp_ref_plant_t *p, fw_actuator_type_t type, double pos_mdeg);

/* Advance by dt_s seconds with current_mA applied (0 when the power stage
 * is off), in SP_REF_PLANT_SUBSTEPS sub-steps. */
void sp_ref_plant_step(sp_ref_plant_t *p, int32_t current_mA, double dt_s);

/* The output torque at current_mA (what a torque sensor reads), mNm,
 * truncated toward zero. */
int32_t sp_ref_plant_torque_mNm(const sp_ref_plant_t *p, int32_t current_mA);

/* ---- the plant behind a power stage, as a board's HAL sees it ----------- */

/* The reference plant behind an ideal power stage: what the boards that run
 * the node on the reference plant (qemu-mps2, stm32g4, linux-node) read and
 * drive through their HAL. The current is the command while the stage is on
 * and 0 while it is off; the torque sensor reads the plant's torque at that
 * current plus its zero error; a failing encoder (a fault injected from
 * outside) makes encoder_read fail. */
typedef struct sp_ref_stage {
    sp_ref_plant_t plant;
    int32_t cmd_mA;            /* the core's last command (output_set) */
    bool on;                   /* the power stage (output_enable) */
    bool encoder_fail;         /* encoder_read answers FW_ERR_SENSOR */
    int32_t torque_offset_mNm; /* the torque sensor's reading at rest */
} sp_ref_stage_t;

/* Sets hal's encoder_read, current_read, torque_read, output_set and
 * output_enable to the stage's. hal->ctx must point at an sp_ref_stage_t or
 * at a struct whose first member is one (C11 6.7.2.1: a pointer to a struct
 * is a pointer to its first member); a board checks that with
 * SP_REF_STAGE_FIRST(board_type, member). */
void sp_ref_stage_hal(fw_hal_t *hal);
#define SP_REF_STAGE_FIRST(type, member) \
    _Static_assert(offsetof(type, member) == 0, "sp_ref_stage_hal: the stage must be the HAL context's first member")

/* The current the stage puts through the plant, mA. */
int32_t sp_ref_stage_current_mA(const sp_ref_stage_t *s);

/* Advance the plant by dt_s seconds at the stage's current. */
void sp_ref_stage_step(sp_ref_stage_t *s, double dt_s);

#ifdef __cplusplus
}
#endif

#endif /* SP_REF_PLANT_H */
