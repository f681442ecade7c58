/*
 * fw_torque.c -- torque sensor reading, zero offset, range check.
 */
#include "fw_torque.h"

#include <stddef.h>

void fw_torque_init(fw_torque_t *tq, int32_t offset_mNm, int32_t range_mNm, uint32_t sample_hz)
{
    FW_ASSERT(tq != NULL);
    FW_ASSERT(range_mNm > 0 && sample_hz > 0u);
    tq->offset_mNm = offset_mNm;
    tq->range_mNm = range_mNm;
    tq->filt_raw_mNm = 0.0f;
    const float dt_us = 1.0e6f / (float)sample_hz;
    tq->alpha = dt_us / ((float)FW_TORQUE_LPF_TAU_US + dt_us);
    tq->primed = false;
    tq->failed = false;
}

bool fw_torque_update(fw_torque_t *tq, int32_t raw_mNm)
{
    FW_ASSERT(tq != NULL);
    if (raw_mNm > tq->range_mNm || raw_mNm < -tq->range_mNm) {
        return false; /* implausible: not used; the caller counts it */
    }
    if (tq->primed) {
        tq->filt_raw_mNm += tq->alpha * ((float)raw_mNm - tq->filt_raw_mNm);
    } else {
        tq->filt_raw_mNm = (float)raw_mNm;
        tq->primed = true;
    }
    return true;
}

void fw_torque_fail(fw_torque_t *tq)
{
    FW_ASSERT(tq != NULL);
    tq->failed = true;
}


fw_err_t fw_torque_zero(fw_torque_t *tq)
{
    FW_ASSERT(tq != NULL);
    if (tq->failed || !tq->primed) {
        return FW_ERR_SENSOR;
    }
    tq->offset_mNm = fw_round_i32(tq->filt_raw_mNm);
    return FW_OK;
}

void fw_torque_clear(fw_torque_t *tq)
{
    FW_ASSERT(tq != NULL);
    tq->failed = false;
}
