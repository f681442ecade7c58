/*
 * test_phys_arm.c -- the arm's physics against the seed's rules and
 * against identities: forward kinematics, gravity, potential energy,
 * load inertia, accelerometers, and the actuators' torque margin.
 */
#include <math.h>
#include <string.h>

#include "arm.h"
#include "plant.h"
#include "unit.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static sp_arm_model_t M;
static void setup(void) { sp_arm_model_default(&M); }

static void pose_deg(double out[6], double a, double b, double c, double d, double e, double f)
{
    const double v[6] = {a, b, c, d, e, f};
    for (int i = 0; i < 6; i++)
        out[i] = v[i] * DEG;
}

/* deterministic pseudo-random poses within the joints' ranges */
static uint64_t lcg = 12345u;
static double urand(double lo, double hi)
{
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * (double)(lcg >> 11) * 0x1.0p-53;
}
static void random_pose(double q[6])
{
    q[0] = urand(-PI, PI);
    q[1] = urand(50.0, 310.0) * DEG;
    q[2] = urand(19.0, 341.0) * DEG;
    q[3] = urand(-PI, PI);
    q[4] = urand(-PI, PI);
    q[5] = urand(-PI, PI);
}

static double dist3(const double a[3], const double b[3])
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

static sp_arm_state_t eval(const double q[6])
{
    sp_arm_state_t s;
    ck_assert_int_eq(sp_arm_eval(&M, q, NULL, NULL, &s), SP_OK);
    return s;
}

/* ---- kinematics ------------------------------------------------------------ */

START_TEST(reset_pose_is_upright)
{
    double q[6];
    pose_deg(q, 180, 180, 180, 180, 180, 180);
    sp_arm_state_t s = eval(q);
    /* shoulder at D1, elbow straight above it, forearm continuing upward */
    ck_assert_double_eq_tol(s.frame[1].p[2], M.D1, 1e-12);
    ck_assert_double_eq_tol(s.frame[2].p[2], M.D1 + M.D2, 1e-12);
    ck_assert_double_eq_tol(hypot(s.frame[2].p[0], s.frame[2].p[1]), 0.0, 1e-12);
    ck_assert_double_eq_tol(s.act_pos_m[3][2] - s.frame[3].p[2], M.D3, 1e-12); /* J4 above */
    /* everything lies in one vertical plane (x = 0): the seed's "gravity
     * does not influence joint torques" */
    for (int i = 0; i <= 6; i++)
        ck_assert_double_eq_tol(s.frame[i].p[0], 0.0, 1e-12);
    for (int b = 0; b < SP_ARM_BODIES; b++)
        ck_assert_double_eq_tol(s.com_m[b][0], 0.0, 1e-12);
    /* the hand is above the elbow */
    ck_assert(s.frame[6].p[2] > s.frame[2].p[2]);
}
END_TEST

START_TEST(torque_zero_pose_is_a_candle)
{
    double q[6];
    pose_deg(q, 0, 180, 180, 0, 0, 180);
    sp_arm_state_t s = eval(q);
    /* the hand's axis points straight up: the whole arm is a vertical
     * column, which also removes the perpendicular torques */
    ck_assert_double_eq_tol(s.frame[6].r[2][2], 1.0, 1e-12);
    ck_assert(s.frame[6].p[2] > M.D1 + M.D2 + M.D3);
    /* the hand's centre of mass lies on the vertical through the hand */
    ck_assert_double_eq_tol(s.com_m[SP_ARM_HAND][0], s.frame[6].p[0], 1e-12);
    ck_assert_double_eq_tol(s.com_m[SP_ARM_HAND][1], s.frame[6].p[1], 1e-12);
}
END_TEST

START_TEST(figure4_pose)
{
    /* seed, Figure 4: [180, 270, 90, 180, 180, 0]: the upper arm
     * horizontal, the forearm hanging down from the elbow */
    double q[6];
    pose_deg(q, 180, 270, 90, 180, 180, 0);
    sp_arm_state_t s = eval(q);
    ck_assert_double_eq_tol(s.frame[2].p[2], M.D1, 1e-12);
    ck_assert_double_eq_tol(hypot(s.frame[2].p[0], s.frame[2].p[1]), M.D2, 1e-12);
    ck_assert_double_eq_tol(s.frame[3].p[2] - s.act_pos_m[3][2], M.D3, 1e-12);
}
END_TEST

START_TEST(dh_conversion_round_trip_and_seed_offsets)
{
    double Q[6], q[6], back[6];
    pose_deg(Q, 180, 180, 180, 180, 180, 180);
    sp_arm_dh_from_arm(Q, q);
    /* seed: Q1 = -q1, Q2 = q2 + 90, Q3 = q3 - 90, Q4 = q4, Q5 = q5 + 180, Q6 = q6 - 90 */
    ck_assert_double_eq_tol(q[0], -PI, 1e-12);
    ck_assert_double_eq_tol(q[1], PI / 2, 1e-12);
    ck_assert_double_eq_tol(q[2], 1.5 * PI, 1e-12);
    ck_assert_double_eq_tol(q[3], PI, 1e-12);
    ck_assert_double_eq_tol(q[4], 0.0, 1e-12);
    ck_assert_double_eq_tol(q[5], 1.5 * PI, 1e-12);
    for (int k = 0; k < 50; k++) {
        random_pose(Q);
        sp_arm_dh_from_arm(Q, q);
        sp_arm_arm_from_dh(q, back);
        for (int i = 0; i < 6; i++)
            ck_assert_double_eq_tol(back[i], Q[i], 1e-12);
    }
}
END_TEST

START_TEST(rotations_stay_orthonormal)
{
    double Q[6];
    for (int k = 0; k < 100; k++) {
        random_pose(Q);
        sp_arm_state_t s = eval(Q);
        for (int f = 0; f <= 6; f++) {
            const double(*r)[3] = s.frame[f].r;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    double d = r[0][a] * r[0][b] + r[1][a] * r[1][b] + r[2][a] * r[2][b];
                    ck_assert_double_eq_tol(d, a == b ? 1.0 : 0.0, 1e-12);
                }
            double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
                         r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                         r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            ck_assert_double_eq_tol(det, 1.0, 1e-12);
        }
    }
}
END_TEST

START_TEST(link_lengths_do_not_depend_on_pose)
{
    /* the distances between consecutive actuator centres are the seed's
     * lengths: D2 (shoulder-elbow) with the elbow's lateral offset e2 across
     * it (actuator 3's centre is O3, docs/decisions.md), D3 (elbow-wrist),
     * D4 and D5 across the 60-degree bends */
    double Q[6];
    for (int k = 0; k < 50; k++) {
        random_pose(Q);
        sp_arm_state_t s = eval(Q);
        ck_assert_double_eq_tol(dist3(s.act_pos_m[1], s.act_pos_m[2]),
                                sqrt(M.D2 * M.D2 + M.e2 * M.e2), 1e-12);
        ck_assert_double_eq_tol(dist3(s.act_pos_m[2], s.act_pos_m[3]), M.D3, 1e-12);
        ck_assert_double_eq_tol(dist3(s.act_pos_m[3], s.act_pos_m[4]), M.D4, 1e-12);
        ck_assert_double_eq_tol(dist3(s.act_pos_m[4], s.act_pos_m[5]), M.D5, 1e-12);
        ck_assert_double_eq_tol(dist3(s.act_pos_m[5], s.frame[6].p), M.D6, 1e-12);
    }
}
END_TEST

START_TEST(positive_rotation_is_ccw_about_actuator_z)
{
    /* turning Q_i by +d moves a distal point by d * z_A x (p - J_i): a
     * positive rotation is counter-clockwise about the actuator's z_A */
    double Q[6];
    for (int k = 0; k < 30; k++) {
        random_pose(Q);
        sp_arm_state_t s0 = eval(Q);
        for (unsigned i = 0; i < 6; i++) {
            const double h = 1e-7;
            double Qh[6];
            memcpy(Qh, Q, sizeof Qh);
            Qh[i] += h;
            sp_arm_state_t s1 = eval(Qh);
            double ra[3][3];
            sp_arm_actuator_rot(&M, &s0, i, ra);
            const double z[3] = {ra[0][2], ra[1][2], ra[2][2]};
            const double *p = s0.frame[6].p, *j = s0.act_pos_m[i];
            const double r[3] = {p[0] - j[0], p[1] - j[1], p[2] - j[2]};
            const double v[3] = {z[1] * r[2] - z[2] * r[1], z[2] * r[0] - z[0] * r[2],
                                 z[0] * r[1] - z[1] * r[0]};
            for (int c = 0; c < 3; c++)
                ck_assert_double_eq_tol((s1.frame[6].p[c] - p[c]) / h, v[c], 1e-6);
        }
    }
}
END_TEST

/* ---- gravity ------------------------------------------------------------------ */

START_TEST(gravity_zero_at_reset_pose)
{
    double q[6];
    pose_deg(q, 180, 180, 180, 180, 180, 180);
    sp_arm_state_t s = eval(q);
    for (int i = 0; i < 6; i++)
        ck_assert_double_eq_tol(s.gravity_Nm[i], 0.0, 1e-12);
}
END_TEST

START_TEST(gravity_zero_at_torque_zero_pose_any_q1)
{
    /* seed: zero the torque sensors at [*, 180, 180, 0, 0, 180] */
    for (double q1 = -360.0; q1 <= 360.0; q1 += 22.5) {
        double q[6];
        pose_deg(q, q1, 180, 180, 0, 0, 180);
        sp_arm_state_t s = eval(q);
        for (int i = 0; i < 6; i++)
            ck_assert_double_eq_tol(s.gravity_Nm[i], 0.0, 1e-12);
    }
}
END_TEST

START_TEST(gravity_never_loads_vertical_axis_or_hand_roll)
{
    /* joint 1 turns about the vertical: gravity has no moment about it;
     * the hand's centre of mass lies on joint 6's axis */
    double Q[6];
    for (int k = 0; k < 200; k++) {
        random_pose(Q);
        sp_arm_state_t s = eval(Q);
        ck_assert_double_eq_tol(s.gravity_Nm[0], 0.0, 1e-12);
        ck_assert_double_eq_tol(s.gravity_Nm[5], 0.0, 1e-12);
    }
}
END_TEST

START_TEST(gravity_on_joint2_largest_when_horizontal)
{
    /* straight arm (elbow 180, wrist as in the torque-zero pose): the
     * moment on joint 2 peaks with the arm horizontal (Q2 = 90 or 270) */
    double best = 0.0, best_q2 = 0.0;
    for (double q2 = 50.0; q2 <= 310.0; q2 += 0.25) {
        double q[6];
        pose_deg(q, 0, q2, 180, 0, 0, 180);
        sp_arm_state_t s = eval(q);
        if (fabs(s.gravity_Nm[1]) > best) {
            best = fabs(s.gravity_Nm[1]);
            best_q2 = q2;
        }
    }
    ck_assert(fabs(best_q2 - 90.0) <= 2.0 || fabs(best_q2 - 270.0) <= 2.0);
    /* its size: every moving mass at its horizontal distance from joint 2 */
    double q[6];
    pose_deg(q, 0, 270, 180, 0, 0, 180);
    sp_arm_state_t s = eval(q);
    double expect = 0.0;
    for (int b = 1; b < SP_ARM_BODIES; b++) {
        double dx = s.com_m[b][0] - s.frame[1].p[0], dy = s.com_m[b][1] - s.frame[1].p[1];
        expect += M.mass_kg[b] * M.g_m_s2 * hypot(dx, dy);
    }
    ck_assert_double_eq_tol(fabs(s.gravity_Nm[1]), expect, 0.05);
    ck_assert(expect > 15.0 && expect < 20.0);
    /* gravity pulls a horizontal arm down: at Q2 = 270 toward larger Q2 */
    ck_assert(s.gravity_Nm[1] > 0.0);
    pose_deg(q, 0, 90, 180, 0, 0, 180);
    ck_assert(eval(q).gravity_Nm[1] < 0.0);
}
END_TEST

START_TEST(gravity_is_minus_gradient_of_potential)
{
    double Q[6];
    for (int k = 0; k < 100; k++) {
        random_pose(Q);
        sp_arm_state_t s = eval(Q);
        for (int i = 0; i < 6; i++) {
            const double h = 1e-6;
            double a[6], b[6];
            memcpy(a, Q, sizeof a);
            memcpy(b, Q, sizeof b);
            a[i] += h;
            b[i] -= h;
            double fd = -(eval(a).potential_J - eval(b).potential_J) / (2 * h);
            ck_assert_double_eq_tol(s.gravity_Nm[i], fd, 1e-6);
        }
    }
}
END_TEST

START_TEST(load_inertia_matches_kinetic_energy)
{
    /* with joint i alone moving at unit speed, 2 * kinetic energy of the
     * point masses (finite-difference velocities) + m k^2 = M_ii */
    double Q[6];
    for (int k = 0; k < 50; k++) {
        random_pose(Q);
        sp_arm_state_t s = eval(Q);
        for (int i = 0; i < 6; i++) {
            const double h = 1e-6;
            double a[6], b[6];
            memcpy(a, Q, sizeof a);
            memcpy(b, Q, sizeof b);
            a[i] += h;
            b[i] -= h;
            sp_arm_state_t sa = eval(a), sb = eval(b);
            double two_ke = 0.0;
            for (int bd = 0; bd < SP_ARM_BODIES; bd++) {
                if (M.frame[bd] < (unsigned)i + 1u)
                    continue;
                double v2 = 0.0;
                for (int c = 0; c < 3; c++) {
                    double v = (sa.com_m[bd][c] - sb.com_m[bd][c]) / (2 * h);
                    v2 += v * v;
                }
                two_ke += M.mass_kg[bd] * (v2 + M.gyration_m[bd] * M.gyration_m[bd]);
            }
            ck_assert_double_eq_tol(s.inertia_kgm2[i], two_ke, 1e-6);
            ck_assert(s.inertia_kgm2[i] > 0.0);
        }
    }
}
END_TEST

/* ---- accelerometers ----------------------------------------------------------- */

START_TEST(accelerometers_read_1g_up_when_still)
{
    double Q[6];
    for (int k = 0; k < 100; k++) {
        if (k == 0)
            pose_deg(Q, 180, 180, 180, 180, 180, 180);
        else
            random_pose(Q);
        sp_arm_state_t s = eval(Q);
        for (unsigned i = 0; i < 6; i++) {
            const double *f = s.accel_m_s2[i];
            ck_assert_double_eq_tol(sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), 9.80665, 1e-9);
            /* in the base: straight up, as the kinematics puts the frame */
            double ra[3][3];
            sp_arm_actuator_rot(&M, &s, i, ra);
            for (int r = 0; r < 3; r++) {
                double b = ra[r][0] * f[0] + ra[r][1] * f[1] + ra[r][2] * f[2];
                ck_assert_double_eq_tol(b, r == 2 ? 9.80665 : 0.0, 1e-9);
            }
        }
    }
    /* at the reset pose: joint 1 (z_A down: Q1 turns clockwise seen from
     * above) reads -1 g on z, joint 4 (axis along the upright forearm,
     * positive Q4 clockwise seen from above) -1 g on z, joint 2
     * (horizontal axis) nothing on z */
    pose_deg(Q, 180, 180, 180, 180, 180, 180);
    sp_arm_state_t s = eval(Q);
    ck_assert_double_eq_tol(s.accel_m_s2[0][2], -9.80665, 1e-9);
    ck_assert_double_eq_tol(s.accel_m_s2[3][2], -9.80665, 1e-9);
    ck_assert_double_eq_tol(s.accel_m_s2[1][2], 0.0, 1e-9);
}
END_TEST

START_TEST(accelerometers_see_motion_as_kinematics_predicts)
{
    /* along Q(t) = Q0 + v t + a t^2 / 2, the specific force in the base is
     * the second time-derivative of each actuator centre minus gravity */
    double Q0[6], v[6], a[6];
    for (int k = 0; k < 20; k++) {
        random_pose(Q0);
        for (int i = 0; i < 6; i++) {
            v[i] = urand(-1.0, 1.0);
            a[i] = urand(-3.0, 3.0);
        }
        const double h = 1e-4;
        sp_arm_state_t st[3];
        for (int n = 0; n < 3; n++) {
            double t = (double)(n - 1) * h, Q[6];
            for (int i = 0; i < 6; i++)
                Q[i] = Q0[i] + v[i] * t + 0.5 * a[i] * t * t;
            ck_assert_int_eq(sp_arm_eval(&M, Q, NULL, NULL, &st[n]), SP_OK);
        }
        sp_arm_state_t s;
        ck_assert_int_eq(sp_arm_eval(&M, Q0, v, a, &s), SP_OK);
        for (unsigned i = 0; i < 6; i++) {
            double ra[3][3];
            sp_arm_actuator_rot(&M, &s, i, ra);
            for (int r = 0; r < 3; r++) {
                double fd = (st[2].act_pos_m[i][r] - 2 * st[1].act_pos_m[i][r] +
                             st[0].act_pos_m[i][r]) / (h * h);
                double g = r == 2 ? 9.80665 : 0.0;
                double b = ra[r][0] * s.accel_m_s2[i][0] + ra[r][1] * s.accel_m_s2[i][1] +
                           ra[r][2] * s.accel_m_s2[i][2];
                ck_assert_double_eq_tol(b, fd + g, 2e-4);
            }
        }
    }
}
END_TEST

START_TEST(bad_input_is_refused)
{
    double q[6] = {0};
    sp_arm_state_t s;
    sp_arm_pose_t f[7];
    ck_assert_int_eq(sp_arm_eval(NULL, q, NULL, NULL, &s), SP_ERR_NULL);
    ck_assert_int_eq(sp_arm_eval(&M, NULL, NULL, NULL, &s), SP_ERR_NULL);
    ck_assert_int_eq(sp_arm_fk(&M, q, NULL), SP_ERR_NULL);
    q[3] = NAN;
    ck_assert_int_eq(sp_arm_eval(&M, q, NULL, NULL, &s), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_arm_fk(&M, q, f), SP_ERR_NOT_FINITE);
    q[3] = 0.0;
    double v[6] = {0, 0, INFINITY, 0, 0, 0};
    ck_assert_int_eq(sp_arm_eval(&M, q, v, NULL, &s), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_arm_fk(&M, q, f), SP_OK);
}
END_TEST

/* ---- the actuators are strong enough: rated current holds the arm --------- */

START_TEST(rated_current_holds_arm_with_margin)
{
    /* worst gravity torque on each joint over a grid of poses within the
     * seed's limits; the cap current must give 1.5 times that, and holding
     * it must stay below the firmware's 70 degC derating start (25 degC
     * ambient, steady state) */
    double worst[6] = {0};
    for (double q2 = 50; q2 <= 310; q2 += 10)
        for (double q3 = 19; q3 <= 341; q3 += 12)
            for (double q4 = 0; q4 < 360; q4 += 30)
                for (double q5 = 0; q5 < 360; q5 += 30) {
                    double q[6];
                    pose_deg(q, 0, q2, q3, q4, q5, 0);
                    sp_arm_state_t s = eval(q);
                    for (int i = 0; i < 6; i++)
                        if (fabs(s.gravity_Nm[i]) > worst[i])
                            worst[i] = fabs(s.gravity_Nm[i]);
                }
    ck_assert(worst[1] > 15.0); /* the grid did find the horizontal arm */
    for (unsigned j = 1; j <= 6; j++) {
        sp_plant_params_t p;
        ck_assert_int_eq(sp_plant_params_for_node(j, &p), SP_OK);
        double at_cap = sp_plant_torque_for_current_Nm(&p, p.current_cap_A);
        ck_assert_msg(at_cap >= 1.5 * worst[j - 1], "joint %u: %.2f N*m at the cap, worst %.2f",
                      j, at_cap, worst[j - 1]);
        double hold = sp_plant_current_for_torque_A(&p, worst[j - 1]);
        ck_assert(hold <= p.current_cap_A / 1.5);
        ck_assert_msg(sp_plant_steady_winding_C(&p, hold, 25.0) < 70.0,
                      "joint %u heats to %.1f degC holding %.2f A", j,
                      sp_plant_steady_winding_C(&p, hold, 25.0), hold);
    }
}
END_TEST

static Suite *phys_arm_suite(void)
{
    Suite *s = suite_create("phys_arm");
    TCase *k = tcase_create("kinematics");
    tcase_add_checked_fixture(k, setup, NULL);
    tcase_add_test(k, reset_pose_is_upright);
    tcase_add_test(k, torque_zero_pose_is_a_candle);
    tcase_add_test(k, figure4_pose);
    tcase_add_test(k, dh_conversion_round_trip_and_seed_offsets);
    tcase_add_test(k, rotations_stay_orthonormal);
    tcase_add_test(k, link_lengths_do_not_depend_on_pose);
    tcase_add_test(k, positive_rotation_is_ccw_about_actuator_z);
    tcase_add_test(k, bad_input_is_refused);
    suite_add_tcase(s, k);
    TCase *g = tcase_create("gravity");
    tcase_add_checked_fixture(g, setup, NULL);
    tcase_add_test(g, gravity_zero_at_reset_pose);
    tcase_add_test(g, gravity_zero_at_torque_zero_pose_any_q1);
    tcase_add_test(g, gravity_never_loads_vertical_axis_or_hand_roll);
    tcase_add_test(g, gravity_on_joint2_largest_when_horizontal);
    tcase_add_test(g, gravity_is_minus_gradient_of_potential);
    tcase_add_test(g, load_inertia_matches_kinetic_energy);
    tcase_add_test(g, rated_current_holds_arm_with_margin);
    tcase_set_timeout(g, 30);
    suite_add_tcase(s, g);
    TCase *a = tcase_create("accelerometers");
    tcase_add_checked_fixture(a, setup, NULL);
    tcase_add_test(a, accelerometers_read_1g_up_when_still);
    tcase_add_test(a, accelerometers_see_motion_as_kinematics_predicts);
    suite_add_tcase(s, a);
    return s;
}

UNIT_MAIN(phys_arm_suite)
