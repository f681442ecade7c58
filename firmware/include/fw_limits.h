/*
 * fw_limits.h -- software position limits of one actuator.
 *
 * Holds the seed's limits (the widest ever allowed) and the present ones
 * (narrowed at run time, never wider than the seed's), and clips a target
 * into them. When the actuator starts outside its range, the side it is on
 * becomes a ratchet: the effective limit there is the furthest-in position
 * reached so far, so only motion back toward the range is accepted, and the
 * ratchet follows the actuator in until it is inside.
 *
 * Pure logic, no HAL; every function is O(1) and may run in any context
 * that owns the instance.
 */
#ifndef FW_LIMITS_H
#define FW_LIMITS_H

#include <stddef.h>
#include <stdint.h>

#include "fw_fault.h"
#include "fw_types.h"

typedef struct fw_limits {
    int32_t seed_min_mdeg;   /* widest allowed (the seed's values) */
    int32_t seed_max_mdeg;
    int32_t min_mdeg;        /* present limits, within the seed's */
    int32_t max_mdeg;
    int32_t lo_mdeg;         /* effective lower limit: min, or the ratchet */
    int32_t hi_mdeg;         /* effective upper limit: max, or the ratchet */
} fw_limits_t;

/* Set the seed's limits (min < max) as both the widest and the present
 * limits; pos_mdeg is where the actuator is now (arms the ratchet when it is
 * outside). Asserts min < max. */
void fw_limits_init(fw_limits_t *lim, int32_t seed_min_mdeg, int32_t seed_max_mdeg,
                    int32_t pos_mdeg);

/* Set the present limits to [min, max], which must lie within the seed's:
 * FW_ERR_TOO_LOW when min is below the seed's minimum, FW_ERR_TOO_HIGH when
 * max is above the seed's maximum, FW_ERR_INVALID when min >= max. The
 * caller checks motion (see fw_actuator_set_pos_limits()). On refusal
 * nothing changes. pos_mdeg: where the actuator is (re-arms the ratchet). */
fw_err_t fw_limits_set(fw_limits_t *lim, int32_t min_mdeg, int32_t max_mdeg, int32_t pos_mdeg);

/* Follow the actuator (call once per tick with the reference position):
 * moves a ratchet inward with it and drops the ratchet once inside. Inline
 * (every tick), as fw_limits_clamp. */
static inline void fw_limits_track(fw_limits_t *lim, int32_t pos_mdeg)
{
    FW_ASSERT(lim != NULL);
    if (lim->hi_mdeg > lim->max_mdeg) {
        /* above the range: the ratchet follows the actuator down */
        const int32_t down = lim->hi_mdeg < pos_mdeg ? lim->hi_mdeg : pos_mdeg;
        lim->hi_mdeg = lim->max_mdeg > down ? lim->max_mdeg : down;
    }
    if (lim->lo_mdeg < lim->min_mdeg) {
        const int32_t up = lim->lo_mdeg > pos_mdeg ? lim->lo_mdeg : pos_mdeg;
        lim->lo_mdeg = lim->min_mdeg < up ? lim->min_mdeg : up;
    }
}

/* True when pos is outside the present [min, max]. */
bool fw_limits_outside(const fw_limits_t *lim, int32_t pos_mdeg);

/* Clip a target into the effective range. Writes the clipped value and
 * returns the limit bits (FW_LIMIT_POS_MIN / FW_LIMIT_POS_MAX from
 * fw_fault.h) of the side that clipped, 0 when the target was inside. */
static inline uint32_t fw_limits_clamp(const fw_limits_t *lim, int32_t target_mdeg,
                                       int32_t *out_mdeg)
{
    FW_ASSERT(lim != NULL && out_mdeg != NULL);
    if (target_mdeg > lim->hi_mdeg) {
        *out_mdeg = lim->hi_mdeg;
        return FW_LIMIT_POS_MAX;
    }
    if (target_mdeg < lim->lo_mdeg) {
        *out_mdeg = lim->lo_mdeg;
        return FW_LIMIT_POS_MIN;
    }
    *out_mdeg = target_mdeg;
    return 0u;
}

/* Would a target be refused because it leads further away from the range
 * while the actuator is outside (pos_mdeg above max and target above pos, or
 * the mirror)? FW_ERR_AWAY then, FW_OK otherwise. Inline: a CSP target
 * comes every cycle. */
static inline fw_err_t fw_limits_check_target(const fw_limits_t *lim, int32_t target_mdeg,
                                              int32_t pos_mdeg)
{
    FW_ASSERT(lim != NULL);
    if (pos_mdeg > lim->max_mdeg && target_mdeg > pos_mdeg) {
        return FW_ERR_AWAY;
    }
    if (pos_mdeg < lim->min_mdeg && target_mdeg < pos_mdeg) {
        return FW_ERR_AWAY;
    }
    return FW_OK;
}

#endif /* FW_LIMITS_H */
