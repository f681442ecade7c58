/*
 * test_board_halcheck.c -- the simulated board's HAL (sim/board) passes the
 * HAL conformance checks a real board runs on itself (firmware/selftest/
 * hal_check.h), for all nine actuators of the simulated arm at rest.
 */
#include <stdio.h>
#include <string.h>

#include "hal_check.h"
#include "sim_board.h"
#include "unit.h"

static sp_world_t W;
static sb_board_t B[SP_WORLD_NODES];
static char log_text[4096];

static void emit(void *user, const char *line)
{
    (void)user;
    strncat(log_text, line, sizeof log_text - strlen(log_text) - 2u);
    strcat(log_text, "\n");
}

START_TEST(every_simulated_actuator_passes)
{
    const double q[6] = {3.14159265358979, 3.14159265358979, 3.14159265358979,
                         3.14159265358979, 3.14159265358979, 3.14159265358979};
    ck_assert_int_eq(sp_world_init(&W, q, NULL, 25.0, 11u), SP_OK);
    for (unsigned n = 1; n <= SP_WORLD_NODES; n++) {
        ck_assert_int_eq(sb_board_init(&B[n - 1], &W, n, 5u), SP_OK);
        sb_board_set_time(&B[n - 1], 1000u);
        fw_hal_t hal;
        sb_board_hal(&B[n - 1], &hal);
        log_text[0] = '\0';
        fw_hal_check_result_t r = fw_hal_check(&hal, (uint8_t)n, emit, NULL);
        ck_assert_msg(r.failed == 0u, "node %u:\n%s", n, log_text);
        ck_assert_msg(r.passed >= 12u, "node %u: %u passed\n%s", n, r.passed, log_text);
    }
}
END_TEST

START_TEST(a_failed_sensor_of_the_board_is_found)
{
    const double q[6] = {3.14159265358979, 3.14159265358979, 3.14159265358979,
                         3.14159265358979, 3.14159265358979, 3.14159265358979};
    ck_assert_int_eq(sp_world_init(&W, q, NULL, 25.0, 11u), SP_OK);
    ck_assert_int_eq(sb_board_init(&B[0], &W, 4u, 5u), SP_OK);
    sb_board_fail(&B[0], 0xFFFFFFFFu); /* every sensor of node 4 fails */
    fw_hal_t hal;
    sb_board_hal(&B[0], &hal);
    log_text[0] = '\0';
    fw_hal_check_result_t r = fw_hal_check(&hal, 4u, emit, NULL);
    ck_assert_msg(r.failed >= 3u, "%s", log_text);
    ck_assert_ptr_nonnull(strstr(log_text, "FAIL encoder_read"));
}
END_TEST

static Suite *board_halcheck_suite(void)
{
    Suite *s = suite_create("board_halcheck");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, every_simulated_actuator_passes);
    tcase_add_test(tc, a_failed_sensor_of_the_board_is_found);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(board_halcheck_suite)
