/*
 * test_phys_xkin.cpp -- the simulator's arm physics (C, sim/physics) against
 * the host's kinematics (C++, host/kin): two implementations of the seed's
 * DH model (the simulator keeps its own, sim/physics/arm.h says why) must
 * give the same frames at any pose -- every DH frame 0..6, the tool frame,
 * every actuator frame A_i, the C interface's frames -- and the same
 * positions of the bodies, gravity torques, accelerometer readings at rest
 * and potential energy.
 */
#include <cmath>
#include <cstddef>
#include <random>

#include "arm.h"
#include "jaco2_kin.hpp"
#include "jaco2_kin_c.h"
#include "unit.h"

namespace kin = jaco2::kin;

START_TEST(same_frames_gravity_accelerometers_energy)
{
    const kin::Model mk = kin::make_model();
    kin::Data d;
    sp_arm_model_t m;
    sp_arm_model_default(&m);
    std::mt19937_64 rng(20261214u);
    std::uniform_real_distribution<double> u(-2.0 * M_PI, 2.0 * M_PI);
    double e_pos = 0, e_rot = 0, e_tau = 0, e_acc = 0, e_v = 0;
    for (int k = 0; k < 5000; k++) {
        kin::Vector6d q;
        double Q[6];
        for (int i = 0; i < 6; i++)
            Q[i] = q[i] = u(rng);
        kin::forward_kinematics(mk, d, q);
        kin::gravity_torques(mk, d);
        kin::accelerometers_at_rest(mk, d);
        sp_arm_state_t s;
        ck_assert_int_eq(sp_arm_eval(&m, Q, nullptr, nullptr, &s), SP_OK);
        for (std::size_t f = 0; f <= 6; f++)
            for (int r = 0; r < 3; r++) {
                e_pos = std::fmax(e_pos, std::fabs(d.X_Bi[f].translation()[r] - s.frame[f].p[r]));
                for (int c = 0; c < 3; c++)
                    e_rot = std::fmax(e_rot, std::fabs(d.X_Bi[f].linear()(r, c) - s.frame[f].r[r][c]));
            }
        for (std::size_t i = 0; i < 6; i++) {
            /* the host gives the holding torque dV/dQ, the simulator the
             * generalised force of gravity -dV/dQ */
            e_tau = std::fmax(e_tau, std::fabs(d.tau_g_Nm[static_cast<Eigen::Index>(i)] + s.gravity_Nm[i]));
            /* both in the firmware's actuator frame A_i (joint 1: z down) */
            for (int c = 0; c < 3; c++)
                e_acc = std::fmax(e_acc, std::fabs(d.accel_at_rest_m_s2[i][c] - s.accel_m_s2[i][c]));
        }
        e_v = std::fmax(e_v, std::fabs(kin::potential_energy_J(mk, d) - s.potential_J));
    }
    ck_assert_msg(e_pos < 1e-12, "frame positions differ by %g m", e_pos);
    ck_assert_msg(e_rot < 1e-12, "frame rotations differ by %g", e_rot);
    ck_assert_msg(e_tau < 1e-10, "gravity torques differ by %g N*m", e_tau);
    ck_assert_msg(e_acc < 1e-10, "accelerometers differ by %g m/s^2", e_acc);
    ck_assert_msg(e_v < 1e-10, "potential energies differ by %g J", e_v);
}
END_TEST

/* Largest element-wise difference of two 3-vectors / 3x3 matrices. */
static double diff3(const Eigen::Vector3d &a, const double b[3])
{
    double e = 0.0;
    for (int r = 0; r < 3; r++)
        e = std::fmax(e, std::fabs(a[r] - b[r]));
    return e;
}
static double diff33(const Eigen::Matrix3d &a, const double b[3][3])
{
    double e = 0.0;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            e = std::fmax(e, std::fabs(a(r, c) - b[r][c]));
    return e;
}

START_TEST(same_tool_actuator_and_body_frames)
{
    const kin::Model mk = kin::make_model();
    kin::Data d;
    sp_arm_model_t m;
    sp_arm_model_default(&m);
    std::mt19937_64 rng(20261217u);
    std::uniform_real_distribution<double> u(-2.0 * M_PI, 2.0 * M_PI);
    double e_tool = 0, e_act = 0, e_actpos = 0, e_c = 0, e_body = 0;
    for (int k = 0; k < 2000; k++) {
        kin::Vector6d q;
        double Q[6];
        for (int i = 0; i < 6; i++)
            Q[i] = q[i] = u(rng);
        kin::forward_kinematics(mk, d, q);
        sp_arm_state_t s;
        ck_assert_int_eq(sp_arm_eval(&m, Q, nullptr, nullptr, &s), SP_OK);
        /* the tool frame T is DH frame 6 */
        e_tool = std::fmax(e_tool, diff3(d.X_BT.translation(), s.frame[6].p));
        e_tool = std::fmax(e_tool, diff33(d.X_BT.linear(), s.frame[6].r));
        for (unsigned i = 0; i < 6; i++) {
            /* actuator frame A_i: its rotation, and its centre J_i on the
             * joint's axis, where module i (the host's mass m_i) sits */
            double r[3][3];
            sp_arm_actuator_rot(&m, &s, i, r);
            e_act = std::fmax(e_act, diff33(kin::actuator_rotation_B(mk, d, i), r));
            e_actpos = std::fmax(e_actpos, diff3(kin::mass_position_B(mk, d, i + 1), s.act_pos_m[i]));
        }
        /* the C interface (what C code such as tests/scenarios links) */
        for (int f = 0; f <= 6; f++) {
            double p[3], R[3][3];
            ck_assert_int_eq(jaco2_kin_frame(Q, f, p, R), 0);
            e_c = std::fmax(e_c, diff3(Eigen::Vector3d(p[0], p[1], p[2]), s.frame[f].p));
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    e_c = std::fmax(e_c, std::fabs(R[r][c] - s.frame[f].r[r][c]));
        }
        /* bodies: the host's masses m1..m6, mH are the simulator's bodies
         * 0..6 (m0, the base, moves with nothing) */
        for (std::size_t b = 0; b < SP_ARM_BODIES; b++)
            if (b != 2) /* module 3 sits at J3: above */
                e_body = std::fmax(e_body, diff3(kin::mass_position_B(mk, d, b + 1), s.com_m[b]));
    }
    ck_assert_msg(e_tool < 1e-12, "tool frames differ by %g", e_tool);
    ck_assert_msg(e_act < 1e-12, "actuator frames differ by %g", e_act);
    ck_assert_msg(e_c < 1e-12, "the C interface's frames differ by %g", e_c);
    ck_assert_msg(e_body < 1e-12, "body positions differ by %g m", e_body);
    ck_assert_msg(e_actpos < 1e-12, "actuator centres differ by %g m", e_actpos);
}
END_TEST

static Suite *phys_xkin_suite(void)
{
    Suite *s = suite_create("phys_xkin");
    TCase *c = tcase_create("host_vs_sim");
    tcase_set_timeout(c, 60);
    tcase_add_test(c, same_frames_gravity_accelerometers_energy);
    tcase_add_test(c, same_tool_actuator_and_body_frames);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(phys_xkin_suite)
