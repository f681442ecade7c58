/*
 * fw_torque.h -- torque sensor reading with its zero offset.
 *
 * torque = lowpass(raw) - offset. fw_torque_zero() stores the present
 * (filtered) raw reading as the offset; the actuator accepts the command
 * only when it is still and at the seed's zero pose (fw_actuator.h). A raw
 * reading beyond +-range_mNm, or a failed read, marks the sensor failed.
 *
 * Pure logic; O(1).
 */
#ifndef FW_TORQUE_H
#define FW_TORQUE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_types.h"

/* Low-pass time constant of the reading used for zeroing and reporting. */
#define FW_TORQUE_LPF_TAU_US 10000u

typedef struct fw_torque {
    int32_t offset_mNm;  /* zero offset, subtracted */
    int32_t range_mNm;   /* |raw| above this = failed */
    float filt_raw_mNm;  /* filtered raw reading */
    float alpha;         /* low-pass coefficient per sample */
    bool primed;
    bool failed;
} fw_torque_t;

/* Start with an offset (from storage, or 0) and a range (> 0, asserts). */
void fw_torque_init(fw_torque_t *tq, int32_t offset_mNm, int32_t range_mNm, uint32_t sample_hz);

/* Feed one raw sample; returns false (sample ignored) when out of range; the
 * caller decides when repeated failures mark the sensor failed. */
bool fw_torque_update(fw_torque_t *tq, int32_t raw_mNm);

/* Mark a failed read. */
void fw_torque_fail(fw_torque_t *tq);

/* Offset-corrected, filtered torque (mNm); inline (read every tick). */
static inline int32_t fw_torque_mNm(const fw_torque_t *tq)
{
    FW_ASSERT(tq != NULL);
    return fw_round_i32(tq->filt_raw_mNm) - tq->offset_mNm;
}

/* Store the present filtered raw reading as offset. FW_ERR_SENSOR when the
 * sensor failed or no sample was seen yet. */
fw_err_t fw_torque_zero(fw_torque_t *tq);

/* Clear the failed flag (fault reset). */
void fw_torque_clear(fw_torque_t *tq);

#endif /* FW_TORQUE_H */
