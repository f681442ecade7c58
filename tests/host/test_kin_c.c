/*
 * test_kin_c.c -- Check suite of the C interface to the arm model
 * (host/kin/jaco2_kin_c.h), compiled as C11 like the simulator that uses it.
 * The values are those derived by hand in docs/kinematics.md.
 */
#include "jaco2_arm.h"
#include "jaco2_kin_c.h"
#include "unit.h"

#include <math.h>

#define DEG (3.14159265358979323846 / 180.0)

START_TEST(dh_figure_pose)
{
    const double q[6] = {180 * DEG, 270 * DEG, 90 * DEG, 180 * DEG, 180 * DEG, 0};
    double p[3], quat[4], tau[6], acc[6][3];
    ck_assert_int_eq(jaco2_kin_at_rest(q, p, quat, tau, acc), 0);
    ck_assert_double_eq_tol(p[0], JACO2_D2_M, 1e-6);
    ck_assert_double_eq_tol(p[1], 0.2595142, 1e-6);
    ck_assert_double_eq_tol(p[2], 0.0840275, 1e-6);
    ck_assert_double_eq_tol(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3],
                            1.0, 1e-12);
    ck_assert(quat[3] >= 0.0);
    ck_assert_double_eq_tol(tau[1], -9.6095, 1e-4);
    ck_assert_double_eq_tol(tau[0], 0.0, 1e-12);
    ck_assert_double_eq_tol(acc[0][2], -9.80665, 1e-12); /* joint 1's z_A points down */
    /* Frame 3's z points up at this pose (the forearm hangs along -z3). */
    ck_assert_double_eq_tol(acc[3][2], 9.80665, 1e-12);
}
END_TEST

START_TEST(frames_and_nulls)
{
    const double q[6] = {180 * DEG, 180 * DEG, 180 * DEG, 180 * DEG, 180 * DEG, 180 * DEG};
    double p[3], R[3][3];
    ck_assert_int_eq(jaco2_kin_frame(q, 0, p, R), 0);
    ck_assert_double_eq_tol(p[2], 0.0, 1e-15);
    ck_assert_double_eq_tol(R[2][2], 1.0, 1e-15);
    ck_assert_int_eq(jaco2_kin_frame(q, 2, p, R), 0);
    ck_assert_double_eq_tol(p[2], JACO2_D1_M + JACO2_D2_M, 1e-12);
    ck_assert_int_eq(jaco2_kin_frame(q, 7, p, R), -1);
    ck_assert_int_eq(jaco2_kin_frame(q, -1, p, R), -1);
    ck_assert_int_eq(jaco2_kin_frame(NULL, 1, p, R), -1);
    /* Outputs may be skipped. */
    double tau[6] = {1, 1, 1, 1, 1, 1};
    ck_assert_int_eq(jaco2_kin_at_rest(q, NULL, NULL, tau, NULL), 0);
    for (int j = 0; j < 6; ++j) {
        ck_assert_double_eq_tol(tau[j], 0.0, 1e-12); /* the reset pose is gravity-free */
    }
    const double bad[6] = {0, NAN, 0, 0, 0, 0};
    double untouched[3] = {7, 7, 7};
    ck_assert_int_eq(jaco2_kin_at_rest(bad, untouched, NULL, NULL, NULL), -1);
    ck_assert_double_eq_tol(untouched[0], 7.0, 0.5);
    ck_assert_int_eq(jaco2_kin_at_rest(NULL, untouched, NULL, NULL, NULL), -1);
}
END_TEST

static Suite *kin_c_suite(void)
{
    Suite *s = suite_create("kin_c");
    TCase *tc = tcase_create("kin_c");
    tcase_add_test(tc, dh_figure_pose);
    tcase_add_test(tc, frames_and_nulls);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(kin_c_suite)
