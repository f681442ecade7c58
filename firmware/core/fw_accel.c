/*
 * fw_accel.c -- accelerometer calibration, low-pass filter and stuck /
 * saturation detection.
 */
#include "fw_accel.h"

#include <stddef.h>

#include "fw_config.h"

#define TWO_PI 6.28318531f

void fw_accel_cal_identity(fw_accel_cal_t *cal)
{
    FW_ASSERT(cal != NULL);
    for (uint8_t i = 0; i < 3u; i++) {
        cal->offset[i] = 0;
        cal->gain[i] = 1.0f;
        cal->map[i] = i;
        cal->sign[i] = 1;
    }
}

fw_err_t fw_accel_check_cal(const fw_accel_cal_t *cal)
{
    FW_ASSERT(cal != NULL);
    unsigned seen = 0u;
    for (unsigned i = 0; i < 3u; i++) {
        if (cal->map[i] > 2u || cal->sign[i] * cal->sign[i] != 1) {
            return FW_ERR_INVALID;
        }
        seen |= 1u << cal->map[i];
        const float g = cal->gain[i];
        if (g != g) {
            return FW_ERR_INVALID;
        }
    }
    if (seen != 7u) {
        return FW_ERR_INVALID; /* not a permutation */
    }
    for (unsigned i = 0; i < 3u; i++) {
        if (cal->gain[i] < FW_ACCEL_GAIN_MIN) {
            return FW_ERR_TOO_LOW;
        }
        if (cal->gain[i] > FW_ACCEL_GAIN_MAX) {
            return FW_ERR_TOO_HIGH;
        }
    }
    return FW_OK;
}

void fw_accel_init(fw_accel_t *acc, const fw_accel_cal_t *cal, uint32_t sample_hz)
{
    FW_ASSERT(acc != NULL && cal != NULL);
    FW_ASSERT(sample_hz > 0u);
    FW_ASSERT(fw_accel_check_cal(cal) == FW_OK);
    acc->cal = *cal;
    /* first-order low-pass: alpha = dt / (tau + dt), tau = 1 / (2 pi fc) */
    const float dt = 1.0f / (float)sample_hz;
    const float tau = 1.0f / (TWO_PI * (float)FW_CFG_ACCEL_LPF_HZ);
    acc->alpha = dt / (tau + dt);
    acc->scale_mm_s2 = FW_ACCEL_G_MM_S2 / (float)FW_CFG_ACCEL_LSB_PER_G;
    for (unsigned i = 0; i < 3u; i++) {
        acc->filt_mm_s2[i] = 0.0f;
        acc->last_raw[i] = 0;
    }
    acc->same_count = 0u;
    acc->sat_count = 0u;
    acc->status = 0u;
    acc->primed = false;
}

fw_err_t fw_accel_set_cal(fw_accel_t *acc, const fw_accel_cal_t *cal)
{
    FW_ASSERT(acc != NULL && cal != NULL);
    const fw_err_t err = fw_accel_check_cal(cal);
    if (err != FW_OK) {
        return err;
    }
    acc->cal = *cal;
    acc->primed = false; /* restart the filter on the new calibration */
    return FW_OK;
}

uint32_t fw_accel_update(fw_accel_t *acc, const int16_t raw[3])
{
    FW_ASSERT(acc != NULL && raw != NULL);
    bool same = acc->primed;
    bool sat = false;
    for (unsigned i = 0; i < 3u; i++) {
        if (raw[i] != acc->last_raw[i]) {
            same = false;
        }
        if (raw[i] >= FW_ACCEL_FULL_SCALE || raw[i] <= -FW_ACCEL_FULL_SCALE) {
            sat = true;
        }
        acc->last_raw[i] = raw[i];
    }
    acc->same_count = same ? acc->same_count + 1u : 0u;
    acc->sat_count = sat ? acc->sat_count + 1u : 0u;
    if (acc->same_count >= (uint32_t)FW_CFG_ACCEL_STUCK_SAMPLES) {
        acc->status |= FW_ACCEL_STUCK;
    }
    if (acc->sat_count >= (uint32_t)FW_CFG_ACCEL_SAT_SAMPLES) {
        acc->status |= FW_ACCEL_SATURATED;
    }

    for (unsigned i = 0; i < 3u; i++) {
        const uint8_t ch = acc->cal.map[i];
        const float counts = (float)((int32_t)raw[ch] - (int32_t)acc->cal.offset[ch]);
        const float a = (float)acc->cal.sign[i] * acc->cal.gain[i] * counts * acc->scale_mm_s2;
        if (acc->primed) {
            acc->filt_mm_s2[i] += acc->alpha * (a - acc->filt_mm_s2[i]);
        } else {
            acc->filt_mm_s2[i] = a;
        }
    }
    acc->primed = true;
    return acc->status;
}


void fw_accel_read_m_s2(const fw_accel_t *acc, float out[3])
{
    FW_ASSERT(acc != NULL && out != NULL);
    for (unsigned i = 0; i < 3u; i++) {
        out[i] = acc->filt_mm_s2[i] * 0.001f;
    }
}

void fw_accel_clear(fw_accel_t *acc)
{
    FW_ASSERT(acc != NULL);
    acc->status = 0u;
    acc->same_count = 0u;
    acc->sat_count = 0u;
}
