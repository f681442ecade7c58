/*
 * bench_fk.cpp -- forward kinematics of host/kin against orocos KDL built
 * from the same DH chain, in the same run, same poses, same optimisation
 * (-O2, no sanitizers: timing an instrumented build says nothing). Prints
 * nanoseconds per call and the ratio KDL/ours of each run, the median of
 * the runs and their range; first the largest disagreement between the two
 * over every frame and the Jacobian, so a fast wrong answer cannot pass
 * unseen. Never fails on speed.
 *
 * Fairness: both sides get the same 1024 poses in the same order, each
 * timed loop consumes a result of every call into a checksum that is
 * printed, and the functions timed live in other translation units (no
 * link-time optimisation), so no call can be dropped. A run alternates the
 * five loops pass by pass (run_once()), so a ratio compares timings taken
 * within milliseconds of each other on this shared machine, and the time is
 * the thread's CPU time, not the wall clock's.
 */
#include "jaco2_kin.hpp"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <time.h>

namespace kin = jaco2::kin;

namespace {

constexpr std::size_t kPoses = 1024;

/* What one run measures, ns per call. */
enum Loop { kOursFk, kKdlFkTool, kKdlFkAll, kOursFkJ, kKdlFkJ, kLoops };

struct Peer {
    KDL::Chain chain;
    KDL::ChainFkSolverPos_recursive fk;
    KDL::ChainJntToJacSolver jac;
    explicit Peer(const KDL::Chain &c) : chain(c), fk(chain), jac(chain) {}
};

KDL::Chain kdl_chain(const kin::Model &model)
{
    KDL::Chain chain;
    for (const kin::DhRow &r : model.dh) {
        chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                      KDL::Frame::DH(r.a_m(), r.alpha_rad(), r.d_m(), 0.0)));
    }
    return chain;
}

/* This thread's CPU time: a pass that the scheduler interrupts (five
 * sessions share two cores) is not charged the time it waited. */
double now_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

/* ns per call of body(pose) over one pass over the poses. */
template <typename Body> double time_pass(Body body)
{
    const double t0 = now_ns();
    for (std::size_t i = 0; i < kPoses; ++i) {
        body(i);
    }
    return (now_ns() - t0) / static_cast<double>(kPoses);
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

/* Largest |ours - KDL| over every pose: positions and rotations of frames
 * 1..6, and the tool Jacobian (KDL differentiates by DH angles, ours by the
 * arm's: a column flips with the angle map's sign). */
void agreement(const kin::Model &model, Peer &peer, const std::vector<kin::Vector6d> &q_arm,
               const std::vector<KDL::JntArray> &q_kdl)
{
    double dp = 0.0, dr = 0.0, dj = 0.0;
    kin::Data data;
    std::vector<KDL::Frame> frames(kin::kNumJoints);
    KDL::Jacobian J(6);
    for (std::size_t i = 0; i < q_arm.size(); ++i) {
        kin::forward_kinematics(model, data, q_arm[i]);
        kin::tool_jacobian(model, data);
        peer.fk.JntToCart(q_kdl[i], frames);
        peer.jac.JntToJac(q_kdl[i], J);
        for (std::size_t f = 0; f < kin::kNumJoints; ++f) {
            const Eigen::Isometry3d &X = data.X_Bi[f + 1];
            for (int r = 0; r < 3; ++r) {
                dp = std::max(dp, std::fabs(frames[f].p(r) - X.translation()(r)));
                for (int c = 0; c < 3; ++c) {
                    dr = std::max(dr, std::fabs(frames[f].M(r, c) - X.linear()(r, c)));
                }
            }
        }
        for (unsigned r = 0; r < 6; ++r) {
            for (unsigned c = 0; c < 6; ++c) {
                const double s = model.angle_map[c].sign;
                dj = std::max(dj, std::fabs(s * J(r, c) - data.J_BT(static_cast<Eigen::Index>(r),
                                                                    static_cast<Eigen::Index>(c))));
            }
        }
    }
    std::printf("agreement with KDL, %zu poses, frames 1-6: position %.2g m, rotation %.2g, "
                "Jacobian %.2g\n",
                q_arm.size(), dp, dr, dj);
}

/* One run: `passes` times the five loops one after the other, one pass
 * over the poses each (0.1 to 2 ms), so that the two sides of a ratio are
 * timed under the same load of this shared machine; each loop's figure is
 * the median of its passes (a pass that the scheduler interrupted does not
 * count more than any other). ns per call. */
std::array<double, kLoops> run_once(const kin::Model &model, Peer &peer, int passes,
                                    const std::vector<kin::Vector6d> &q_arm,
                                    const std::vector<KDL::JntArray> &q_kdl, double &sink)
{
    std::array<std::vector<double>, kLoops> t;
    kin::Data data;
    KDL::Frame f;
    std::vector<KDL::Frame> frames(kin::kNumJoints);
    KDL::Jacobian J(6);
    for (int n = 0; n < passes; ++n) {
        t[kOursFk].push_back(time_pass([&](std::size_t i) {
            kin::forward_kinematics(model, data, q_arm[i]);
            sink += data.X_BT.translation()(0) + data.X_Bi[3].translation()(2);
        }));
        t[kKdlFkTool].push_back(time_pass([&](std::size_t i) {
            peer.fk.JntToCart(q_kdl[i], f);
            sink += f.p(0);
        }));
        t[kKdlFkAll].push_back(time_pass([&](std::size_t i) {
            peer.fk.JntToCart(q_kdl[i], frames);
            sink += frames[5].p(0) + frames[2].p(2);
        }));
        t[kOursFkJ].push_back(time_pass([&](std::size_t i) {
            kin::forward_kinematics(model, data, q_arm[i]);
            kin::tool_jacobian(model, data);
            sink += data.J_BT(0, 0) + data.X_BT.translation()(0);
        }));
        t[kKdlFkJ].push_back(time_pass([&](std::size_t i) {
            peer.fk.JntToCart(q_kdl[i], f);
            peer.jac.JntToJac(q_kdl[i], J);
            sink += J(0, 0) + f.p(0);
        }));
    }
    std::array<double, kLoops> m{};
    for (std::size_t k = 0; k < kLoops; ++k) {
        m[k] = median(t[k]);
    }
    return m;
}

/* Prints the median, smallest and largest of the runs' ratios v (sorted in
 * place); returns the median. */
double print_ratio(const char *what, double ours_ns, double kdl_ns, std::vector<double> &v)
{
    std::sort(v.begin(), v.end());
    std::printf("%-34s ours %6.1f ns   KDL %7.1f ns   KDL/ours %5.2f (runs %.2f .. %.2f)\n", what,
                ours_ns, kdl_ns, v[v.size() / 2], v.front(), v.back());
    return v[v.size() / 2];
}

} // namespace

int main(int argc, char **argv)
{
    const int passes = argc > 1 ? std::atoi(argv[1]) : 100;
    const int runs = argc > 2 ? std::atoi(argv[2]) : 9;
    if (passes <= 0 || runs <= 0) {
        std::fprintf(stderr, "usage: bench_fk [PASSES > 0 [RUNS > 0]]\n");
        return 1;
    }
    const kin::Model model = kin::make_model();
    Peer peer(kdl_chain(model));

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
    agreement(model, peer, q_arm, q_kdl);

    std::array<std::vector<double>, kLoops> ns;
    std::vector<double> r_tool, r_all, r_j;
    double sink = 0.0;
    for (int rep = 0; rep < runs; ++rep) {
        const std::array<double, kLoops> t = run_once(model, peer, passes, q_arm, q_kdl, sink);
        for (std::size_t k = 0; k < kLoops; ++k) {
            ns[k].push_back(t[k]);
        }
        r_tool.push_back(t[kKdlFkTool] / t[kOursFk]);
        r_all.push_back(t[kKdlFkAll] / t[kOursFk]);
        r_j.push_back(t[kKdlFkJ] / t[kOursFkJ]);
    }
    std::printf("poses %zu, %d runs of %d passes over them; ns/call: median of the runs; KDL/ours: "
                "median of the runs' ratios (checksum %.3f)\n",
                kPoses, runs, passes, sink);
    const double fk_ns = median(ns[kOursFk]), fkj_ns = median(ns[kOursFkJ]);
    const double tool = print_ratio("fk, all frames / KDL tool frame", fk_ns, median(ns[kKdlFkTool]), r_tool);
    const double all = print_ratio("fk, all frames / KDL all frames", fk_ns, median(ns[kKdlFkAll]), r_all);
    const double fkj = print_ratio("fk + tool Jacobian", fkj_ns, median(ns[kKdlFkJ]), r_j);
    /* For bench_fk.sh's rows: the FK ratio is the smaller of the two. */
    std::printf("figures: fk_x %.2f fk_ns %.1f kdl_fk_ns %.1f fkj_x %.2f fkj_ns %.1f kdl_fkj_ns %.1f\n",
                std::min(tool, all), fk_ns, tool <= all ? median(ns[kKdlFkTool]) : median(ns[kKdlFkAll]),
                fkj, fkj_ns, median(ns[kKdlFkJ]));
    return 0;
}
