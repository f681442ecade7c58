/*
 * test_kin.cpp -- Check suite of host/kin: identities (Jacobian against finite
 * differences of FK, orthonormal rotations, angle round trips, gravity
 * torques against finite differences of the potential energy), the poses
 * derived by hand in docs/kinematics.md, the seed's gravity-free poses, and
 * agreement with orocos KDL built from the same DH table (every frame and
 * the Jacobian, the C interface too, over poses at the limits, on the
 * quadrant boundaries, over many turns and at random).
 */
#include "jaco2_arm.h"
#include "jaco2_kin.hpp"
#include "jaco2_kin_c.h"
#include "unit.h"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <algorithm>
#include <limits>
#include <random>
#include <vector>

using jaco2::kin::Data;
using jaco2::kin::Model;
using jaco2::kin::Vector6d;
namespace kin = jaco2::kin;

namespace {

constexpr int kRandomPoses = 500;

/* Random arm angles within the software limits (joints 1, 4, 5, 6 over
 * several turns). */
Vector6d random_pose_deg(std::mt19937 &rng)
{
    const Model m = kin::make_model();
    Vector6d q;
    for (Eigen::Index i = 0; i < 6; ++i) {
        const kin::JointLimits &l = m.limits[static_cast<std::size_t>(i)];
        const double lo = std::max(l.min_deg, -1000.0), hi = std::min(l.max_deg, 1000.0);
        q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return q;
}

Vector6d deg6(double a, double b, double c, double d, double e, double f)
{
    Vector6d q;
    q << a, b, c, d, e, f;
    return q;
}

Data fk_deg(const Model &m, const Vector6d &q_deg)
{
    Data d;
    kin::forward_kinematics(m, d, kin::rad_from_deg(q_deg));
    return d;
}

/* The seed's lengths (jaco2_arm.h) and the derived wrist offsets, computed
 * here from the seed's formulas (not taken from the model). */
struct Lengths {
    double D1 = JACO2_D1_M, D2 = JACO2_D2_M, D3 = JACO2_D3_M, D4 = JACO2_D4_M, D5 = JACO2_D5_M,
           D6 = JACO2_D6_M, e2 = JACO2_E2_M;
    double w = std::sin(kin::kPi / 6.0) / std::sin(kin::kPi / 3.0);
    double d4b = D3 + w * D4, d5b = w * D4 + w * D5, d6b = w * D5 + D6;
};

void assert_vec_near(const Eigen::Vector3d &got, const Eigen::Vector3d &want, double tol,
                     const char *what)
{
    const double err = (got - want).norm();
    ck_assert_msg(err < tol, "%s: got (%.9f, %.9f, %.9f), want (%.9f, %.9f, %.9f), |err| %.3g",
                  what, got.x(), got.y(), got.z(), want.x(), want.y(), want.z(), err);
}

void assert_mat_near(const Eigen::Matrix3d &got, const Eigen::Matrix3d &want, double tol,
                     const char *what)
{
    const double err = (got - want).cwiseAbs().maxCoeff();
    ck_assert_msg(err < tol, "%s: rotation differs by %.3g", what, err);
}

} // namespace

/* ---- The model holds the seed's numbers -------------------------------- */

/* kin::sin_cos against the C library: within 2 ulp on [-200, 200] rad (the
 * DH angles of +-10000 deg joints reach 175 rad), relative near the zeros,
 * exact signs at the quadrant boundaries, the library's own answer beyond
 * 1e5 and for NaN and infinities. */
START_TEST(sin_cos_agrees_with_the_library)
{
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-200.0, 200.0);
    const double ulp1 = std::numeric_limits<double>::epsilon();
    for (int n = 0; n < 400000; ++n) {
        const double x = u(rng);
        double s, c;
        kin::sin_cos(x, s, c);
        const double es = std::fabs(s - std::sin(x)), ec = std::fabs(c - std::cos(x));
        ck_assert_msg(es <= 2.0 * ulp1 && ec <= 2.0 * ulp1, "x = %.17g: sin off %g, cos off %g", x,
                      es, ec);
    }
    /* near k * pi/2 the small one of the two is right relative to its size */
    for (int k = -120; k <= 120; ++k) {
        for (double d : {0.0, 1e-12, -1e-9, 3e-7, -1e-4}) {
            const double x = k * (kin::kPi / 2.0) + d;
            double s, c;
            kin::sin_cos(x, s, c);
            const double ls = std::sin(x), lc = std::cos(x);
            ck_assert_msg(std::fabs(s - ls) <= 4.0 * ulp1 * std::max(std::fabs(ls), 1e-300) ||
                              std::fabs(s - ls) <= 1e-300,
                          "sin(%.17g) = %.17g, library %.17g", x, s, ls);
            ck_assert_msg(std::fabs(c - lc) <= 4.0 * ulp1 * std::max(std::fabs(lc), 1e-300),
                          "cos(%.17g) = %.17g, library %.17g", x, c, lc);
        }
    }
    for (double x : {1.0e5, -3.0e7, 1.0e300, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()}) {
        double s, c;
        kin::sin_cos(x, s, c);
        const double ls = std::sin(x), lc = std::cos(x);
        ck_assert(std::isnan(ls) ? std::isnan(s) : s == ls);
        ck_assert(std::isnan(lc) ? std::isnan(c) : c == lc);
    }
}
END_TEST

START_TEST(model_has_seed_numbers)
{
    const Model m = kin::make_model();
    const Lengths L;
    ck_assert_double_eq_tol(m.d4b_m, L.d4b, 1e-12);
    ck_assert_double_eq_tol(m.d5b_m, L.d5b, 1e-12);
    ck_assert_double_eq_tol(m.d6b_m, L.d6b, 1e-12);
    /* Seed's table rows 4 and 5: alpha is 2*aa = 60 deg (decisions.md). */
    ck_assert_double_eq_tol(m.dh[3].alpha_rad(), kin::kPi / 3.0, 1e-12);
    ck_assert_double_eq_tol(m.dh[4].alpha_rad(), kin::kPi / 3.0, 1e-12);
    /* The whole table (alpha, a, d), row by row as the seed writes it,
     * against the lengths above (make_model takes it from jaco2_arm.h). */
    const double want[6][3] = {{kin::kPi / 2.0, 0.0, L.D1},  {kin::kPi, L.D2, 0.0},
                               {kin::kPi / 2.0, 0.0, -L.e2}, {kin::kPi / 3.0, 0.0, -L.d4b},
                               {kin::kPi / 3.0, 0.0, -L.d5b}, {kin::kPi, 0.0, -L.d6b}};
    for (std::size_t i = 0; i < kin::kNumJoints; ++i) {
        ck_assert_double_eq_tol(m.dh[i].alpha_rad(), want[i][0], 1e-12);
        ck_assert_double_eq_tol(m.dh[i].a_m(), want[i][1], 1e-12);
        ck_assert_double_eq_tol(m.dh[i].d_m(), want[i][2], 1e-12);
    }
    double total = 0.0;
    for (const kin::PointMass &pm : m.masses) {
        total += pm.mass_kg;
    }
    /* the seed's eight masses add up to 4.20 kg */
    ck_assert_double_eq_tol(total, 4.20, 1e-12);
    ck_assert_double_eq_tol(m.limits[1].min_deg, JACO2_NODE2_POS_MIN_MDEG / 1000.0, 1e-12);
    ck_assert_double_eq_tol(m.limits[2].max_deg, JACO2_NODE3_POS_MAX_MDEG / 1000.0, 1e-12);
    ck_assert_double_eq_tol(m.limits[0].speed_cap_deg_s, JACO2_BIG_SPEED_CAP_RPM * 6.0, 1e-12);
    ck_assert_double_eq_tol(m.limits[5].speed_cap_deg_s, JACO2_SMALL_SPEED_CAP_RPM * 6.0, 1e-12);
    /* Fingers: 0..18.9 mm = 0..6800 deg of the motor; the cap is the nodes'
     * (0x6080 rpm x 6 deg/s), not above the seed's 30 mm/s. */
    ck_assert_double_eq_tol(m.finger.max_mm * m.finger.motor_deg_per_mm, JACO2_FINGER_TRAVEL_DEG, 1e-9);
    ck_assert_double_eq_tol(m.finger.speed_cap_mm_s * m.finger.motor_deg_per_mm,
                            JACO2_FINGER_SPEED_CAP_RPM * 6.0, 1e-9);
    ck_assert(m.finger.speed_cap_mm_s <= JACO2_FINGER_SPEED_MM_S);
    ck_assert(m.finger.speed_cap_mm_s > JACO2_FINGER_SPEED_MM_S * 0.999);
}
END_TEST

/* ---- Angles --------------------------------------------------------------- */

START_TEST(dh_angles_of_seed_poses)
{
    const Model m = kin::make_model();
    /* Reset [180]*6: Q1dh = -180, Q2dh = 180 - 90, Q3dh = 180 + 90,
     * Q4dh = 180, Q5dh = 180 - 180, Q6dh = 180 + 90. */
    Vector6d dh = kin::deg_from_rad(kin::dh_from_arm(m, kin::rad_from_deg(deg6(180, 180, 180, 180, 180, 180))));
    const Vector6d want = deg6(-180, 90, 270, 180, 0, 270);
    ck_assert_msg((dh - want).cwiseAbs().maxCoeff() < 1e-9, "reset pose in DH angles");
    dh = kin::deg_from_rad(kin::dh_from_arm(m, kin::rad_from_deg(deg6(180, 270, 90, 180, 180, 0))));
    ck_assert_msg((dh - deg6(-180, 180, 180, 180, 0, 90)).cwiseAbs().maxCoeff() < 1e-9,
                  "figure-4 pose in DH angles");
}
END_TEST

START_TEST(arm_dh_round_trip)
{
    const Model m = kin::make_model();
    std::mt19937 rng(1);
    for (int n = 0; n < kRandomPoses; ++n) {
        const Vector6d q = kin::rad_from_deg(random_pose_deg(rng));
        const Vector6d back = kin::arm_from_dh(m, kin::dh_from_arm(m, q));
        ck_assert_msg((back - q).cwiseAbs().maxCoeff() < 1e-12, "arm->dh->arm pose %d", n);
        const Vector6d back2 = kin::dh_from_arm(m, kin::arm_from_dh(m, q));
        ck_assert_msg((back2 - q).cwiseAbs().maxCoeff() < 1e-12, "dh->arm->dh pose %d", n);
        const Vector6d deg = kin::deg_from_rad(kin::rad_from_deg(q));
        ck_assert_msg((deg - q).cwiseAbs().maxCoeff() < 1e-9, "deg<->rad pose %d", n);
    }
}
END_TEST

START_TEST(limits_name_the_first_joint_outside)
{
    const Model m = kin::make_model();
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(180, 180, 180, 180, 180, 180)), -1);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 50, 19, 0, 0, 0)), -1);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 310, 341, 0, 0, 0)), -1);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 49.9, 180, 0, 0, 0)), 1);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 180, 341.1, 0, 0, 0)), 2);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(10001, 180, 180, 0, 0, 0)), 0);
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 180, 180, 0, 0, -10000.5)), 5);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    ck_assert_int_eq(kin::first_joint_outside_limits(m, deg6(0, 180, 180, nan, 0, 0)), 3);
}
END_TEST

/* ---- FK against the poses derived by hand (docs/kinematics.md) ---------- */

START_TEST(fk_reset_pose_by_hand)
{
    const Model m = kin::make_model();
    const Lengths L;
    const double c30 = std::sqrt(3.0) / 2.0;
    const Data d = fk_deg(m, deg6(180, 180, 180, 180, 180, 180));
    /* Upper arm and forearm straight up; wrist bent 120 deg towards +y. */
    assert_vec_near(d.X_BT.translation(),
                    Eigen::Vector3d(0.0, L.e2 + c30 * (L.d5b + L.d6b),
                                    L.D1 + L.D2 + L.d4b + 0.5 * (L.d5b - L.d6b)),
                    1e-12, "reset: p_BT");
    /* The numbers of docs/kinematics.md, to the printed digits. */
    assert_vec_near(d.X_BT.translation(), Eigen::Vector3d(0.0, 0.2595142, 0.8769725), 1e-6,
                    "reset: p_BT in digits");
    Eigen::Matrix3d R;
    R << 0.0, 1.0, 0.0,
         0.5, 0.0, c30,
         c30, 0.0, -0.5;
    assert_mat_near(d.X_BT.linear(), R, 1e-12, "reset: R_BT");
    /* Intermediate frames of the derivation. */
    assert_vec_near(d.X_Bi[2].translation(), Eigen::Vector3d(0, 0, L.D1 + L.D2), 1e-12, "reset: p_B2");
    assert_vec_near(d.X_Bi[3].translation(), Eigen::Vector3d(0, L.e2, L.D1 + L.D2), 1e-12, "reset: p_B3");
    assert_vec_near(d.X_Bi[4].translation(), Eigen::Vector3d(0, L.e2, L.D1 + L.D2 + L.d4b), 1e-12,
                    "reset: p_B4");
    assert_vec_near(d.X_Bi[3].linear().col(2), Eigen::Vector3d(0, 0, -1), 1e-12, "reset: z3");
    assert_vec_near(d.X_Bi[4].linear().col(2), Eigen::Vector3d(0, -c30, -0.5), 1e-12, "reset: z4");
    assert_vec_near(d.X_Bi[5].linear().col(2), Eigen::Vector3d(0, -c30, 0.5), 1e-12, "reset: z5");
}
END_TEST

START_TEST(fk_dh_figure_pose_by_hand)
{
    const Model m = kin::make_model();
    const Lengths L;
    const double c30 = std::sqrt(3.0) / 2.0;
    const Data d = fk_deg(m, deg6(180, 270, 90, 180, 180, 0));
    /* Upper arm along +x, forearm hanging down, wrist bent up towards +y. */
    assert_vec_near(d.X_BT.translation(),
                    Eigen::Vector3d(L.D2, L.e2 + c30 * (L.d5b + L.d6b),
                                    L.D1 - L.d4b - 0.5 * L.d5b + 0.5 * L.d6b),
                    1e-12, "figure 4: p_BT");
    assert_vec_near(d.X_BT.translation(), Eigen::Vector3d(0.41, 0.2595142, 0.0840275), 1e-6,
                    "figure 4: p_BT in digits");
    Eigen::Matrix3d R;
    R << 0.0, 1.0, 0.0,
         -0.5, 0.0, c30,
         c30, 0.0, 0.5;
    assert_mat_near(d.X_BT.linear(), R, 1e-12, "figure 4: R_BT");
    assert_vec_near(d.X_Bi[3].translation(), Eigen::Vector3d(L.D2, L.e2, L.D1), 1e-12,
                    "figure 4: p_B3");
    assert_vec_near(d.X_Bi[3].linear().col(2), Eigen::Vector3d(0, 0, 1), 1e-12, "figure 4: z3");
}
END_TEST

START_TEST(fk_torque_zero_pose_is_straight_up)
{
    /* [*, 180, 180, 0, 0, 180]: upper arm and forearm straight up; the two
     * 60-degree wrist bends cancel (DH q5 = -180), so the hand points straight
     * up too, its axis shifted sideways by the wrist's zigzag: the d5b leg
     * leans 60 deg, rising 0.5*d5b and shifting sin(60)*d5b = D4 against the
     * e2 offset, along joint 2's axis (docs/kinematics.md). */
    const Model m = kin::make_model();
    const Lengths L;
    std::mt19937 rng(7);
    for (int n = 0; n < 50; ++n) {
        const double q1 = std::uniform_real_distribution<double>(-720.0, 720.0)(rng);
        const Data d = fk_deg(m, deg6(q1, 180, 180, 0, 0, 180));
        const Eigen::Vector3d p = d.X_BT.translation();
        ck_assert_double_eq_tol(p.z(), L.D1 + L.D2 + L.d4b + 0.5 * L.d5b + L.d6b, 1e-12);
        ck_assert_double_eq_tol(std::hypot(p.x(), p.y()), L.D4 - L.e2, 1e-12);
        /* The hand points up. */
        assert_vec_near(d.X_BT.linear().col(2), Eigen::Vector3d(0, 0, 1), 1e-12, "hand axis");
        /* The offset lies along joint 2's axis (z of frame 1). */
        const Eigen::Vector3d z1 = d.X_Bi[1].linear().col(2);
        ck_assert_double_eq_tol(std::fabs(p.dot(z1)), L.D4 - L.e2, 1e-12);
    }
    const Data d = fk_deg(m, deg6(180, 180, 180, 0, 0, 180));
    assert_vec_near(d.X_BT.translation(), Eigen::Vector3d(0.0, -0.0643, 1.1811451), 1e-6,
                    "torque-zero pose in digits");
}
END_TEST

/* Joint 1 turns everything about the base's z axis, against the DH sense
 * (Q1 arm = -Q1 DH). */
START_TEST(fk_joint1_rotates_about_base_z)
{
    const Model m = kin::make_model();
    std::mt19937 rng(3);
    for (int n = 0; n < 100; ++n) {
        const Vector6d q = random_pose_deg(rng);
        const double dq = std::uniform_real_distribution<double>(-360.0, 360.0)(rng);
        Vector6d q2 = q;
        q2(0) += dq;
        const Data a = fk_deg(m, q), b = fk_deg(m, q2);
        const Eigen::Matrix3d Rz =
            Eigen::AngleAxisd(-dq * kin::kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        assert_vec_near(b.X_BT.translation(), Rz * a.X_BT.translation(), 1e-12, "p_BT turned");
        assert_mat_near(b.X_BT.linear(), Rz * a.X_BT.linear(), 1e-12, "R_BT turned");
    }
}
END_TEST

/* The seed's lengths come back out of the geometry: |W4 - W3| = D3,
 * |W5 - W4| = D4, |W6 - W5| = D5, |hand - W6| = D6 at every pose. With the
 * misprinted alpha = 2*pi, |W5 - W4| would be 2*sa/s2a*D4 = 1.15*D4. */
START_TEST(fk_reproduces_seed_link_lengths)
{
    const Model m = kin::make_model();
    const Lengths L;
    std::mt19937 rng(5);
    for (int n = 0; n < kRandomPoses; ++n) {
        const Data d = fk_deg(m, random_pose_deg(rng));
        const Eigen::Vector3d W3 = kin::mass_position_B(m, d, 3);
        const Eigen::Vector3d W4 = kin::mass_position_B(m, d, 4);
        const Eigen::Vector3d W5 = kin::mass_position_B(m, d, 5);
        const Eigen::Vector3d W6 = kin::mass_position_B(m, d, 6);
        const Eigen::Vector3d H = kin::mass_position_B(m, d, 7);
        ck_assert_double_eq_tol((W4 - W3).norm(), L.D3, 1e-12);
        ck_assert_double_eq_tol((W5 - W4).norm(), L.D4, 1e-12);
        ck_assert_double_eq_tol((W6 - W5).norm(), L.D5, 1e-12);
        ck_assert_double_eq_tol((d.X_BT.translation() - W6).norm(), L.D6, 1e-12);
        ck_assert_double_eq_tol((H - W6).norm(), 0.085, 1e-12);
        /* Shoulder to elbow: D2 along the arm and e2 along joint 3's axis. */
        const Eigen::Vector3d W2 = kin::mass_position_B(m, d, 2);
        ck_assert_double_eq_tol((W3 - W2).norm(), std::hypot(L.D2, L.e2), 1e-12);
    }
}
END_TEST

/* ---- Identities ----------------------------------------------------------- */

START_TEST(rotations_stay_orthonormal)
{
    const Model m = kin::make_model();
    std::mt19937 rng(11);
    for (int n = 0; n < kRandomPoses; ++n) {
        const Data d = fk_deg(m, random_pose_deg(rng));
        for (std::size_t i = 0; i <= kin::kNumJoints; ++i) {
            const Eigen::Matrix3d R = d.X_Bi[i].linear();
            const double e = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
            ck_assert_msg(e < 1e-12, "pose %d frame %zu: |R'R - I| = %.3g", n, i, e);
            ck_assert_double_eq_tol(R.determinant(), 1.0, 1e-12);
        }
    }
}
END_TEST

START_TEST(jacobian_matches_finite_differences)
{
    const Model m = kin::make_model();
    std::mt19937 rng(13);
    const double h = 1e-6;
    for (int n = 0; n < 200; ++n) {
        const Vector6d q = kin::rad_from_deg(random_pose_deg(rng));
        Data d;
        kin::forward_kinematics(m, d, q);
        kin::tool_jacobian(m, d);
        for (Eigen::Index j = 0; j < 6; ++j) {
            Vector6d qp = q, qm = q;
            qp(j) += h;
            qm(j) -= h;
            Data dp, dm;
            kin::forward_kinematics(m, dp, qp);
            kin::forward_kinematics(m, dm, qm);
            const Eigen::Vector3d v = (dp.X_BT.translation() - dm.X_BT.translation()) / (2 * h);
            /* Orientation: R(q+h) R(q-h)^T = exp([w] 2h). */
            const Eigen::AngleAxisd aa(dp.X_BT.linear() * dm.X_BT.linear().transpose());
            const Eigen::Vector3d w = aa.axis() * aa.angle() / (2 * h);
            const double ev = (v - d.J_BT.block<3, 1>(0, j)).norm();
            const double ew = (w - d.J_BT.block<3, 1>(3, j)).norm();
            ck_assert_msg(ev < 1e-7, "pose %d joint %ld: linear column off by %.3g", n,
                          static_cast<long>(j), ev);
            ck_assert_msg(ew < 1e-7, "pose %d joint %ld: angular column off by %.3g", n,
                          static_cast<long>(j), ew);
        }
    }
}
END_TEST

START_TEST(jacobian_columns_follow_arm_directions)
{
    const Model m = kin::make_model();
    std::mt19937 rng(17);
    for (int n = 0; n < 50; ++n) {
        Data d = fk_deg(m, random_pose_deg(rng));
        kin::tool_jacobian(m, d);
        /* Q1 arm = -Q1 DH: the arm's joint 1 turns about -z of the base. */
        assert_vec_near(d.J_BT.block<3, 1>(3, 0), Eigen::Vector3d(0, 0, -1), 1e-15, "joint 1 axis");
        /* A full-rank Jacobian away from singular poses: the wrist is a real
         * wrist (rows 4/5 alpha = 60 deg, not 2*pi). */
        const double s = d.J_BT.jacobiSvd().singularValues()(5);
        ck_assert_msg(std::isfinite(s), "singular values finite");
    }
    /* A generic pose is far from singular... */
    Data d = fk_deg(m, deg6(275, 167.5, 57.5, 240, 82.5, 75));
    kin::tool_jacobian(m, d);
    ck_assert_msg(d.J_BT.jacobiSvd().singularValues()(5) > 0.05, "full rank at a generic pose");
    /* ...while the reset pose (elbow straight) is singular. */
    d = fk_deg(m, deg6(180, 180, 180, 180, 180, 180));
    kin::tool_jacobian(m, d);
    ck_assert_msg(d.J_BT.jacobiSvd().singularValues()(5) < 1e-9, "reset pose singular");
}
END_TEST

/* The seed's misprint taken literally (alpha = 2*pi on rows 4 and 5) puts
 * joints 4, 5 and 6 on one line: the Jacobian never reaches rank 6, which a
 * 6-DOF arm that orients its hand must. With 2*aa it does almost everywhere. */
START_TEST(misprinted_wrist_would_be_degenerate)
{
    const Model good = kin::make_model();
    Model bad = good;
    for (std::size_t i : {std::size_t{3}, std::size_t{4}}) {
        bad.dh[i] = kin::DhRow(2.0 * kin::kPi, bad.dh[i].a_m(), bad.dh[i].d_m());
    }
    std::mt19937 rng(37);
    int full_rank = 0;
    for (int n = 0; n < 200; ++n) {
        const Vector6d q = kin::rad_from_deg(random_pose_deg(rng));
        Data db, dg;
        kin::forward_kinematics(bad, db, q);
        kin::tool_jacobian(bad, db);
        ck_assert_msg(db.J_BT.jacobiSvd().singularValues()(5) < 1e-9, "alpha = 2*pi: rank 6?");
        kin::forward_kinematics(good, dg, q);
        kin::tool_jacobian(good, dg);
        full_rank += dg.J_BT.jacobiSvd().singularValues()(5) > 1e-3 ? 1 : 0;
    }
    ck_assert_int_ge(full_rank, 190);
}
END_TEST

START_TEST(gravity_matches_potential_energy_differences)
{
    const Model m = kin::make_model();
    std::mt19937 rng(19);
    const double h = 1e-6;
    for (int n = 0; n < 200; ++n) {
        const Vector6d q = kin::rad_from_deg(random_pose_deg(rng));
        Data d;
        kin::forward_kinematics(m, d, q);
        kin::gravity_torques(m, d);
        for (Eigen::Index j = 0; j < 6; ++j) {
            Vector6d qp = q, qm = q;
            qp(j) += h;
            qm(j) -= h;
            Data dp, dm;
            kin::forward_kinematics(m, dp, qp);
            kin::forward_kinematics(m, dm, qm);
            const double fd =
                (kin::potential_energy_J(m, dp) - kin::potential_energy_J(m, dm)) / (2 * h);
            ck_assert_msg(std::fabs(fd - d.tau_g_Nm(j)) < 1e-6,
                          "pose %d joint %ld: tau %.9f, dV/dq %.9f", n, static_cast<long>(j),
                          d.tau_g_Nm(j), fd);
        }
    }
}
END_TEST

/* ---- Gravity at the seed's poses ------------------------------------------ */

/* Seed: "the set zero position [180, 180, 180, 180, 180, 180] is good" (no
 * joint torque from gravity) "but ... [*, 180, 180, 0, 0, 180] ... also
 * limits perpendicular torques". */
START_TEST(gravity_free_at_torque_zero_pose)
{
    const Model m = kin::make_model();
    std::mt19937 rng(23);
    for (int n = 0; n < 100; ++n) {
        const double q1 = std::uniform_real_distribution<double>(-10000.0, 10000.0)(rng);
        Data d = fk_deg(m, deg6(q1, 180, 180, 0, 0, 180));
        kin::gravity_torques(m, d);
        ck_assert_msg(d.tau_g_Nm.cwiseAbs().maxCoeff() < 1e-12, "q1 %.3f: |tau| %.3g", q1,
                      d.tau_g_Nm.cwiseAbs().maxCoeff());
    }
}
END_TEST

START_TEST(gravity_free_at_reset_pose)
{
    const Model m = kin::make_model();
    Data d = fk_deg(m, deg6(180, 180, 180, 180, 180, 180));
    kin::gravity_torques(m, d);
    ck_assert_msg(d.tau_g_Nm.cwiseAbs().maxCoeff() < 1e-12, "|tau| %.3g",
                  d.tau_g_Nm.cwiseAbs().maxCoeff());
    /* ...but not free of the perpendicular moment the seed mentions: the
     * bent wrist holds the hand's weight off joint 2's line. */
    const Eigen::Vector3d hand = kin::mass_position_B(m, d, 7);
    ck_assert_msg(std::fabs(hand.y()) > 0.1, "hand off the vertical at reset: y %.3f", hand.y());
}
END_TEST

/* The seed prefers [*, 180, 180, 0, 0, 180] because it "also limits
 * perpendicular torques": the bending part of the weight's moment on every
 * actuator is smaller there than at the reset pose, and the axial part
 * (the gravity torque) is -tau_g. */
START_TEST(torque_zero_pose_limits_perpendicular_torques)
{
    const Model m = kin::make_model();
    Data a = fk_deg(m, deg6(180, 180, 180, 180, 180, 180));
    Data c = fk_deg(m, deg6(180, 180, 180, 0, 0, 180));
    kin::gravity_torques(m, a);
    kin::gravity_torques(m, c);
    for (std::size_t j = 0; j < 6; ++j) {
        const Eigen::Vector3d za = a.X_Bi[j].linear().col(2), zc = c.X_Bi[j].linear().col(2);
        const Eigen::Vector3d Ma = kin::gravity_moment_B(m, a, j), Mc = kin::gravity_moment_B(m, c, j);
        const double perp_a = (Ma - Ma.dot(za) * za).norm(), perp_c = (Mc - Mc.dot(zc) * zc).norm();
        ck_assert_msg(perp_c < perp_a, "joint %zu: bending %.3f N.m at torque-zero, %.3f at reset",
                      j + 1, perp_c, perp_a);
    }
    std::mt19937 rng(41);
    for (int n = 0; n < 100; ++n) {
        Data d = fk_deg(m, random_pose_deg(rng));
        kin::gravity_torques(m, d);
        for (std::size_t j = 0; j < kin::kNumJoints; ++j) {
            const Eigen::Vector3d axis = m.angle_map[j].sign * d.X_Bi[j].linear().col(2);
            ck_assert_double_eq_tol(kin::gravity_moment_B(m, d, j).dot(axis),
                                    -d.tau_g_Nm(static_cast<Eigen::Index>(j)), 1e-12);
        }
    }
}
END_TEST

/* Figure-4 pose by hand: upper arm horizontal along +x, everything beyond
 * joint 2 in the plane x = D2, so tau2 = -g * D2 * (m3 + m4 + m5 + m6 + mH)
 * and every other joint sees none. */
START_TEST(gravity_at_dh_figure_pose_by_hand)
{
    const Model m = kin::make_model();
    Data d = fk_deg(m, deg6(180, 270, 90, 180, 180, 0));
    kin::gravity_torques(m, d);
    const double want2 = -kin::kStandardGravity_m_s2 * JACO2_D2_M *
                         (JACO2_M3_KG + JACO2_M4_KG + JACO2_M5_KG + JACO2_M6_KG + JACO2_MH_KG);
    ck_assert_double_eq_tol(d.tau_g_Nm(1), want2, 1e-12);
    ck_assert_double_eq_tol(d.tau_g_Nm(1), -9.6095, 1e-4);
    for (Eigen::Index j : {0, 2, 3, 4, 5}) {
        ck_assert_msg(std::fabs(d.tau_g_Nm(j)) < 1e-12, "joint %ld: %.3g", static_cast<long>(j + 1),
                      d.tau_g_Nm(j));
    }
}
END_TEST

/* ---- Accelerometers ------------------------------------------------------- */

START_TEST(accelerometers_read_gravity_up)
{
    const Model m = kin::make_model();
    std::mt19937 rng(29);
    for (int n = 0; n < 100; ++n) {
        Data d = fk_deg(m, random_pose_deg(rng));
        kin::accelerometers_at_rest(m, d);
        kin::tool_jacobian(m, d);
        /* Joint 1 sits in the base and turns positive about -z (Q1 = -q1):
         * its z_A points down, so it always reads -g along z_A. */
        assert_vec_near(d.accel_at_rest_m_s2[0], Eigen::Vector3d(0, 0, -kin::kStandardGravity_m_s2),
                        1e-12, "joint 1 accelerometer");
        for (std::size_t j = 0; j < kin::kNumJoints; ++j) {
            const Eigen::Matrix3d R_BA = kin::actuator_rotation_B(m, d, j);
            ck_assert_double_eq_tol(R_BA.determinant(), 1.0, 1e-12);
            /* z_A is the joint's positive axis, the Jacobian's angular column. */
            assert_vec_near(R_BA.col(2), d.J_BT.block<3, 1>(3, static_cast<Eigen::Index>(j)), 1e-12, "z_A");
            ck_assert_double_eq_tol(d.accel_at_rest_m_s2[j].norm(), kin::kStandardGravity_m_s2, 1e-12);
            /* Back in the base frame it points up. */
            assert_vec_near(R_BA * d.accel_at_rest_m_s2[j],
                            Eigen::Vector3d(0, 0, kin::kStandardGravity_m_s2), 1e-12, "up");
        }
    }
    /* Reset pose by hand: frame 3 has z down, so joint 4 reads -g along its z. */
    Data d = fk_deg(m, deg6(180, 180, 180, 180, 180, 180));
    kin::accelerometers_at_rest(m, d);
    assert_vec_near(d.accel_at_rest_m_s2[3], Eigen::Vector3d(0, 0, -kin::kStandardGravity_m_s2),
                    1e-12, "joint 4 at reset");
}
END_TEST

/* ---- An independent peer: orocos KDL from the same DH table --------------- */

namespace {

KDL::Chain kdl_chain(const Model &m)
{
    KDL::Chain chain;
    for (const kin::DhRow &r : m.dh) {
        chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                      KDL::Frame::DH(r.a_m(), r.alpha_rad(), r.d_m(), 0.0)));
    }
    return chain;
}

/* Poses (the arm's angles, degrees) where a fast sin/cos or a product that
 * leaves out zeros could go wrong, then random ones: every joint at each of
 * its limits; whole multiples of 45 degrees (sin_cos's quadrant boundaries
 * and the zeros of sin and cos), exact and 1e-9 degrees either side, over
 * several turns; random over the whole range (+-10000 degrees, DH angles up
 * to 178 rad) and within +-1000 degrees; angles beyond sin_cos's reduction
 * (|q| >= 1e5 rad, where the C library's is used). */
std::vector<Vector6d> hard_poses_deg(const Model &m, std::mt19937 &rng)
{
    std::vector<Vector6d> out;
    for (std::size_t j = 0; j < kin::kNumJoints; ++j) {
        for (double lim : {m.limits[j].min_deg, m.limits[j].max_deg}) {
            Vector6d q = random_pose_deg(rng);
            q(static_cast<Eigen::Index>(j)) = lim;
            out.push_back(q);
            out.push_back(Vector6d::Constant(lim));
        }
    }
    std::uniform_int_distribution<int> eighth(-80, 80);
    for (int n = 0; n < 400; ++n) {
        for (double e : {0.0, 1e-9, -1e-9}) {
            Vector6d q;
            for (Eigen::Index j = 0; j < 6; ++j) {
                q(j) = 45.0 * eighth(rng) + e;
            }
            out.push_back(q);
        }
    }
    std::uniform_real_distribution<double> wide(-10000.0, 10000.0);
    for (int n = 0; n < 1000; ++n) {
        Vector6d q = random_pose_deg(rng);
        for (Eigen::Index j : {0, 3, 4, 5}) {
            q(j) = wide(rng);
        }
        out.push_back(q);
        out.push_back(random_pose_deg(rng));
    }
    for (double huge_rad : {1.0e5, -2.5e5, 3.0e7}) {
        Vector6d q = random_pose_deg(rng);
        q(3) = huge_rad * kin::kRadToDeg;
        q(5) = -huge_rad * kin::kRadToDeg;
        out.push_back(q);
    }
    return out;
}

/* Largest |ours - KDL| over frames 0..6 (positions and rotations) of q,
 * and of the tool Jacobian (KDL differentiates by DH angles, ours by the
 * arm's: a column flips with the angle map's sign). */
double kdl_difference(const Model &m, KDL::ChainFkSolverPos_recursive &fk,
                      KDL::ChainJntToJacSolver &jac, const Vector6d &q_arm_rad, const Data &d)
{
    const Vector6d qdh = kin::dh_from_arm(m, q_arm_rad);
    KDL::JntArray jq(6);
    for (unsigned i = 0; i < 6; ++i) {
        jq(i) = qdh(static_cast<Eigen::Index>(i));
    }
    std::vector<KDL::Frame> frames(kin::kNumJoints);
    KDL::Jacobian J(6);
    ck_assert_int_ge(fk.JntToCart(jq, frames), 0);
    ck_assert_int_ge(jac.JntToJac(jq, J), 0);
    frames.insert(frames.begin(), KDL::Frame::Identity());
    double e = 0.0;
    for (std::size_t f = 0; f <= kin::kNumJoints; ++f) {
        const Eigen::Matrix4d &X = d.X_Bi[f].matrix();
        for (int r = 0; r < 3; ++r) {
            e = std::max(e, std::fabs(frames[f].p(r) - X(r, 3)));
            for (int c = 0; c < 3; ++c) {
                e = std::max(e, std::fabs(frames[f].M(r, c) - X(r, c)));
            }
        }
        /* Only the 3x4 part is computed: the last row must stay 0 0 0 1. */
        e = std::max(e, (X.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff());
    }
    e = std::max(e, (d.X_BT.matrix() - d.X_Bi[kin::kNumJoints].matrix()).cwiseAbs().maxCoeff());
    for (unsigned r = 0; r < 6; ++r) {
        for (unsigned c = 0; c < 6; ++c) {
            const double sj = J(r, c) * m.angle_map[c].sign;
            e = std::max(e, std::fabs(sj - d.J_BT(static_cast<Eigen::Index>(r),
                                                 static_cast<Eigen::Index>(c))));
        }
    }
    return e;
}

} // namespace

/* Every frame and the tool Jacobian agree with KDL's to 1e-12 over the hard
 * and the random poses; one Data reused from pose to pose, as a caller does. */
START_TEST(fk_and_jacobian_agree_with_kdl)
{
    const Model m = kin::make_model();
    const KDL::Chain chain = kdl_chain(m);
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainJntToJacSolver jac(chain);
    std::mt19937 rng(31);
    const std::vector<Vector6d> poses = hard_poses_deg(m, rng);
    ck_assert_uint_gt(poses.size(), 3000);
    Data d;
    for (std::size_t n = 0; n < poses.size(); ++n) {
        const Vector6d q = kin::rad_from_deg(poses[n]);
        kin::forward_kinematics(m, d, q);
        kin::tool_jacobian(m, d);
        const double e = kdl_difference(m, fk, jac, q, d);
        ck_assert_msg(e < 1e-12, "pose %zu (%.9g %.9g %.9g %.9g %.9g %.9g deg): off KDL by %.3g", n,
                      poses[n](0), poses[n](1), poses[n](2), poses[n](3), poses[n](4), poses[n](5), e);
    }
}
END_TEST

/* The C interface (jaco2_kin_c.h) gives the same frames and tool pose as
 * KDL, over the same poses. */
START_TEST(c_interface_agrees_with_kdl)
{
    const Model m = kin::make_model();
    const KDL::Chain chain = kdl_chain(m);
    KDL::ChainFkSolverPos_recursive fk(chain);
    std::mt19937 rng(37);
    for (const Vector6d &q_deg : hard_poses_deg(m, rng)) {
        const Vector6d q = kin::rad_from_deg(q_deg);
        const Vector6d qdh = kin::dh_from_arm(m, q);
        KDL::JntArray jq(6);
        for (unsigned i = 0; i < 6; ++i) {
            jq(i) = qdh(static_cast<Eigen::Index>(i));
        }
        std::vector<KDL::Frame> frames(kin::kNumJoints);
        ck_assert_int_ge(fk.JntToCart(jq, frames), 0);
        for (int i = 1; i <= 6; ++i) {
            double p[3], R[3][3];
            ck_assert_int_eq(jaco2_kin_frame(q.data(), i, p, R), 0);
            const KDL::Frame &F = frames[static_cast<std::size_t>(i - 1)];
            for (int r = 0; r < 3; ++r) {
                ck_assert_double_eq_tol(p[r], F.p(r), 1e-12);
                for (int c = 0; c < 3; ++c) {
                    ck_assert_double_eq_tol(R[r][c], F.M(r, c), 1e-12);
                }
            }
        }
        double p_BT[3];
        ck_assert_int_eq(jaco2_kin_at_rest(q.data(), p_BT, nullptr, nullptr, nullptr), 0);
        for (int r = 0; r < 3; ++r) {
            ck_assert_double_eq_tol(p_BT[r], frames[5].p(r), 1e-12);
        }
    }
}
END_TEST

static Suite *kin_suite(void)
{
    Suite *s = suite_create("kin");
    TCase *tc = tcase_create("kin");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, model_has_seed_numbers);
    tcase_add_test(tc, dh_angles_of_seed_poses);
    tcase_add_test(tc, arm_dh_round_trip);
    tcase_add_test(tc, sin_cos_agrees_with_the_library);
    tcase_add_test(tc, limits_name_the_first_joint_outside);
    tcase_add_test(tc, fk_reset_pose_by_hand);
    tcase_add_test(tc, fk_dh_figure_pose_by_hand);
    tcase_add_test(tc, fk_torque_zero_pose_is_straight_up);
    tcase_add_test(tc, fk_joint1_rotates_about_base_z);
    tcase_add_test(tc, fk_reproduces_seed_link_lengths);
    tcase_add_test(tc, rotations_stay_orthonormal);
    tcase_add_test(tc, jacobian_matches_finite_differences);
    tcase_add_test(tc, jacobian_columns_follow_arm_directions);
    tcase_add_test(tc, misprinted_wrist_would_be_degenerate);
    tcase_add_test(tc, gravity_matches_potential_energy_differences);
    tcase_add_test(tc, gravity_free_at_torque_zero_pose);
    tcase_add_test(tc, gravity_free_at_reset_pose);
    tcase_add_test(tc, gravity_at_dh_figure_pose_by_hand);
    tcase_add_test(tc, torque_zero_pose_limits_perpendicular_torques);
    tcase_add_test(tc, accelerometers_read_gravity_up);
    tcase_add_test(tc, fk_and_jacobian_agree_with_kdl);
    tcase_add_test(tc, c_interface_agrees_with_kdl);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(kin_suite)
