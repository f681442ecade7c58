/*
 * sim_board.c -- the firmware's HAL on the simulated arm (see sim_board.h).
 */
#include "sim_board.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fw_config.h"

#define RAD_TO_MDEG (180000.0 / 3.14159265358979323846)

static sb_board_t *B(void *ctx) { return (sb_board_t *)ctx; }
static sp_plant_t *P(void *ctx) { return sp_world_plant(B(ctx)->world, B(ctx)->node); }

/* round to int32, FW_ERR_SENSOR outside its range */
static fw_err_t to_i32(double x, int32_t *out)
{
    double r = nearbyint(x);
    if (!(r >= -2147483648.0 && r <= 2147483647.0))
        return FW_ERR_SENSOR;
    *out = (int32_t)r;
    return FW_OK;
}

static uint64_t rng_next(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

static double rng_gauss(uint64_t *s)
{
    double acc = 0.0;
    for (int k = 0; k < 12; k++)
        acc += (double)(rng_next(s) >> 11) * 0x1.0p-53;
    return acc - 6.0;
}

static fw_err_t hal_encoder(void *ctx, int32_t *pos_mdeg)
{
    if (B(ctx)->fail & SB_FAIL_ENCODER)
        return FW_ERR_SENSOR;
    const sp_plant_t *pl = P(ctx);
    double rad = sp_plant_counts_to_rad(&pl->p, sp_plant_encoder_counts(pl));
    return to_i32(rad * RAD_TO_MDEG, pos_mdeg);
}

static fw_err_t hal_current(void *ctx, int32_t *mA)
{
    if (B(ctx)->fail & SB_FAIL_CURRENT)
        return FW_ERR_SENSOR;
    return to_i32(sp_plant_current_A(P(ctx)) * 1000.0, mA);
}

static fw_err_t hal_temperature(void *ctx, int16_t *dC)
{
    if (B(ctx)->fail & SB_FAIL_TEMP)
        return FW_ERR_SENSOR;
    double r = nearbyint(sp_plant_temp_sensor_C(P(ctx)) * 10.0);
    if (!(r >= -32768.0 && r <= 32767.0))
        return FW_ERR_SENSOR;
    *dC = (int16_t)r;
    return FW_OK;
}

static fw_err_t hal_accel(void *ctx, int16_t raw[3])
{
    sb_board_t *b = B(ctx);
    if (b->fail & SB_FAIL_ACCEL)
        return FW_ERR_SENSOR;
    double f[3];
    if (sp_world_accel(b->world, b->node, f) != SP_OK)
        return FW_ERR_HAL;
    const double lsb_per_m_s2 = (double)FW_CFG_ACCEL_LSB_PER_G / SP_ARM_G;
    for (int k = 0; k < 3; k++) {
        double c = nearbyint(f[k] * lsb_per_m_s2 + b->accel_noise_lsb * rng_gauss(&b->rng));
        if (c > 32767.0)
            c = 32767.0;
        if (c < -32767.0)
            c = -32767.0;
        raw[k] = (int16_t)c;
    }
    return FW_OK;
}

static fw_err_t hal_torque(void *ctx, int32_t *mNm)
{
    if (B(ctx)->fail & SB_FAIL_TORQUE)
        return FW_ERR_SENSOR;
    return to_i32(sp_plant_torque_sensor_Nm(P(ctx)) * 1000.0, mNm);
}

static void hal_output_set(void *ctx, int32_t mA)
{
    sb_board_t *b = B(ctx);
    b->last_output_mA = mA;
    b->output_sets++;
    (void)sp_plant_set_current(P(ctx), (double)mA * 1e-3);
}

static void hal_output_enable(void *ctx, bool on)
{
    B(ctx)->output_on = on;
    sp_plant_enable(P(ctx), on);
}

static uint32_t hal_time(void *ctx) { return B(ctx)->now_us; }

static fw_err_t hal_nvm_read(void *ctx, uint32_t off, void *buf, size_t len)
{
    sb_board_t *b = B(ctx);
    if ((b->fail & SB_FAIL_NVM) || off > SB_NVM_SIZE || len > SB_NVM_SIZE - off)
        return FW_ERR_HAL;
    memcpy(buf, b->nvm + off, len);
    return FW_OK;
}

static fw_err_t hal_nvm_write(void *ctx, uint32_t off, const void *buf, size_t len)
{
    sb_board_t *b = B(ctx);
    if ((b->fail & SB_FAIL_NVM) || off > SB_NVM_SIZE || len > SB_NVM_SIZE - off)
        return FW_ERR_HAL;
    memcpy(b->nvm + off, buf, len);
    return FW_OK;
}

sp_err_t sb_board_init(sb_board_t *b, sp_world_t *w, unsigned node, uint64_t seed)
{
    if (b == NULL || w == NULL)
        return SP_ERR_NULL;
    if (node < 1u || node > SP_WORLD_NODES)
        return SP_ERR_RANGE;
    memset(b, 0, sizeof *b);
    b->world = w;
    b->node = node;
    b->rng = seed * 0x9E3779B97F4A7C15ull + node;
    if (b->rng == 0u)
        b->rng = 0x2545F4914F6CDD1Dull;
    b->accel_noise_lsb = 2.0;
    memset(b->nvm, 0xFF, sizeof b->nvm);
    return SP_OK;
}

void sb_board_hal(sb_board_t *b, fw_hal_t *hal)
{
    memset(hal, 0, sizeof *hal);
    hal->ctx = b;
    hal->encoder_read = hal_encoder;
    hal->current_read = hal_current;
    hal->temperature_read = hal_temperature;
    if (b->node <= SP_ARM_JOINTS) {
        hal->accel_read = hal_accel;
        hal->torque_read = hal_torque;
    }
    hal->output_set = hal_output_set;
    hal->output_enable = hal_output_enable;
    hal->time_us = hal_time;
    hal->nvm_read = hal_nvm_read;
    hal->nvm_write = hal_nvm_write;
}

void sb_board_set_time(sb_board_t *b, uint32_t now_us) { b->now_us = now_us; }

void sb_board_fail(sb_board_t *b, uint32_t mask) { b->fail = mask; }
