/*
 * test_phys_xkin.cpp -- the simulator's arm physics (C, sim/physics) against
 * the host's kinematics (C++, host/kin): two independent implementations
 * of the seed's DH model must give the same frames, gravity torques,
 * accelerometer readings at rest and potential energy at any pose.
 */
#include <cmath>
#include <cstddef>
#include <random>

#include "arm.h"
#include "jaco2_kin.hpp"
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

static Suite *phys_xkin_suite(void)
{
    Suite *s = suite_create("phys_xkin");
    TCase *c = tcase_create("host_vs_sim");
    tcase_set_timeout(c, 60);
    tcase_add_test(c, same_frames_gravity_accelerometers_energy);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(phys_xkin_suite)
