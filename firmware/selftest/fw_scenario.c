/* fw_scenario.c -- see fw_scenario.h. */
#include "fw_scenario.h"

#include <stdbool.h>
#include <stddef.h>

#include "fw_actuator.h"
#include "line.h"
#include "ref_plant.h"

/* The reference plant of the actuator's type (sim/physics/ref_plant.h)
 * behind a power stage; the same double operations on every target (the
 * build turns off floating-point contraction, so no target fuses a
 * multiply-add). */
typedef struct plant {
    sp_ref_plant_t ref;
    int32_t cmd_mA;
    bool on;
    uint32_t noise;     /* LCG state: 1 LSB of accelerometer noise, as a real chip has */
} plant_t;

static fw_err_t p_encoder(void *ctx, int32_t *pos_mdeg)
{
    const plant_t *p = ctx;
    *pos_mdeg = (int32_t)p->ref.pos_mdeg;
    return FW_OK;
}

static fw_err_t p_current(void *ctx, int32_t *mA)
{
    const plant_t *p = ctx;
    *mA = p->on ? p->cmd_mA : 0;
    return FW_OK;
}

static fw_err_t p_temperature(void *ctx, int16_t *dC)
{
    (void)ctx;
    *dC = 300; /* 30.0 degC */
    return FW_OK;
}

static fw_err_t p_accel(void *ctx, int16_t raw[3])
{
    plant_t *p = ctx;
    for (unsigned k = 0; k < 3u; k++) {
        p->noise = p->noise * 1664525u + 1013904223u;
        raw[k] = (int16_t)((p->noise >> 30) & 1u); /* 0 or 1 LSB */
    }
    raw[2] = (int16_t)(raw[2] + 16384); /* 1 g at +-2 g full scale */
    return FW_OK;
}

static fw_err_t p_torque(void *ctx, int32_t *mNm)
{
    (void)ctx;
    *mNm = 120;
    return FW_OK;
}

static void p_output(void *ctx, int32_t mA)
{
    plant_t *p = ctx;
    p->cmd_mA = mA;
}

static void p_enable(void *ctx, bool on)
{
    plant_t *p = ctx;
    p->on = on;
}

static uint32_t fnv1a(uint32_t h, int32_t v)
{
    uint32_t u = (uint32_t)v;
    for (unsigned i = 0; i < 4u; i++) {
        h ^= (u >> (8u * i)) & 0xFFu;
        h *= 16777619u;
    }
    return h;
}

/* What one node's run leaves to report. */
typedef struct node_result {
    int32_t peak_speed, peak_current;
    uint32_t hash;
    bool ok;
} node_result_t;

static int32_t max_abs(int32_t peak, int32_t v)
{
    return v < 0 ? (-v > peak ? -v : peak) : (v > peak ? v : peak);
}

/* Drives node's actuator on the reference plant for ticks: out past its
 * upper limit, then back. */
static void run_node(fw_actuator_t *act, const fw_actuator_cfg_t *cfg, plant_t *plant,
                     uint32_t ticks, node_result_t *r)
{
    const double dt_s = 1.0 / (double)FW_CFG_TICK_HZ;
    const bool finger = cfg->type == FW_TYPE_FINGER;
    uint32_t now = 1000u;
    int32_t lo = 0, hi = 0;
    fw_actuator_pos_limits(act, &lo, &hi);
    /* Past the upper limit (joints with +-10000 deg: 90 deg up). */
    int32_t far = hi < JACO2_BIG_POS_MAX_MDEG ? hi + 20000 : 270000;
    int32_t back = finger ? 2000000 : 150000;
    uint32_t h = 2166136261u;
    int32_t peak_speed = 0, peak_current = 0;
    bool outside = false;
    for (uint32_t t = 0; t < ticks; t++) {
        if (t % 100u == 0u) {
            (void)fw_actuator_set_target(act, t < (ticks * 2u) / 3u ? far : back, now);
        }
        fw_actuator_tick(act, now);
        sp_ref_plant_step(&plant->ref, plant->on ? plant->cmd_mA : 0, dt_s);
        now += 1000000u / FW_CFG_TICK_HZ;
        int32_t pos = fw_actuator_position_mdeg(act);
        int32_t i = fw_actuator_current_cmd_mA(act);
        h = fnv1a(fnv1a(h, pos), i);
        peak_speed = max_abs(peak_speed, fw_actuator_ref_velocity_mdeg_s(act));
        peak_current = max_abs(peak_current, i);
        outside = outside || pos < lo - 500 || pos > hi + 500;
    }
    r->peak_speed = peak_speed;
    r->peak_current = peak_current;
    r->hash = h;
    r->ok = !outside && peak_speed <= fw_actuator_speed_cap_mdeg_s(act) &&
            peak_current <= cfg->current_cap_mA && fw_actuator_faults(act) == 0u;
}

static void emit_result(uint8_t node, const fw_actuator_t *act, const node_result_t *r,
                        fw_scenario_emit_fn emit, void *user)
{
    line_t l = {.n = 0};
    line_put_s(&l, "node ");
    line_put_u(&l, node, 10u);
    line_put_s(&l, ": pos_mdeg=");
    line_put_i(&l, fw_actuator_position_mdeg(act));
    line_put_s(&l, " peak_speed_mdeg_s=");
    line_put_i(&l, r->peak_speed);
    line_put_s(&l, " peak_current_mA=");
    line_put_i(&l, r->peak_current);
    line_put_s(&l, " limits=0x");
    line_put_u(&l, fw_actuator_limits(act), 16u);
    line_put_s(&l, " faults=0x");
    line_put_u(&l, fw_actuator_faults(act), 16u);
    line_put_s(&l, " hash=");
    line_put_u(&l, r->hash, 16u);
    line_put_s(&l, r->ok ? " ok" : " BROKEN");
    emit(user, l.buf);
}

int fw_scenario_run(uint32_t ticks, fw_scenario_emit_fn emit, void *user)
{
    int broken = 0;
    for (uint8_t node = 1; node <= 9u; node++) {
        fw_actuator_cfg_t cfg;
        (void)fw_actuator_config_default(&cfg, node);
        bool finger = node >= 7u;
        /* The reference plant the core's default gains are tuned on
         * (docs/firmware.md). */
        plant_t plant = {.noise = node};
        sp_ref_plant_init(&plant.ref, cfg.type, finger ? 1000000.0 : 180000.0);
        fw_hal_t hal = {
            .ctx = &plant,
            .encoder_read = p_encoder,
            .current_read = p_current,
            .temperature_read = p_temperature,
            .accel_read = p_accel,
            .torque_read = p_torque,
            .output_set = p_output,
            .output_enable = p_enable,
        };
        fw_actuator_t act;
        const uint32_t now = 1000u;
        if (fw_actuator_init(&act, &cfg, &hal, now) != FW_OK || fw_actuator_enable(&act, now) != FW_OK) {
            line_t l = {.n = 0};
            line_put_s(&l, "node ");
            line_put_u(&l, node, 10u);
            line_put_s(&l, ": init/enable refused");
            emit(user, l.buf);
            broken++;
            continue;
        }
        node_result_t r;
        run_node(&act, &cfg, &plant, ticks, &r);
        broken += r.ok ? 0 : 1;
        emit_result(node, &act, &r, emit, user);
    }
    return broken;
}
