/*
 * test_kin_c.c -- Check suite of the C interface to the arm model
 * (host/kin/jaco2_kin_c.h), compiled as C11 like the simulator that uses it.
 * The values are those derived by hand in docs/kinematics.md; whole turns
 * of the joints that turn over many change no frame. (tests/host/test_kin.cpp
 * holds the C interface against orocos KDL.)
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

/* A small random generator of its own (xorshift64), so the poses are the
 * same on every C library. Uniform on [lo, hi). */
static double uniform(unsigned long long *state, double lo, double hi)
{
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    return lo + (hi - lo) * (double)(*state >> 11) / 9007199254740992.0;
}

/* Largest difference between the frames 0..6 at q and at q2. */
static double frames_difference(const double q[6], const double q2[6])
{
    double e = 0.0;
    for (int i = 0; i <= 6; ++i) {
        double p[3], R[3][3], p2[3], R2[3][3];
        ck_assert_int_eq(jaco2_kin_frame(q, i, p, R), 0);
        ck_assert_int_eq(jaco2_kin_frame(q2, i, p2, R2), 0);
        for (int r = 0; r < 3; ++r) {
            e = fmax(e, fabs(p[r] - p2[r]));
            for (int c = 0; c < 3; ++c) {
                e = fmax(e, fabs(R[r][c] - R2[r][c]));
            }
        }
    }
    return e;
}

/* Wrap-around: whole turns added to joints 1, 4, 5, 6 (which turn over many,
 * +-10000 degrees) leave every frame where it was, to 1e-12, over random
 * poses and at the limits of each joint. */
START_TEST(whole_turns_change_no_frame)
{
    static const long lo_mdeg[] = JACO2_POS_MIN_MDEG_BY_NODE;
    static const long hi_mdeg[] = JACO2_POS_MAX_MDEG_BY_NODE;
    unsigned long long state = 0x9e3779b97f4a7c15ULL;
    for (int n = 0; n < 2000; ++n) {
        double q[6], q2[6];
        for (int j = 0; j < 6; ++j) {
            const double lo = fmax((double)lo_mdeg[j] / 1000.0, -1000.0);
            const double hi = fmin((double)hi_mdeg[j] / 1000.0, 1000.0);
            q[j] = uniform(&state, lo, hi) * DEG;
        }
        if (n < 12) { /* joint n/2 at its lower, then upper limit */
            q[n / 2] = (double)(n % 2 ? hi_mdeg[n / 2] : lo_mdeg[n / 2]) / 1000.0 * DEG;
        }
        for (int j = 0; j < 6; ++j) {
            const int turns = (j == 1 || j == 2) ? 0 : (int)uniform(&state, -25.0, 25.0);
            q2[j] = q[j] + turns * 360.0 * DEG;
        }
        const double e = frames_difference(q, q2);
        ck_assert_msg(e < 1e-12, "pose %d: whole turns moved a frame by %.3g", n, e);
    }
}
END_TEST

static Suite *kin_c_suite(void)
{
    Suite *s = suite_create("kin_c");
    TCase *tc = tcase_create("kin_c");
    tcase_add_test(tc, dh_figure_pose);
    tcase_add_test(tc, frames_and_nulls);
    tcase_add_test(tc, whole_turns_change_no_frame);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(kin_c_suite)
