/*
 * fake_hal.c -- the unit tests' HAL.
 */
#include "fake_hal.h"

#include <check.h>
#include <math.h>
#include <string.h>

static fw_err_t enc(void *ctx, int32_t *pos)
{
    fake_hal_t *f = ctx;
    f->n_encoder_reads++;
    if (f->enc_rc != FW_OK) {
        return f->enc_rc;
    }
    *pos = f->pos_mdeg;
    return FW_OK;
}

static fw_err_t cur(void *ctx, int32_t *mA)
{
    fake_hal_t *f = ctx;
    if (f->cur_rc != FW_OK) {
        return f->cur_rc;
    }
    *mA = f->current_is_cmd ? f->out_mA : f->current_mA;
    return FW_OK;
}

static fw_err_t temp(void *ctx, int16_t *t)
{
    fake_hal_t *f = ctx;
    if (f->temp_rc != FW_OK) {
        return f->temp_rc;
    }
    *t = f->temp_dC;
    return FW_OK;
}

static fw_err_t accel(void *ctx, int16_t raw[3])
{
    fake_hal_t *f = ctx;
    f->n_accel_reads++;
    if (f->accel_rc != FW_OK) {
        return f->accel_rc;
    }
    for (int i = 0; i < 3; i++) {
        int32_t v = f->accel_raw[i];
        if (f->accel_noise) {
            f->dither = f->dither * 1103515245u + 12345u;
            v += (int32_t)((f->dither >> 16) % 3u) - 1;
            if (v > 32767) {
                v = 32767;
            }
            if (v < -32768) {
                v = -32768;
            }
        }
        raw[i] = (int16_t)v;
    }
    return FW_OK;
}

static fw_err_t torque(void *ctx, int32_t *mNm)
{
    fake_hal_t *f = ctx;
    if (f->torque_rc != FW_OK) {
        return f->torque_rc;
    }
    *mNm = f->torque_mNm;
    return FW_OK;
}

static void out_set(void *ctx, int32_t mA)
{
    fake_hal_t *f = ctx;
    f->n_output_set++;
    f->out_mA = mA;
    const int32_t a = mA < 0 ? -mA : mA;
    if (a > f->max_abs_out_mA) {
        f->max_abs_out_mA = a;
    }
}

static void out_enable(void *ctx, bool on)
{
    fake_hal_t *f = ctx;
    f->out_enabled = on;
    if (on) {
        f->n_enable_on++;
    } else {
        f->n_enable_off++;
    }
}

static fw_err_t nvm_read(void *ctx, uint32_t off, void *buf, size_t len)
{
    fake_hal_t *f = ctx;
    if (f->nvm_rc != FW_OK || off + len > sizeof(f->nvm)) {
        return FW_ERR_HAL;
    }
    memcpy(buf, &f->nvm[off], len);
    return FW_OK;
}

static fw_err_t nvm_write(void *ctx, uint32_t off, const void *buf, size_t len)
{
    fake_hal_t *f = ctx;
    if (f->nvm_rc != FW_OK || off + len > sizeof(f->nvm)) {
        return FW_ERR_HAL;
    }
    memcpy(&f->nvm[off], buf, len);
    f->n_nvm_writes++;
    return FW_OK;
}

static uint32_t time_us(void *ctx)
{
    const fake_hal_t *f = ctx;
    return f->now_us;
}

void fake_hal_init(fake_hal_t *f, int32_t pos_mdeg)
{
    memset(f, 0, sizeof(*f));
    f->pos_mdeg = pos_mdeg;
    f->current_is_cmd = true;
    f->temp_dC = 250;
    f->accel_raw[2] = (int16_t)FW_CFG_ACCEL_LSB_PER_G;
    f->accel_noise = true;
    f->now_us = 1000u;
    f->dither = 1u;
}

fw_hal_t fake_hal_table(fake_hal_t *f, bool with_optional)
{
    fw_hal_t h;
    memset(&h, 0, sizeof(h));
    h.ctx = f;
    h.encoder_read = enc;
    h.current_read = cur;
    h.output_set = out_set;
    h.output_enable = out_enable;
    h.time_us = time_us;
    if (with_optional) {
        h.temperature_read = temp;
        h.accel_read = accel;
        h.torque_read = torque;
        h.nvm_read = nvm_read;
        h.nvm_write = nvm_write;
    }
    return h;
}

void fake_hal_plant(fake_hal_t *f, fw_actuator_type_t type, int32_t pos_mdeg)
{
    sp_ref_plant_init(&f->plant, type, (double)pos_mdeg);
    f->plant_on = true;
    f->pos_mdeg = pos_mdeg;
}

void fake_hal_step(fake_hal_t *f, fw_actuator_t *act)
{
    f->now_us += FW_CFG_TICK_US;
    if (f->plant_on) {
        f->pos_mdeg = (int32_t)lround(f->plant.pos_mdeg);
    }
    fw_actuator_tick(act, f->now_us);
    if (f->plant_on) {
        sp_ref_plant_step(&f->plant, f->out_enabled ? f->out_mA : 0, 1.0 / (double)FW_CFG_TICK_HZ);
    }
}

void fake_hal_run(fake_hal_t *f, fw_actuator_t *act, unsigned n)
{
    for (unsigned k = 0; k < n; k++) {
        fake_hal_step(f, act);
    }
}

void fake_hal_setup(fake_hal_t *f, fw_actuator_t *act, uint8_t node, int32_t pos_mdeg,
                    bool with_optional)
{
    fake_hal_init(f, pos_mdeg);
    fw_actuator_cfg_t cfg;
    ck_assert_int_eq(fw_actuator_config_default(&cfg, node), FW_OK);
    fake_hal_plant(f, cfg.type, pos_mdeg);
    const fw_hal_t h = fake_hal_table(f, with_optional);
    ck_assert_int_eq(fw_actuator_init(act, &cfg, &h, f->now_us), FW_OK);
}
