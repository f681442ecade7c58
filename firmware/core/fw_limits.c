/*
 * fw_limits.c -- software position limits with the "only motion back"
 * ratchet for an actuator that is outside its range.
 */
#include "fw_limits.h"

#include "fw_fault.h"

#include <stddef.h>


/* Effective limits: the present ones, or the ratchet on the side the
 * actuator is outside of (the ratchet only ever moves inward). */
static void arm(fw_limits_t *lim, int32_t pos_mdeg)
{
    lim->lo_mdeg = (pos_mdeg < lim->min_mdeg) ? pos_mdeg : lim->min_mdeg;
    lim->hi_mdeg = (pos_mdeg > lim->max_mdeg) ? pos_mdeg : lim->max_mdeg;
}

void fw_limits_init(fw_limits_t *lim, int32_t seed_min_mdeg, int32_t seed_max_mdeg,
                    int32_t pos_mdeg)
{
    FW_ASSERT(lim != NULL);
    FW_ASSERT(seed_min_mdeg < seed_max_mdeg);
    lim->seed_min_mdeg = seed_min_mdeg;
    lim->seed_max_mdeg = seed_max_mdeg;
    lim->min_mdeg = seed_min_mdeg;
    lim->max_mdeg = seed_max_mdeg;
    arm(lim, pos_mdeg);
}

fw_err_t fw_limits_set(fw_limits_t *lim, int32_t min_mdeg, int32_t max_mdeg, int32_t pos_mdeg)
{
    FW_ASSERT(lim != NULL);
    if (min_mdeg < lim->seed_min_mdeg) {
        return FW_ERR_TOO_LOW;
    }
    if (max_mdeg > lim->seed_max_mdeg) {
        return FW_ERR_TOO_HIGH;
    }
    if (min_mdeg >= max_mdeg) {
        return FW_ERR_INVALID;
    }
    lim->min_mdeg = min_mdeg;
    lim->max_mdeg = max_mdeg;
    arm(lim, pos_mdeg);
    return FW_OK;
}

bool fw_limits_outside(const fw_limits_t *lim, int32_t pos_mdeg)
{
    FW_ASSERT(lim != NULL);
    return pos_mdeg < lim->min_mdeg || pos_mdeg > lim->max_mdeg;
}
