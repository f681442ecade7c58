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

#ifdef __cplusplus
}
#endif

#endif /* SP_REF_PLANT_H */
