/*
 * bench_fk.cpp -- forward kinematics of host/kin against orocos KDL built
 * from the same DH chain, in the same run, same poses, same optimisation
 * (-O2, no sanitizers: timing an instrumented build says nothing). Prints
 * nanoseconds per call and the ratio; also the largest disagreement between
 * the two, so a fast wrong answer cannot pass unseen. Never fails on speed.
 */
#include "jaco2_kin.hpp"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace kin = jaco2::kin;

namespace {

constexpr std::size_t kPoses = 1024;

double now_ns()
{
    return static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::steady_clock::now().time_since_epoch())
                                   .count());
}

} // namespace

int main(int argc, char **argv)
{
    const long iters = argc > 1 ? std::atol(argv[1]) : 200000;
    if (iters <= 0) {
        std::fprintf(stderr, "usage: bench_fk [ITERATIONS > 0]\n");
        return 1;
    }
    const kin::Model model = kin::make_model();
    KDL::Chain chain;
    for (const kin::DhRow &r : model.dh) {
        chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                      KDL::Frame::DH(r.a_m(), r.alpha_rad(), r.d_m(), 0.0)));
    }
    KDL::ChainFkSolverPos_recursive kdl_fk(chain);
    KDL::ChainJntToJacSolver kdl_jac(chain);

    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-kin::kPi, kin::kPi);
    std::vector<kin::Vector6d> q_arm(kPoses);
    std::vector<KDL::JntArray> q_kdl(kPoses, KDL::JntArray(6));
    for (std::size_t i = 0; i < kPoses; ++i) {
        for (Eigen::Index j = 0; j < 6; ++j) {
            q_arm[i](j) = u(rng);
        }
        const kin::Vector6d qdh = kin::dh_from_arm(model, q_arm[i]);
        for (unsigned j = 0; j < 6; ++j) {
            q_kdl[i](j) = qdh(static_cast<Eigen::Index>(j));
        }
    }

    /* Agreement first. */
    double max_dp = 0.0, max_dr = 0.0, max_dj = 0.0;
    kin::Data data;
    KDL::Frame f;
    KDL::Jacobian J(6);
    for (std::size_t i = 0; i < kPoses; ++i) {
        kin::forward_kinematics(model, data, q_arm[i]);
        kin::tool_jacobian(model, data);
        kdl_fk.JntToCart(q_kdl[i], f);
        kdl_jac.JntToJac(q_kdl[i], J);
        for (int r = 0; r < 3; ++r) {
            max_dp = std::max(max_dp, std::fabs(f.p(r) - data.X_BT.translation()(r)));
            for (int c = 0; c < 3; ++c) {
                max_dr = std::max(max_dr, std::fabs(f.M(r, c) - data.X_BT.linear()(r, c)));
            }
        }
        /* KDL differentiates by DH angles; ours by the arm's (column 1 flips). */
        for (unsigned r = 0; r < 6; ++r) {
            for (unsigned c = 0; c < 6; ++c) {
                const double s = model.angle_map[c].sign;
                max_dj = std::max(max_dj, std::fabs(s * J(r, c) - data.J_BT(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c))));
            }
        }
    }

    double best_ours = 1e300, best_kdl = 1e300, best_ours_j = 1e300, best_kdl_j = 1e300;
    double sink = 0.0;
    for (int rep = 0; rep < 5; ++rep) {
        double t0 = now_ns();
        for (long n = 0; n < iters; ++n) {
            kin::forward_kinematics(model, data, q_arm[static_cast<std::size_t>(n) % kPoses]);
            sink += data.X_BT.translation()(0);
        }
        double t1 = now_ns();
        best_ours = std::min(best_ours, (t1 - t0) / static_cast<double>(iters));

        t0 = now_ns();
        for (long n = 0; n < iters; ++n) {
            kdl_fk.JntToCart(q_kdl[static_cast<std::size_t>(n) % kPoses], f);
            sink += f.p(0);
        }
        t1 = now_ns();
        best_kdl = std::min(best_kdl, (t1 - t0) / static_cast<double>(iters));

        t0 = now_ns();
        for (long n = 0; n < iters; ++n) {
            kin::forward_kinematics(model, data, q_arm[static_cast<std::size_t>(n) % kPoses]);
            kin::tool_jacobian(model, data);
            sink += data.J_BT(0, 0);
        }
        t1 = now_ns();
        best_ours_j = std::min(best_ours_j, (t1 - t0) / static_cast<double>(iters));

        t0 = now_ns();
        for (long n = 0; n < iters; ++n) {
            const KDL::JntArray &q = q_kdl[static_cast<std::size_t>(n) % kPoses];
            kdl_fk.JntToCart(q, f);
            kdl_jac.JntToJac(q, J);
            sink += J(0, 0) + f.p(0);
        }
        t1 = now_ns();
        best_kdl_j = std::min(best_kdl_j, (t1 - t0) / static_cast<double>(iters));
    }

    std::printf("poses %zu, iterations %ld, best of 5 runs (checksum %.3f)\n", kPoses, iters, sink);
    std::printf("agreement with KDL: position %.2g m, rotation %.2g, Jacobian %.2g\n", max_dp, max_dr,
                max_dj);
    std::printf("fk (all 7 frames + tool)   ours %7.1f ns/call   KDL %7.1f ns/call   KDL/ours %.2f\n",
                best_ours, best_kdl, best_kdl / best_ours);
    std::printf("fk + tool Jacobian         ours %7.1f ns/call   KDL %7.1f ns/call   KDL/ours %.2f\n",
                best_ours_j, best_kdl_j, best_kdl_j / best_ours_j);
    return 0;
}
