/*
 * fw_thermal.c -- I^2R winding model corrected by the temperature sensor,
 * and the derating of the current cap it drives.
 */
#include "fw_thermal.h"

#include <stddef.h>

#include "fw_config.h"

void fw_thermal_default_params(fw_thermal_params_t *p)
{
    FW_ASSERT(p != NULL);
    p->start_dC = FW_CFG_DERATE_START_DC;
    p->max_dC = FW_CFG_TEMP_MAX_DC;
    p->hyst_dC = FW_CFG_TEMP_HYST_DC;
    p->ambient_dC = 250;
    p->tau_ms = FW_CFG_THERMAL_TAU_MS;
    p->rise_dC_per_A2 = FW_CFG_THERMAL_RISE_DC_PER_A2;
}

fw_err_t fw_thermal_check_params(const fw_thermal_params_t *p)
{
    FW_ASSERT(p != NULL);
    if (p->max_dC > FW_CFG_TEMP_MAX_DC) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->max_dC < FW_THERMAL_MAX_MIN_DC) {
        return FW_ERR_TOO_LOW;
    }
    if (p->start_dC > p->max_dC - FW_THERMAL_SPAN_MIN_DC) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->start_dC < FW_THERMAL_START_MIN_DC) {
        return FW_ERR_TOO_LOW;
    }
    if (p->hyst_dC > FW_THERMAL_HYST_MAX_DC) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->hyst_dC < FW_THERMAL_HYST_MIN_DC) {
        return FW_ERR_TOO_LOW;
    }
    if (p->tau_ms > FW_THERMAL_TAU_MAX_MS) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->tau_ms < FW_THERMAL_TAU_MIN_MS) {
        return FW_ERR_TOO_LOW;
    }
    if (p->rise_dC_per_A2 > FW_THERMAL_RISE_MAX_DC_PER_A2) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->rise_dC_per_A2 < 0) {
        return FW_ERR_TOO_LOW;
    }
    if (p->ambient_dC > FW_THERMAL_AMBIENT_MAX_DC) {
        return FW_ERR_TOO_HIGH;
    }
    if (p->ambient_dC < FW_THERMAL_AMBIENT_MIN_DC) {
        return FW_ERR_TOO_LOW;
    }
    return FW_OK;
}

float fw_thermal_factor_at(const fw_thermal_params_t *p, float temp_dC)
{
    FW_ASSERT(p != NULL);
    const float start = (float)p->start_dC;
    const float max = (float)p->max_dC;
    if (temp_dC <= start) {
        return 1.0f;
    }
    if (temp_dC >= max) {
        return 0.0f;
    }
    return (max - temp_dC) / (max - start);
}

static inline void evaluate(fw_thermal_t *th)
{
    th->winding_dC = (float)th->sensor_dC + th->rise_dC;
    th->factor = fw_thermal_factor_at(&th->p, th->winding_dC);
    th->over_temp = th->winding_dC >= (float)th->p.max_dC || th->sensor_dC >= th->p.max_dC;
}

void fw_thermal_init(fw_thermal_t *th, const fw_thermal_params_t *p, int16_t sensor_dC)
{
    FW_ASSERT(th != NULL && p != NULL);
    FW_ASSERT(fw_thermal_check_params(p) == FW_OK);
    th->p = *p;
    th->rise_dC = 0.0f;
    th->sensor_dC = sensor_dC;
    evaluate(th);
}

fw_err_t fw_thermal_set_params(fw_thermal_t *th, const fw_thermal_params_t *p)
{
    FW_ASSERT(th != NULL && p != NULL);
    const fw_err_t err = fw_thermal_check_params(p);
    if (err != FW_OK) {
        return err;
    }
    th->p = *p;
    evaluate(th);
    return FW_OK;
}

void fw_thermal_update(fw_thermal_t *th, int16_t sensor_dC, int32_t current_mA, uint32_t dt_us)
{
    FW_ASSERT(th != NULL);
    const float i_a = (float)current_mA * 0.001f;
    const float target = (float)th->p.rise_dC_per_A2 * i_a * i_a;
    const float tau_us = (float)th->p.tau_ms * 1000.0f;
    float k = (float)dt_us / tau_us;
    if (k > 1.0f) {
        k = 1.0f; /* a step longer than tau settles (explicit Euler stays stable) */
    }
    th->rise_dC += (target - th->rise_dC) * k;
    th->sensor_dC = sensor_dC;
    evaluate(th);
}

bool fw_thermal_cooled(const fw_thermal_t *th)
{
    FW_ASSERT(th != NULL);
    const float threshold = (float)(th->p.max_dC - th->p.hyst_dC);
    return th->winding_dC < threshold && (float)th->sensor_dC < threshold;
}
