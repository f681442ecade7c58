/*
 * test_fw_traj.c -- the reference trajectory: speed cap, acceleration limit,
 * exact landing, no overshoot.
 */
#include <math.h>

#include "fw_traj.h"
#include "jaco2_arm.h"
#include "unit.h"

/* The big joint's speed cap and default acceleration (cap / 0.25 s), the
 * finger's: the trajectory at the figures it runs with. */
#define VMAX_BIG ((float)JACO2_BIG_SPEED_CAP_MDEG_S)
#define AMAX_BIG (4.0f * VMAX_BIG)
#define VMAX_FINGER ((float)JACO2_FINGER_SPEED_CAP_MDEG_S)
#define AMAX_FINGER (4.0f * VMAX_FINGER)

#define DT (1.0f / 1000.0f)

static float absf(float x) { return x < 0.0f ? -x : x; }

/* Run to target; check |v| <= vmax, |dv| <= amax*dt (with float slack) and
 * no position beyond the target in the direction of motion. */
static unsigned run_to(fw_traj_t *t, int32_t target, float vmax, float amax, unsigned max_steps)
{
    const int32_t start = t->pos_mdeg;
    const bool up = target > start;
    float v_prev = t->vel_mdeg_s;
    for (unsigned k = 0; k < max_steps; k++) {
        const uint32_t f = fw_traj_step(t, target, vmax, amax, DT);
        ck_assert(absf(t->vel_mdeg_s) <= vmax);
        ck_assert_msg(absf(t->vel_mdeg_s - v_prev) <= amax * DT * 1.001f + 1e-3f,
                      "step %u dv %f", k, (double)(t->vel_mdeg_s - v_prev));
        v_prev = t->vel_mdeg_s;
        if (up) {
            ck_assert_int_le(t->pos_mdeg, target);
        } else {
            ck_assert_int_ge(t->pos_mdeg, target);
        }
        if (f & FW_TRAJ_AT_TARGET) {
            return k + 1;
        }
    }
    return max_steps;
}

START_TEST(test_reaches_target_exactly)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    const unsigned n = run_to(&t, 90000, VMAX_BIG, AMAX_BIG, 10000);
    ck_assert_int_eq(t.pos_mdeg, 90000);
    ck_assert(t.frac_mdeg == 0.0f);
    ck_assert(t.vel_mdeg_s == 0.0f);
    /* trapezoid: 90 deg at 36 deg/s with 0.25 s ramps = 2.75 s */
    ck_assert_int_ge(n, 2740);
    ck_assert_int_le(n, 2770);
}
END_TEST

START_TEST(test_short_move_triangle)
{
    fw_traj_t t;
    fw_traj_init(&t, 1000);
    run_to(&t, 1000 - 2000, VMAX_BIG, AMAX_BIG, 10000);
    ck_assert_int_eq(t.pos_mdeg, -1000);
    /* 2 deg never reaches the cap: peak sqrt(a d) = 16.97 deg/s */
}
END_TEST

START_TEST(test_speed_flag)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    bool seen = false;
    for (int k = 0; k < 2000; k++) {
        seen |= (fw_traj_step(&t, 1000000, VMAX_BIG, AMAX_BIG, DT) & FW_TRAJ_AT_SPEED_CAP) != 0u;
    }
    ck_assert(seen);
    ck_assert(t.vel_mdeg_s == VMAX_BIG);
}
END_TEST

START_TEST(test_large_positions_keep_resolution)
{
    /* near +10 000 deg a float alone has 1 mdeg resolution: moving 7 mdeg
     * per tick must still land exactly */
    fw_traj_t t;
    fw_traj_init(&t, 9990000);
    run_to(&t, 9999999, 7000.0f, 50000.0f, 100000);
    ck_assert_int_eq(t.pos_mdeg, 9999999);
    fw_traj_init(&t, -9999000);
    run_to(&t, -9999000 + 12345, VMAX_BIG, AMAX_BIG, 100000);
    ck_assert_int_eq(t.pos_mdeg, -9999000 + 12345);
}
END_TEST

START_TEST(test_finger_scale)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    run_to(&t, JACO2_FINGER_TRAVEL_MDEG, VMAX_FINGER, AMAX_FINGER, 100000);
    ck_assert_int_eq(t.pos_mdeg, JACO2_FINGER_TRAVEL_MDEG);
}
END_TEST

START_TEST(test_target_reversal_is_smooth)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    for (int k = 0; k < 1000; k++) {
        fw_traj_step(&t, 100000, VMAX_BIG, AMAX_BIG, DT);
    }
    ck_assert(t.vel_mdeg_s > 35000.0f);
    run_to(&t, 0, VMAX_BIG, AMAX_BIG, 100000); /* checks dv per step; may pass 0 only downward */
    ck_assert_int_eq(t.pos_mdeg, 0);
}
END_TEST

START_TEST(test_target_jump_closer_passes_then_returns)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    for (int k = 0; k < 1000; k++) {
        fw_traj_step(&t, 100000, VMAX_BIG, AMAX_BIG, DT);
    }
    const int32_t here = t.pos_mdeg;
    const int32_t stop = fw_traj_stop_point(&t, AMAX_BIG);
    ck_assert_int_ge(stop, here + 4400); /* 36^2 / (2 * 144) = 4.5 deg */
    ck_assert_int_le(stop, here + 4600);
    int32_t peak = here;
    float v_prev = t.vel_mdeg_s;
    for (int k = 0; k < 5000; k++) {
        fw_traj_step(&t, here + 1000, VMAX_BIG, AMAX_BIG, DT);
        ck_assert(absf(t.vel_mdeg_s - v_prev) <= AMAX_BIG * DT * 1.001f + 1e-3f);
        v_prev = t.vel_mdeg_s;
        if (t.pos_mdeg > peak) {
            peak = t.pos_mdeg;
        }
    }
    ck_assert_int_le(peak, stop + 1); /* never past the stopping point */
    ck_assert_int_eq(t.pos_mdeg, here + 1000);
}
END_TEST

START_TEST(test_hard_stop_never_passes)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    for (int k = 0; k < 1000; k++) {
        fw_traj_step(&t, 100000, VMAX_BIG, AMAX_BIG, DT);
    }
    const int32_t lim = t.pos_mdeg + 1000; /* closer than the stopping distance */
    for (int k = 0; k < 2000; k++) {
        fw_traj_step_bounded(&t, lim, VMAX_BIG, AMAX_BIG, DT, true);
        ck_assert_int_le(t.pos_mdeg, lim);
    }
    ck_assert_int_eq(t.pos_mdeg, lim);
}
END_TEST

START_TEST(test_lower_cap_in_motion_brakes_at_amax)
{
    fw_traj_t t;
    fw_traj_init(&t, 0);
    for (int k = 0; k < 1000; k++) {
        fw_traj_step(&t, 1000000, VMAX_BIG, AMAX_BIG, DT);
    }
    float v_prev = t.vel_mdeg_s;
    for (int k = 0; k < 1000; k++) {
        fw_traj_step(&t, 1000000, 10000.0f, AMAX_BIG, DT);
        ck_assert(t.vel_mdeg_s <= v_prev);
        ck_assert(v_prev - t.vel_mdeg_s <= AMAX_BIG * DT * 1.001f);
        v_prev = t.vel_mdeg_s;
    }
    ck_assert(t.vel_mdeg_s == 10000.0f);
}
END_TEST

START_TEST(test_stop_point_at_rest_and_hold)
{
    fw_traj_t t;
    fw_traj_init(&t, -42);
    ck_assert_int_eq(fw_traj_stop_point(&t, 1000.0f), -42);
    for (int k = 0; k < 100; k++) {
        fw_traj_step(&t, -100000, VMAX_BIG, AMAX_BIG, DT);
    }
    ck_assert_int_lt(fw_traj_stop_point(&t, AMAX_BIG), t.pos_mdeg);
    fw_traj_hold(&t);
    ck_assert(t.vel_mdeg_s == 0.0f);
    ck_assert_int_le(fw_traj_stop_point(&t, AMAX_BIG), t.pos_mdeg + 1);
}
END_TEST

static Suite *fw_traj_suite(void)
{
    Suite *s = suite_create("fw_traj");
    TCase *tc = tcase_create("traj");
    tcase_add_test(tc, test_reaches_target_exactly);
    tcase_add_test(tc, test_short_move_triangle);
    tcase_add_test(tc, test_speed_flag);
    tcase_add_test(tc, test_large_positions_keep_resolution);
    tcase_add_test(tc, test_finger_scale);
    tcase_add_test(tc, test_target_reversal_is_smooth);
    tcase_add_test(tc, test_target_jump_closer_passes_then_returns);
    tcase_add_test(tc, test_hard_stop_never_passes);
    tcase_add_test(tc, test_lower_cap_in_motion_brakes_at_amax);
    tcase_add_test(tc, test_stop_point_at_rest_and_hold);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(fw_traj_suite)
