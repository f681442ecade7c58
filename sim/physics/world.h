/*
 * world.h -- the whole simulated arm in one object: the arm model, six
 * joint plants and three finger plants, stepped together.
 *
 * Each step advances every plant with the loads (gravity torque, load
 * inertia) of the pose at the start of the step, then evaluates the arm at
 * the new pose: gravity and inertia for the next step, and the
 * accelerometer readings for this one (from the new positions, velocities
 * and the accelerations of the step). Node ids follow the project: 1..6
 * joints, 7..9 fingers. Pure C11, no I/O, no heap, no globals.
 */
#ifndef SP_WORLD_H
#define SP_WORLD_H

#include "arm.h"
#include "plant.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SP_WORLD_NODES 9
#define SP_WORLD_FINGERS 3

typedef struct sp_world {
    sp_arm_model_t model;
    sp_arm_state_t arm;
    sp_plant_t plant[SP_WORLD_NODES];
    double external_Nm[SP_ARM_JOINTS]; /* extra torque on each joint (a push) */
    uint64_t time_us;
} sp_world_t;

/* Start at rest: joints at pose_rad (arm angles), fingers at finger_rad
 * (finger motor angles; NULL = all open at 0), ambient_C everywhere; node k
 * draws its noise from seed and k. Node parameters: sp_plant_params_for_node.
 * SP_ERR_NULL, SP_ERR_NOT_FINITE, SP_ERR_RANGE (a pose outside a stop). */
sp_err_t sp_world_init(sp_world_t *w, const double pose_rad[SP_ARM_JOINTS],
                       const double finger_rad[SP_WORLD_FINGERS], double ambient_C,
                       uint64_t seed);

/* The plant of node_id 1..9 (NULL outside). */
sp_plant_t *sp_world_plant(sp_world_t *w, unsigned node_id);

/* Extra external torque on joint 1..6 from the next step on (N*m).
 * SP_ERR_RANGE for another joint, SP_ERR_NOT_FINITE. */
sp_err_t sp_world_set_external(sp_world_t *w, unsigned joint, double torque_Nm);

/* Advance everything by dt_us. */
void sp_world_step(sp_world_t *w, uint32_t dt_us);

/* Accelerometer of joint 1..6 in its actuator frame (m/s^2); SP_ERR_RANGE. */
sp_err_t sp_world_accel(const sp_world_t *w, unsigned joint, double out[3]);

#ifdef __cplusplus
}
#endif

#endif /* SP_WORLD_H */
