/*
 * jaco2_kin_c.cpp -- the C interface of jaco2_kin_c.h over host/kin.
 */
#include "jaco2_kin_c.h"

#include "jaco2_kin.hpp"

#include <cmath>

namespace kin = jaco2::kin;

namespace {

bool load(const double q_arm_rad[6], kin::Vector6d &q)
{
    if (q_arm_rad == nullptr) {
        return false;
    }
    for (Eigen::Index i = 0; i < 6; ++i) {
        if (!std::isfinite(q_arm_rad[i])) {
            return false;
        }
        q(i) = q_arm_rad[i];
    }
    return true;
}

const kin::Model &model()
{
    static const kin::Model m = kin::make_model();
    return m;
}

} // namespace

extern "C" int jaco2_kin_at_rest(const double q_arm_rad[6], double p_BT_m[3],
                                 double quat_BT_xyzw[4], double tau_g_Nm[6],
                                 double accel_m_s2[6][3])
{
    kin::Vector6d q;
    if (!load(q_arm_rad, q)) {
        return -1;
    }
    kin::Data d;
    kin::forward_kinematics(model(), d, q);
    if (p_BT_m != nullptr) {
        for (Eigen::Index k = 0; k < 3; ++k) {
            p_BT_m[k] = d.X_BT.translation()(k);
        }
    }
    if (quat_BT_xyzw != nullptr) {
        Eigen::Quaterniond r(d.X_BT.linear());
        r.normalize();
        if (r.w() < 0.0) {
            r.coeffs() = -r.coeffs();
        }
        quat_BT_xyzw[0] = r.x();
        quat_BT_xyzw[1] = r.y();
        quat_BT_xyzw[2] = r.z();
        quat_BT_xyzw[3] = r.w();
    }
    if (tau_g_Nm != nullptr) {
        kin::gravity_torques(model(), d);
        for (Eigen::Index j = 0; j < 6; ++j) {
            tau_g_Nm[j] = d.tau_g_Nm(j);
        }
    }
    if (accel_m_s2 != nullptr) {
        kin::accelerometers_at_rest(model(), d);
        for (std::size_t j = 0; j < 6; ++j) {
            for (Eigen::Index k = 0; k < 3; ++k) {
                accel_m_s2[j][k] = d.accel_at_rest_m_s2[j](k);
            }
        }
    }
    return 0;
}

extern "C" int jaco2_kin_frame(const double q_arm_rad[6], int i, double p_BF_m[3],
                               double R_BF[3][3])
{
    kin::Vector6d q;
    if (!load(q_arm_rad, q) || i < 0 || i > 6) {
        return -1;
    }
    kin::Data d;
    kin::forward_kinematics(model(), d, q);
    const Eigen::Isometry3d &X = d.X_Bi[static_cast<std::size_t>(i)];
    for (Eigen::Index r = 0; r < 3; ++r) {
        if (p_BF_m != nullptr) {
            p_BF_m[r] = X.translation()(r);
        }
        if (R_BF != nullptr) {
            for (Eigen::Index c = 0; c < 3; ++c) {
                R_BF[r][c] = X.linear()(r, c);
            }
        }
    }
    return 0;
}
