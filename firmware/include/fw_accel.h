/*
 * fw_accel.h -- accelerometer readout: calibration, low-pass filter and
 * detection of a stuck or saturated sensor.
 *
 * The actuator frame A (every actuator the same): a right-handed frame
 * fixed to the actuator's housing (the side the accelerometer's board is
 * mounted on),
 *   z_A  along the actuator's rotation axis, pointing so that a positive
 *        rotation of the output (the seed's positive direction, Figure 5)
 *        is counter-clockwise about +z_A (right-hand rule);
 *   x_A  perpendicular to z_A, toward the housing's cable exit (the
 *        reference mark of the housing);
 *   y_A  = z_A x x_A.
 * At rest the reading is the reaction to gravity: +9.81 m/s^2 along the
 * axis pointing up (a sensor lying flat with z_A up reads (0, 0, +9.81)).
 *
 * Calibration maps the chip's raw axes into A:
 *   a_A[i] = sign[i] * gain[i] * (raw[map[i]] - offset[map[i]]) * g / lsb_per_g
 * where map[] is a permutation of {0, 1, 2}, sign[i] is +1 or -1, gain[i]
 * within [FW_ACCEL_GAIN_MIN, FW_ACCEL_GAIN_MAX] and offset in raw counts.
 * The calibrated value then passes a first-order low-pass filter
 * (FW_CFG_ACCEL_LPF_HZ).
 *
 * Failure detection on the raw samples: all three axes unchanged for
 * FW_CFG_ACCEL_STUCK_SAMPLES samples = stuck; any axis at full scale
 * (<= -32767 or >= +32767) for FW_CFG_ACCEL_SAT_SAMPLES samples in a row =
 * saturated. Either latches FW_ACCEL_STUCK / FW_ACCEL_SATURATED in the
 * status (the actuator turns it into FW_FAULT_ACCEL); fw_accel_clear()
 * re-arms.
 *
 * Pure logic; O(1); no libm call in the update.
 */
#ifndef FW_ACCEL_H
#define FW_ACCEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_types.h"

#define FW_ACCEL_GAIN_MIN 0.5f
#define FW_ACCEL_GAIN_MAX 2.0f
#define FW_ACCEL_FULL_SCALE 32767

/* status bits */
#define FW_ACCEL_STUCK 0x1u
#define FW_ACCEL_SATURATED 0x2u
#define FW_ACCEL_READ_FAILED 0x4u

/* standard gravity, mm/s^2 */
#define FW_ACCEL_G_MM_S2 9806.65f

typedef struct fw_accel_cal {
    int16_t offset[3]; /* raw counts, per chip axis */
    float gain[3];     /* per actuator axis */
    uint8_t map[3];    /* actuator axis i reads chip axis map[i] */
    int8_t sign[3];    /* +1 or -1 per actuator axis */
} fw_accel_cal_t;

typedef struct fw_accel {
    fw_accel_cal_t cal;
    float alpha;          /* low-pass coefficient per sample */
    float scale_mm_s2;    /* mm/s^2 per raw count (g / lsb_per_g) */
    float filt_mm_s2[3];  /* filtered reading, actuator frame */
    int16_t last_raw[3];
    uint32_t same_count;  /* consecutive unchanged samples */
    uint32_t sat_count;   /* consecutive saturated samples */
    uint32_t status;      /* FW_ACCEL_* latched bits */
    bool primed;          /* first sample seen */
} fw_accel_t;

/* Identity calibration: no offset, gain 1, chip axes = actuator axes. */
void fw_accel_cal_identity(fw_accel_cal_t *cal);

/* FW_OK, FW_ERR_INVALID (map not a permutation, sign not +-1, NaN gain),
 * FW_ERR_TOO_LOW / FW_ERR_TOO_HIGH (gain outside [0.5, 2]). */
fw_err_t fw_accel_check_cal(const fw_accel_cal_t *cal);

/* Start with a checked calibration (asserts it is valid). sample_hz is the
 * rate fw_accel_update() is called at (the tick rate). */
void fw_accel_init(fw_accel_t *acc, const fw_accel_cal_t *cal, uint32_t sample_hz);

/* Change the calibration (checked; nothing changes on refusal). */
fw_err_t fw_accel_set_cal(fw_accel_t *acc, const fw_accel_cal_t *cal);

/* Feed one raw sample. Returns the status bits (latched). */
uint32_t fw_accel_update(fw_accel_t *acc, const int16_t raw[3]);

/* Filtered reading in mm/s^2 (rounded), actuator frame; inline (read every
 * tick). */
static inline void fw_accel_read_mm_s2(const fw_accel_t *acc, int32_t out[3])
{
    FW_ASSERT(acc != NULL && out != NULL);
    /* one statement per axis: inlined, the three stay in registers */
    out[0] = fw_round_i32(acc->filt_mm_s2[0]);
    out[1] = fw_round_i32(acc->filt_mm_s2[1]);
    out[2] = fw_round_i32(acc->filt_mm_s2[2]);
}

/* Filtered reading in m/s^2, actuator frame. */
void fw_accel_read_m_s2(const fw_accel_t *acc, float out[3]);

/* Clear the latched status and the counters (fault reset). */
void fw_accel_clear(fw_accel_t *acc);

#endif /* FW_ACCEL_H */
