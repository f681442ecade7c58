/* hal_check.c -- the HAL conformance checks a board runs on itself
 * (hal_check.h). */
#include "hal_check.h"

#include <stdbool.h>
#include <stddef.h>

#include "fw_actuator.h"
#include "line.h"

typedef struct run {
    const fw_hal_t *hal;
    fw_actuator_cfg_t cfg;
    fw_hal_check_emit_fn emit;
    void *user;
    fw_hal_check_result_t r;
} run_t;

typedef enum verdict { V_OK, V_FAIL, V_SKIP } verdict_t;

/* One line: the verdict, the check's name, and what was seen. */
static void report(run_t *k, verdict_t v, const char *name, const char *seen, int32_t value,
                   bool with_value)
{
    static const char *const tag[] = {"ok   ", "FAIL ", "skip "};
    if (v == V_OK) {
        k->r.passed++;
    } else if (v == V_FAIL) {
        k->r.failed++;
    } else {
        k->r.skipped++;
    }
    if (k->emit == NULL) {
        return;
    }
    line_t l = {.n = 0};
    line_put_s(&l, tag[v]);
    line_put_s(&l, name);
    if (seen != NULL) {
        line_put_s(&l, ": ");
        line_put_s(&l, seen);
        if (with_value) {
            line_put_i(&l, value);
        }
    }
    k->emit(k->user, l.buf);
}

static uint32_t now(const run_t *k)
{
    return k->hal->time_us != NULL ? k->hal->time_us(k->hal->ctx) : 0u;
}

static int32_t abs32(int32_t v) { return v < 0 ? -v : v; }

/* Every read that is there, three times: FW_OK, and within the time. */
static void check_reads(run_t *k)
{
    const fw_hal_t *h = k->hal;
    static const char *const names[] = {"encoder_read", "current_read", "temperature_read",
                                        "accel_read", "torque_read"};
    uint32_t worst = 0u;
    for (unsigned s = 0; s < 5u; s++) {
        bool there = (s == 0u && h->encoder_read) || (s == 1u && h->current_read) ||
                     (s == 2u && h->temperature_read) || (s == 3u && h->accel_read) ||
                     (s == 4u && h->torque_read);
        if (!there) {
            report(k, V_SKIP, names[s], "not fitted", 0, false);
            continue;
        }
        fw_err_t rc = FW_OK;
        for (int n = 0; n < 3 && rc == FW_OK; n++) {
            int32_t v32 = 0;
            int16_t v16 = 0, raw[3] = {0, 0, 0};
            uint32_t t0 = now(k);
            rc = s == 0u ? h->encoder_read(h->ctx, &v32)
                 : s == 1u ? h->current_read(h->ctx, &v32)
                 : s == 2u ? h->temperature_read(h->ctx, &v16)
                 : s == 3u ? h->accel_read(h->ctx, raw)
                           : h->torque_read(h->ctx, &v32);
            int32_t dt = (int32_t)(now(k) - t0); /* a clock going back: its own check */
            worst = dt > 0 && (uint32_t)dt > worst ? (uint32_t)dt : worst;
        }
        report(k, rc == FW_OK ? V_OK : V_FAIL, names[s],
               rc == FW_OK ? "FW_OK three times" : fw_err_str(rc), 0, false);
    }
    if (h->time_us == NULL) {
        report(k, V_SKIP, "reads return promptly", "no time_us", 0, false);
    } else {
        report(k, worst <= FW_HAL_CHECK_READ_MAX_US ? V_OK : V_FAIL, "reads return promptly",
               "the slowest read took (us) ", (int32_t)worst, true);
    }
}

/* The measured current with the output off, then on at 0 mA. */
static void check_current(run_t *k)
{
    const fw_hal_t *h = k->hal;
    int32_t tol = k->cfg.current_cap_mA * FW_HAL_CHECK_CURRENT_TOL_PERMILLE / 1000;
    tol = tol < FW_HAL_CHECK_CURRENT_TOL_MIN_MA ? FW_HAL_CHECK_CURRENT_TOL_MIN_MA : tol;
    for (int on = 0; on <= 1; on++) {
        h->output_set(h->ctx, 0);
        h->output_enable(h->ctx, on != 0);
        int32_t worst = 0;
        for (int n = 0; n < 5; n++) {
            int32_t i = 0;
            if (h->current_read(h->ctx, &i) == FW_OK) {
                worst = abs32(i) > worst ? abs32(i) : worst;
            }
        }
        report(k, worst <= tol ? V_OK : V_FAIL,
               on ? "current with the output on at 0 mA" : "current with the output off",
               "the largest reading (mA) ", worst, true);
    }
    h->output_set(h->ctx, 0);
    h->output_enable(h->ctx, false);
}

/* Position, temperature and accelerometer within what a working sensor reads. */
static void check_ranges(run_t *k)
{
    const fw_hal_t *h = k->hal;
    int32_t pos = 0;
    if (h->encoder_read(h->ctx, &pos) == FW_OK) {
        bool in = pos >= k->cfg.pos_min_mdeg - 360000 && pos <= k->cfg.pos_max_mdeg + 360000;
        report(k, in ? V_OK : V_FAIL, "position within the node's range and a turn",
               "reads (mdeg) ", pos, true);
    }
    int16_t t = 0;
    if (h->temperature_read == NULL) {
        report(k, V_SKIP, "temperature within -40 ... +150 degC", "not fitted", 0, false);
    } else if (h->temperature_read(h->ctx, &t) == FW_OK) {
        report(k, t >= -400 && t <= 1500 ? V_OK : V_FAIL, "temperature within -40 ... +150 degC",
               "reads (0.1 degC) ", t, true);
    }
    int16_t raw[3] = {0, 0, 0};
    if (h->accel_read == NULL) {
        report(k, V_SKIP, "accelerometer neither silent nor saturated", "not fitted", 0, false);
    } else if (h->accel_read(h->ctx, raw) == FW_OK) {
        bool silent = raw[0] == 0 && raw[1] == 0 && raw[2] == 0;
        bool sat = false;
        for (int a = 0; a < 3; a++) {
            sat = sat || raw[a] >= 32767 || raw[a] <= -32767;
        }
        report(k, !silent && !sat ? V_OK : V_FAIL, "accelerometer neither silent nor saturated",
               silent ? "all axes 0" : sat ? "an axis at full scale" : "three axes read", 0, false);
    }
}

static void check_time(run_t *k)
{
    if (k->hal->time_us == NULL) {
        report(k, V_SKIP, "time_us never goes backwards", "no time_us", 0, false);
        return;
    }
    uint32_t last = now(k);
    bool back = false;
    for (int n = 0; n < 1000; n++) {
        uint32_t t = now(k);
        back = back || (int32_t)(t - last) < 0; /* modulo 2^32: a wrap is not going back */
        last = t;
    }
    report(k, back ? V_FAIL : V_OK, "time_us never goes backwards", NULL, 0, false);
}

/* Storage: a pattern written reads back, and the area is left as it was. */
static void check_nvm(run_t *k)
{
    const fw_hal_t *h = k->hal;
    if (h->nvm_read == NULL || h->nvm_write == NULL) {
        report(k, V_SKIP, "storage reads back what was written", "not fitted", 0, false);
        return;
    }
    uint8_t keep[FW_HAL_NVM_MIN_SIZE], pat[FW_HAL_NVM_MIN_SIZE], back[FW_HAL_NVM_MIN_SIZE];
    bool ok = h->nvm_read(h->ctx, 0u, keep, sizeof keep) == FW_OK;
    for (size_t i = 0; i < sizeof pat; i++) {
        pat[i] = (uint8_t)(keep[i] ^ (uint8_t)(0xA5u + i));
    }
    ok = ok && h->nvm_write(h->ctx, 0u, pat, sizeof pat) == FW_OK &&
         h->nvm_read(h->ctx, 0u, back, sizeof back) == FW_OK;
    bool same = ok;
    for (size_t i = 0; same && i < sizeof pat; i++) {
        same = back[i] == pat[i];
    }
    bool restored = h->nvm_write(h->ctx, 0u, keep, sizeof keep) == FW_OK &&
                    h->nvm_read(h->ctx, 0u, back, sizeof back) == FW_OK;
    for (size_t i = 0; restored && i < sizeof keep; i++) {
        restored = back[i] == keep[i];
    }
    report(k, same ? V_OK : V_FAIL, "storage reads back what was written",
           ok ? (same ? "64 bytes" : "other bytes came back") : "a read or write failed", 0,
           false);
    report(k, restored ? V_OK : V_FAIL, "storage left as it was found", NULL, 0, false);
}

fw_hal_check_result_t fw_hal_check(const fw_hal_t *hal, uint8_t node_index,
                                   fw_hal_check_emit_fn emit, void *user)
{
    run_t k = {.hal = hal, .emit = emit, .user = user, .r = {0u, 0u, 0u}};
    if (hal == NULL || fw_actuator_config_default(&k.cfg, node_index) != FW_OK) {
        report(&k, V_FAIL, "a HAL and a node index 1..9", NULL, 0, false);
        return k.r;
    }
    bool mandatory = hal->encoder_read && hal->current_read && hal->output_set &&
                     hal->output_enable;
    report(&k, mandatory ? V_OK : V_FAIL,
           "mandatory functions: encoder_read, current_read, output_set, output_enable",
           mandatory ? NULL : "missing", 0, false);
    if (!mandatory) {
        return k.r;
    }
    check_reads(&k);
    check_current(&k);
    check_ranges(&k);
    check_time(&k);
    check_nvm(&k);
    return k.r;
}
