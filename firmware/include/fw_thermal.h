/*
 * fw_thermal.h -- winding temperature estimate and thermal derating.
 *
 * Model: the winding sits above the temperature sensor by a rise dT that
 * follows first-order I^2R heating,
 *     d(dT)/dt = (k * I^2 - dT) / tau       (k in dC/A^2, tau in s)
 * and the estimate is  T_w = T_sensor + dT : the sensor corrects the model
 * (ambient, housing, cooling all enter through it), the model adds what the
 * sensor is too slow or too far away to see. Without a sensor the model
 * runs on ambient_dC.
 *
 * Derating: the current cap factor is 1 below start_dC, falls linearly to
 * 0 at max_dC (80 degC, the seed's maximum), and is 0 above:
 *     f = clip((max - T_w) / (max - start), 0, 1)
 * At T_w >= max_dC (or the sensor itself >= max_dC) over-temperature is
 * reported (the actuator latches the fault); a fault reset is accepted only
 * once T_w < max_dC - hyst_dC.
 *
 * Pure logic; O(1); no libm call.
 */
#ifndef FW_THERMAL_H
#define FW_THERMAL_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_types.h"

/* Safe bounds of the settable parameters (fw_thermal_check_params()). */
#define FW_THERMAL_START_MIN_DC 400   /* derating may not start below 40 degC */
#define FW_THERMAL_SPAN_MIN_DC 20     /* start at least 2 degC below max */
#define FW_THERMAL_MAX_MIN_DC 500     /* fault temperature within 50..80 degC */
#define FW_THERMAL_HYST_MIN_DC 10
#define FW_THERMAL_HYST_MAX_DC 300
#define FW_THERMAL_TAU_MIN_MS 1000u
#define FW_THERMAL_TAU_MAX_MS 3600000u
#define FW_THERMAL_RISE_MAX_DC_PER_A2 1000
#define FW_THERMAL_AMBIENT_MIN_DC (-400)
#define FW_THERMAL_AMBIENT_MAX_DC 600
/* A sensor reading outside this range is a failed sensor. */
#define FW_THERMAL_SENSOR_MIN_DC (-400)
#define FW_THERMAL_SENSOR_MAX_DC 1500

typedef struct fw_thermal_params {
    int16_t start_dC;        /* derating start, default FW_CFG_DERATE_START_DC */
    int16_t max_dC;          /* fault temperature, <= FW_CFG_TEMP_MAX_DC */
    int16_t hyst_dC;         /* fault reset below max - hyst */
    int16_t ambient_dC;      /* used when no sensor is fitted */
    uint32_t tau_ms;         /* winding thermal time constant */
    int32_t rise_dC_per_A2;  /* steady-state rise per A^2 */
} fw_thermal_params_t;

typedef struct fw_thermal {
    fw_thermal_params_t p;
    float rise_dC;     /* model state dT */
    float winding_dC;  /* estimate T_w */
    int16_t sensor_dC; /* last sensor reading (or ambient) */
    float factor;      /* derating factor 0..1 */
    bool over_temp;    /* T_w or sensor at/above max */
} fw_thermal_t;

/* The build's defaults (FW_CFG_* of fw_config.h). */
void fw_thermal_default_params(fw_thermal_params_t *p);

/* FW_OK, or which bound a parameter breaks: FW_ERR_TOO_HIGH (max above
 * FW_CFG_TEMP_MAX_DC, start too close to max, hysteresis/tau/rise/ambient
 * too high), FW_ERR_TOO_LOW (below the lower bounds). */
fw_err_t fw_thermal_check_params(const fw_thermal_params_t *p);

/* Start with dT = 0 at sensor_dC. Asserts the parameters are valid. */
void fw_thermal_init(fw_thermal_t *th, const fw_thermal_params_t *p, int16_t sensor_dC);

/* Change the parameters (checked as above, nothing changes on refusal);
 * the model state is kept. */
fw_err_t fw_thermal_set_params(fw_thermal_t *th, const fw_thermal_params_t *p);

/* Advance the model by dt_us with the measured current and the sensor
 * reading; updates the estimate, the derating factor and over_temp. */
void fw_thermal_update(fw_thermal_t *th, int16_t sensor_dC, int32_t current_mA, uint32_t dt_us);

/* Derating factor (0..1) of a temperature for the given parameters. */
float fw_thermal_factor_at(const fw_thermal_params_t *p, float temp_dC);

/* True when the estimate is below max - hyst (a fault reset may clear an
 * over-temperature fault). */
bool fw_thermal_cooled(const fw_thermal_t *th);

#endif /* FW_THERMAL_H */
