/*
 * fw_tick_bench.c -- runs the firmware core's control tick many times for
 * one actuator type, on a minimal HAL with the reference plant of the type
 * (sim/physics/ref_plant.h), so that
 * valgrind --tool=callgrind --toggle-collect=fw_actuator_tick can count the
 * instructions of one tick (tests/bench/bench_fw_tick.sh).
 *
 *   fw_tick_bench big|small|finger N     N ticks of a node of that type
 *   fw_tick_bench copy N                 N copies of one fw_actuator_t
 *                                        (the reference, in ref_copy)
 *
 * The motion alternates between two targets every 1.5 s, so the ticks
 * measured include acceleration, cruising at the speed cap, braking and
 * holding; every optional sensor (temperature, accelerometer, torque) is
 * fitted. Prints a checksum so the work cannot be optimised away.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_actuator.h"
#include "ref_plant.h"

typedef struct bench_hal {
    sp_ref_plant_t plant;
    int32_t out_mA;
    int32_t torque_mNm; /* the plant's torque at out_mA, updated every tick */
    bool on;
    uint32_t noise;
} bench_hal_t;

static fw_err_t enc(void *ctx, int32_t *p)
{
    const bench_hal_t *b = ctx;
    *p = (int32_t)b->plant.pos_mdeg;
    return FW_OK;
}

static fw_err_t cur(void *ctx, int32_t *i)
{
    const bench_hal_t *b = ctx;
    *i = b->out_mA;
    return FW_OK;
}

static fw_err_t temp(void *ctx, int16_t *t)
{
    (void)ctx;
    *t = 350;
    return FW_OK;
}

static fw_err_t accel(void *ctx, int16_t raw[3])
{
    bench_hal_t *b = ctx;
    b->noise = b->noise * 1103515245u + 12345u;
    raw[0] = (int16_t)((b->noise >> 16) & 3u);
    raw[1] = (int16_t)((b->noise >> 18) & 3u);
    raw[2] = (int16_t)(16384 + (int32_t)((b->noise >> 20) & 3u));
    return FW_OK;
}

static fw_err_t torque(void *ctx, int32_t *t)
{
    const bench_hal_t *b = ctx;
    *t = b->torque_mNm;
    return FW_OK;
}

static void out_set(void *ctx, int32_t mA)
{
    bench_hal_t *b = ctx;
    b->out_mA = mA;
}

static void out_enable(void *ctx, bool on)
{
    bench_hal_t *b = ctx;
    b->on = on;
}

/* The reference: one copy of an actuator instance. Not inlined, so that
 * callgrind can collect exactly this function. */
__attribute__((noinline)) void ref_copy(fw_actuator_t *dst, const fw_actuator_t *src);
__attribute__((noinline)) void ref_copy(fw_actuator_t *dst, const fw_actuator_t *src)
{
    memcpy(dst, src, sizeof(*dst));
}

/* The HAL of the bench: the reference plant behind every sensor. */
static fw_hal_t bench_hal(bench_hal_t *bh)
{
    fw_hal_t hal = {0};
    hal.ctx = bh;
    hal.encoder_read = enc;
    hal.current_read = cur;
    hal.temperature_read = temp;
    hal.accel_read = accel;
    hal.torque_read = torque;
    hal.output_set = out_set;
    hal.output_enable = out_enable;
    return hal;
}

static int usage(void)
{
    (void)fprintf(stderr, "usage: fw_tick_bench big|small|finger|copy N\n"
                    "Examples:\n  fw_tick_bench big 100000\n  fw_tick_bench copy 100000\n");
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        return usage();
    }
    char *end = NULL;
    const unsigned long n = strtoul(argv[2], &end, 10);
    if (end == argv[2] || *end != '\0' || n == 0ul || n > 100000000ul) {
        return usage();
    }
    uint8_t node;
    int32_t a;
    int32_t b;
    if (strcmp(argv[1], "big") == 0 || strcmp(argv[1], "copy") == 0) {
        node = 2;
        a = 150000;
        b = 190000;
    } else if (strcmp(argv[1], "small") == 0) {
        node = 5;
        a = 0;
        b = 50000;
    } else if (strcmp(argv[1], "finger") == 0) {
        node = 8;
        a = 1000000;
        b = 5000000;
    } else {
        return usage();
    }

    static bench_hal_t bh;
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type(node, &type); /* node 2, 5 or 8 */
    sp_ref_plant_init(&bh.plant, type, (double)a);
    bh.noise = 1u;
    const fw_hal_t hal = bench_hal(&bh);

    fw_actuator_cfg_t cfg;
    static fw_actuator_t act;
    uint32_t now = 0u;
    if (fw_actuator_config_default(&cfg, node) != FW_OK ||
        fw_actuator_init(&act, &cfg, &hal, now) != FW_OK ||
        fw_actuator_enable(&act, now) != FW_OK) {
        (void)fprintf(stderr, "fw_tick_bench: set-up failed\n");
        return 1;
    }

    if (strcmp(argv[1], "copy") == 0) {
        static fw_actuator_t copies[2];
        for (unsigned long k = 0; k < n; k++) {
            ref_copy(&copies[k & 1u], &act);
            act.counters.ticks++;
        }
        printf("copy: %lu copies of %zu bytes, checksum %u\n", n, sizeof(act),
               (unsigned)copies[0].counters.ticks + (unsigned)copies[1].counters.ticks);
        return 0;
    }

    const double dt = 1.0 / (double)FW_CFG_TICK_HZ;
    const unsigned long period = 3ul * (unsigned long)FW_CFG_TICK_HZ; /* 3 s per cycle */
    double checksum = 0.0;
    for (unsigned long k = 0; k < n; k++) {
        if (k % period == 0ul) {
            (void)fw_actuator_set_target(&act, a, now);
        } else if (k % period == period / 2ul) {
            (void)fw_actuator_set_target(&act, b, now);
        }
        now += FW_CFG_TICK_US;
        fw_actuator_tick(&act, now);
        sp_ref_plant_step(&bh.plant, bh.on ? bh.out_mA : 0, dt);
        bh.torque_mNm = sp_ref_plant_torque_mNm(&bh.plant, bh.out_mA);
        checksum += (double)fw_actuator_position_mdeg(&act);
    }
    printf("%s: %lu ticks, faults 0x%x, checksum %.0f, %zu bytes per instance\n", argv[1], n,
           (unsigned)fw_actuator_faults(&act), checksum, sizeof(act));
    return fw_actuator_faults(&act) == 0u ? 0 : 2;
}
