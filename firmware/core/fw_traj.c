/*
 * fw_traj.c -- bounded-velocity, bounded-acceleration reference that comes
 * to rest exactly on its target.
 */
#include "fw_traj.h"

#include <stddef.h>

static float absf(float x) { return x < 0.0f ? -x : x; }

/* Largest int32 not above x, for |x| well inside the int32 range. */
static int32_t floor_i32(float x)
{
    int32_t i = (int32_t)x;
    if ((float)i > x) {
        i -= 1;
    }
    return i;
}

void fw_traj_init(fw_traj_t *tr, int32_t pos_mdeg)
{
    FW_ASSERT(tr != NULL);
    tr->pos_mdeg = pos_mdeg;
    tr->frac_mdeg = 0.0f;
    tr->vel_mdeg_s = 0.0f;
    tr->acc_mdeg_s2 = 0.0f;
}

void fw_traj_hold(fw_traj_t *tr)
{
    FW_ASSERT(tr != NULL);
    tr->vel_mdeg_s = 0.0f;
    tr->acc_mdeg_s2 = 0.0f;
}

static void land(fw_traj_t *tr, int32_t target_mdeg)
{
    tr->pos_mdeg = target_mdeg;
    tr->frac_mdeg = 0.0f;
    tr->vel_mdeg_s = 0.0f;
}

/* The next speed (signed) when moving toward the target at speed > 0, dist
 * away: accelerate (or cruise at the cap) if braking at amax from the next
 * step still stops on the target; else keep the speed if that is still
 * feasible; else brake now. *braking: a braking that stops on the target. */
static float speed_toward(float v, float dir, float speed, float dist, float dv, float vmax_mdeg_s,
                          float amax_mdeg_s2, float dt_s, bool hard_stop, bool *braking)
{
    float s_acc = speed + dv;
    if (s_acc > vmax_mdeg_s) {
        s_acc = speed > vmax_mdeg_s ? speed : vmax_mdeg_s;
    }
    const float two_a = 2.0f * amax_mdeg_s2;
    const float d_acc = dist - 0.5f * (speed + s_acc) * dt_s;
    const float d_cru = dist - speed * dt_s;
    if (d_acc > 0.0f && s_acc * s_acc <= two_a * d_acc) {
        return dir * s_acc;
    }
    if (d_cru > 0.0f && speed * speed <= two_a * d_cru) {
        return v;
    }
    /* the braking point: a constant deceleration that stops exactly on the
     * target (with trapezoidal integration it stays constant from step to
     * step) */
    float ab = (speed * speed) / (2.0f * dist);
    if (!hard_stop && ab > 1.5f * amax_mdeg_s2) {
        /* the target jumped closer than the stopping distance: brake at the
         * limit and pass it (approached again afterwards) */
        ab = amax_mdeg_s2;
    } else {
        *braking = true;
    }
    const float sn = speed - ab * dt_s;
    return dir * (sn > 0.0f ? sn : 0.0f);
}

/* The speed cap: never above vmax; a cap lowered in motion is reached by
 * braking at the acceleration limit. Sets FW_TRAJ_AT_SPEED_CAP in *flags. */
static float cap_speed(float vn, float v, float dv, float vmax_mdeg_s, uint32_t *flags)
{
    if (vn > vmax_mdeg_s) {
        vn = (v > vmax_mdeg_s && v - dv > vmax_mdeg_s) ? v - dv : vmax_mdeg_s;
        *flags |= FW_TRAJ_AT_SPEED_CAP;
    } else if (vn < -vmax_mdeg_s) {
        vn = (v < -vmax_mdeg_s && v + dv < -vmax_mdeg_s) ? v + dv : -vmax_mdeg_s;
        *flags |= FW_TRAJ_AT_SPEED_CAP;
    }
    if (absf(vn) >= vmax_mdeg_s * 0.999f) {
        *flags |= FW_TRAJ_AT_SPEED_CAP;
    }
    return vn;
}

/* Moves the reference by dp (whole mdeg and the fraction) at the new speed. */
static void advance(fw_traj_t *tr, float dp, float v, float vn, float dt_s)
{
    const float f = tr->frac_mdeg + dp;
    const int32_t whole = floor_i32(f);
    tr->pos_mdeg += whole;
    tr->frac_mdeg = f - (float)whole;
    if (tr->frac_mdeg >= 1.0f) { /* rounding at the edge */
        tr->pos_mdeg += 1;
        tr->frac_mdeg = 0.0f;
    } else if (tr->frac_mdeg < 0.0f) {
        tr->frac_mdeg = 0.0f;
    }
    tr->acc_mdeg_s2 = (vn - v) / dt_s;
    tr->vel_mdeg_s = vn;
}

uint32_t fw_traj_step_bounded(fw_traj_t *tr, int32_t target_mdeg, float vmax_mdeg_s,
                              float amax_mdeg_s2, float dt_s, bool hard_stop)
{
    FW_ASSERT(tr != NULL);
    FW_ASSERT(vmax_mdeg_s > 0.0f && amax_mdeg_s2 > 0.0f && dt_s > 0.0f);

    const float v = tr->vel_mdeg_s;
    const float dv = amax_mdeg_s2 * dt_s;
    const float gap = fw_traj_offset_from(tr, target_mdeg) * -1.0f;
    uint32_t flags = 0u;

    /* At rest on the target (within what one step of acceleration moves). */
    if (absf(v) <= dv && absf(gap) <= 0.5f * dv * dt_s + 1e-3f) {
        land(tr, target_mdeg);
        tr->acc_mdeg_s2 = 0.0f;
        return FW_TRAJ_AT_TARGET;
    }

    const float dir = gap > 0.0f ? 1.0f : -1.0f;
    const float speed = v * dir; /* > 0 when moving toward the target */
    const float dist = gap * dir;
    bool braking = false;
    /* at rest or moving away: accelerate toward the target */
    float vn = speed <= 0.0f ? v + dir * dv
                             : speed_toward(v, dir, speed, dist, dv, vmax_mdeg_s, amax_mdeg_s2,
                                            dt_s, hard_stop, &braking);
    vn = cap_speed(vn, v, dv, vmax_mdeg_s, &flags);

    const float dp = 0.5f * (v + vn) * dt_s;
    if (speed > 0.0f && dp * dir >= dist && (braking || speed <= dv)) {
        /* arriving: land on the target, never past it */
        tr->acc_mdeg_s2 = -v / dt_s;
        land(tr, target_mdeg);
        return flags | FW_TRAJ_AT_TARGET;
    }
    advance(tr, dp, v, vn, dt_s);
    return flags;
}

uint32_t fw_traj_step(fw_traj_t *tr, int32_t target_mdeg, float vmax_mdeg_s, float amax_mdeg_s2,
                      float dt_s)
{
    return fw_traj_step_bounded(tr, target_mdeg, vmax_mdeg_s, amax_mdeg_s2, dt_s, false);
}

int32_t fw_traj_stop_point(const fw_traj_t *tr, float amax_mdeg_s2)
{
    FW_ASSERT(tr != NULL);
    FW_ASSERT(amax_mdeg_s2 > 0.0f);
    const float v = tr->vel_mdeg_s;
    const float d = v * absf(v) / (2.0f * amax_mdeg_s2) + tr->frac_mdeg;
    const float lim = 2.0e9f;
    const float dc = d > lim ? lim : (d < -lim ? -lim : d);
    int32_t whole = floor_i32(dc);
    if (v > 0.0f && (float)whole < dc) {
        whole += 1; /* round toward the direction of motion */
    }
    /* pos + whole, saturated */
    return fw_sub_sat_i32(tr->pos_mdeg, whole == INT32_MIN ? INT32_MAX : -whole);
}
