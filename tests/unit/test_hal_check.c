/*
 * test_hal_check.c -- the HAL conformance checks (firmware/selftest/
 * hal_check.h) on the unit tests' fake HAL: a good HAL passes every check,
 * and each rule broken in the HAL fails exactly the check that names it.
 */
#include <string.h>

#include "support/fake_hal.h"
#include "hal_check.h"
#include "unit.h"

static char log_text[8192];

static void emit(void *user, const char *line)
{
    (void)user;
    strncat(log_text, line, sizeof log_text - strlen(log_text) - 2u);
    strcat(log_text, "\n");
}

static fw_hal_check_result_t run(const fw_hal_t *h, uint8_t node)
{
    log_text[0] = '\0';
    return fw_hal_check(h, node, emit, NULL);
}

/* The FAIL lines of the last run, one per line. */
static void failed_only(char *out, size_t cap)
{
    out[0] = '\0';
    for (const char *p = log_text; (p = strstr(p, "FAIL ")) != NULL; p++) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (strlen(out) + n + 2u < cap) {
            strncat(out, p, n);
            strcat(out, "\n");
        }
    }
}

static fake_hal_t F;

START_TEST(a_good_hal_passes_every_check)
{
    fake_hal_init(&F, 180000);
    fw_hal_t h = fake_hal_table(&F, true);
    fw_hal_check_result_t r = run(&h, 2);
    ck_assert_msg(r.failed == 0u, "%s", log_text);
    ck_assert_uint_eq(r.skipped, 0u);
    ck_assert_uint_ge(r.passed, 13u);
    ck_assert(!F.out_enabled);     /* left off */
    ck_assert_int_eq(F.out_mA, 0);
    ck_assert_ptr_nonnull(strstr(log_text, "ok   storage left as it was found"));
}
END_TEST

START_TEST(optional_functions_not_fitted_are_skipped)
{
    fake_hal_init(&F, 3000000);
    fw_hal_t h = fake_hal_table(&F, false);
    fw_hal_check_result_t r = run(&h, 8);
    ck_assert_msg(r.failed == 0u, "%s", log_text);
    /* temperature, accelerometer, torque reads; two ranges; storage */
    ck_assert_uint_eq(r.skipped, 6u);
}
END_TEST

START_TEST(a_missing_mandatory_function_fails_and_stops)
{
    fake_hal_init(&F, 180000);
    fw_hal_t h = fake_hal_table(&F, true);
    h.output_enable = NULL;
    fw_hal_check_result_t r = run(&h, 2);
    ck_assert_uint_eq(r.failed, 1u);
    ck_assert_uint_eq(r.passed, 0u);
    ck_assert_ptr_nonnull(strstr(log_text, "FAIL mandatory functions"));
    ck_assert_uint_eq(run(&h, 10).failed, 1u); /* an unknown node index */
    ck_assert_uint_eq(fw_hal_check(NULL, 2, NULL, NULL).failed, 1u);
}
END_TEST

/* One broken rule at a time: the check that fails, and only it. */
static void expect_only(const fw_hal_t *h, uint8_t node, const char *what)
{
    fw_hal_check_result_t r = run(h, node);
    char fails[2048];
    failed_only(fails, sizeof fails);
    ck_assert_msg(r.failed >= 1u && strstr(fails, what) != NULL, "expected FAIL %s in\n%s", what,
                  log_text);
    /* every FAIL line is about what was broken */
    for (const char *p = fails; *p != '\0'; p = strchr(p, '\n') + 1) {
        ck_assert_msg(strncmp(p + 5, what, strlen(what)) == 0, "also failed: %.80s", p);
    }
}

START_TEST(each_broken_rule_fails_its_check)
{
    fw_hal_t h;
    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.temp_rc = FW_ERR_SENSOR;
    expect_only(&h, 2, "temperature_read");

    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.current_is_cmd = false;
    F.current_mA = 300; /* an offset the board did not remove */
    expect_only(&h, 2, "current with the output");

    fake_hal_init(&F, 900000000);
    h = fake_hal_table(&F, true);
    expect_only(&h, 2, "position within the node's range");

    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.temp_dC = 2000;
    expect_only(&h, 2, "temperature within");

    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.accel_noise = false;
    memset(F.accel_raw, 0, sizeof F.accel_raw);
    expect_only(&h, 2, "accelerometer neither silent nor saturated");

    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.accel_noise = false;
    F.accel_raw[0] = 32767;
    expect_only(&h, 2, "accelerometer neither silent nor saturated");
}
END_TEST

static uint32_t t_fake;
static uint32_t time_backwards(void *ctx)
{
    (void)ctx;
    t_fake += (t_fake % 7u == 3u) ? (uint32_t)-5 : 2u; /* now and then 5 us back */
    return t_fake;
}
static uint32_t time_slow(void *ctx)
{
    (void)ctx;
    return t_fake += 400u; /* 400 us between two readings: every read is slow */
}
static fw_err_t nvm_forgets(void *ctx, uint32_t off, const void *buf, size_t len)
{
    (void)ctx;
    (void)off;
    (void)buf;
    (void)len;
    return FW_OK; /* says it wrote, stores nothing */
}

START_TEST(time_and_storage_rules)
{
    fake_hal_init(&F, 180000);
    fw_hal_t h = fake_hal_table(&F, true);
    t_fake = 0u;
    h.time_us = time_backwards;
    expect_only(&h, 2, "time_us never goes backwards");

    h = fake_hal_table(&F, true);
    h.time_us = time_slow;
    expect_only(&h, 2, "reads return promptly");

    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    h.nvm_write = nvm_forgets;
    expect_only(&h, 2, "storage reads back what was written");

    /* a write that fails: reported, and the area is not claimed restored */
    fake_hal_init(&F, 180000);
    h = fake_hal_table(&F, true);
    F.nvm_rc = FW_ERR_HAL;
    fw_hal_check_result_t r = run(&h, 2);
    ck_assert_ptr_nonnull(strstr(log_text, "FAIL storage reads back what was written: a read or write failed"));
    ck_assert_ptr_nonnull(strstr(log_text, "FAIL storage left as it was found"));
    ck_assert_uint_eq(r.failed, 2u);
}
END_TEST

static Suite *hal_check_suite(void)
{
    Suite *s = suite_create("hal_check");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, a_good_hal_passes_every_check);
    tcase_add_test(tc, optional_functions_not_fitted_are_skipped);
    tcase_add_test(tc, a_missing_mandatory_function_fails_and_stops);
    tcase_add_test(tc, each_broken_rule_fails_its_check);
    tcase_add_test(tc, time_and_storage_rules);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(hal_check_suite)
