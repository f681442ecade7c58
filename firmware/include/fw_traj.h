/*
 * fw_traj.h -- the reference trajectory: a point that moves toward a target
 * with bounded velocity (the speed cap) and bounded acceleration, and comes
 * to rest exactly on the target.
 *
 * Each step plans the braking to the target: the reference brakes as soon
 * as its stopping distance v^2 / (2 a) reaches the remaining gap, and lands
 * on the target with v = 0 without passing it. A target that jumps closer
 * than the stopping distance is passed (braking stays within the limit) and
 * approached again from the other side; the caller keeps the target within
 * the position limits, and since the stopping point never passes the
 * previous target, the reference never passes a limit.
 *
 * The position is kept as an integer mdeg plus a float fraction, so that
 * +-10 000 deg (1e7 mdeg, beyond a float's exact integers) loses no
 * resolution. Pure logic; O(1), no libm call.
 */
#ifndef FW_TRAJ_H
#define FW_TRAJ_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_types.h"

/* Flags returned by fw_traj_step(). */
#define FW_TRAJ_AT_SPEED_CAP 0x1u /* |v| was limited by vmax this step */
#define FW_TRAJ_AT_TARGET 0x2u    /* at rest on the target */

typedef struct fw_traj {
    int32_t pos_mdeg;  /* integer part of the reference position */
    float frac_mdeg;   /* fraction, in [0, 1) */
    float vel_mdeg_s;  /* reference velocity */
    float acc_mdeg_s2; /* acceleration used in the last step */
} fw_traj_t;

/* At rest at pos_mdeg. */
void fw_traj_init(fw_traj_t *tr, int32_t pos_mdeg);

/* One step of dt_s seconds toward target_mdeg with |v| <= vmax_mdeg_s and
 * |a| <= amax_mdeg_s2 (both > 0; asserts). Returns FW_TRAJ_* flags. */
uint32_t fw_traj_step(fw_traj_t *tr, int32_t target_mdeg, float vmax_mdeg_s,
                      float amax_mdeg_s2, float dt_s);

/* The same with hard_stop: the target is a position limit and must not be
 * passed even when it is closer than the stopping distance at amax (a limit
 * narrowed or an acceleration limit lowered in motion): the braking may then
 * exceed amax. fw_traj_step() is this with hard_stop = false. */
uint32_t fw_traj_step_bounded(fw_traj_t *tr, int32_t target_mdeg, float vmax_mdeg_s,
                              float amax_mdeg_s2, float dt_s, bool hard_stop);

/* Where the reference comes to rest braking at amax from now (mdeg,
 * rounded toward the direction of motion). */
int32_t fw_traj_stop_point(const fw_traj_t *tr, float amax_mdeg_s2);

/* Stop at once where it is (velocity 0); used when the drive holds back a
 * stalled reference or leaves the enabled state. */
void fw_traj_hold(fw_traj_t *tr);

/* Reference position as a float offset from base_mdeg (exact for offsets
 * within +-2^24 mdeg). Inline: the tick takes it three times. */
static inline float fw_traj_offset_from(const fw_traj_t *tr, int32_t base_mdeg)
{
    FW_ASSERT(tr != NULL);
    return (float)fw_sub_sat_i32(tr->pos_mdeg, base_mdeg) + tr->frac_mdeg;
}

#endif /* FW_TRAJ_H */
