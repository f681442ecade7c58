/* test_master_planner.cpp -- joint-space planning (ends together, never over
 * a cap, never outside the limits, continuous targets, clear refusals) and the
 * Arm's moves on scripted nodes (reset position, torque zero, quick stop). */
#include "rig.h"
#include "unit.h"

#include "canopen/arm.h"
#include "canopen/planner.h"
#include "jaco2_arm.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

using namespace jaco2::motion;
using namespace jaco2::canopen;
using fake::Rig;

namespace {

constexpr double kDt = 0.01;   /* 100 Hz SYNC */
constexpr double kFrac = 0.95;

struct Move {
    std::array<double, kAxes> start{}, goal{};
    std::array<AxisLimits, kAxes> lim{};
    std::array<uint8_t, kAxes> ids{{1, 2, 3, 4, 5, 6, 7, 8, 9}};
};

uint32_t lcg(uint32_t &s)
{
    s = s * 1664525u + 1013904223u;
    return s >> 8;
}

/* A random move inside the limits (joints 1, 4-6 within +-400 deg). */
Move random_move(uint32_t seed)
{
    Move m;
    for (size_t i = 0; i < kAxes; i++) {
        m.lim[i] = seed_limits(m.ids[i]);
        double lo = std::fmax(m.lim[i].min_mdeg, -400000.0), hi = std::fmin(m.lim[i].max_mdeg, 400000.0);
        m.start[i] = lo + (hi - lo) * (lcg(seed) % 10000) / 10000.0;
        m.goal[i] = lo + (hi - lo) * (lcg(seed) % 10000) / 10000.0;
        if (lcg(seed) % 5 == 0) m.goal[i] = m.start[i];   /* some axes hold */
    }
    return m;
}

/* The CSP targets the master sends: sampled at each SYNC, rounded. */
std::vector<std::array<int32_t, kAxes>> sample(const Trajectory &t)
{
    std::vector<std::array<int32_t, kAxes>> s;
    const size_t n = static_cast<size_t>(std::ceil(t.duration_s / kDt)) + 1;
    for (size_t k = 0; k <= n; k++) {
        std::array<int32_t, kAxes> row{};
        for (size_t i = 0; i < t.axes; i++)
            row[i] = static_cast<int32_t>(std::lround(t.position(i, static_cast<double>(k) * kDt)));
        s.push_back(row);
    }
    return s;
}

}  // namespace

START_TEST(seed_caps_and_limits)
{
    /* the nodes' caps: 0x6080 (rpm) x 6000 mdeg/s, the value the firmware caps at */
    ck_assert_double_eq(seed_limits(1).vmax_mdeg_s, JACO2_BIG_SPEED_CAP_RPM * 6000.0);
    ck_assert_double_eq(seed_limits(3).vmax_mdeg_s, JACO2_BIG_SPEED_CAP_RPM * 6000.0);
    ck_assert_double_eq(seed_limits(4).vmax_mdeg_s, JACO2_SMALL_SPEED_CAP_RPM * 6000.0);
    ck_assert_double_eq(seed_limits(6).vmax_mdeg_s, JACO2_SMALL_SPEED_CAP_RPM * 6000.0);
    ck_assert_double_eq(seed_limits(7).vmax_mdeg_s, JACO2_FINGER_SPEED_CAP_RPM * 6000.0);
    ck_assert_double_eq(seed_limits(7).vmax_mdeg_s, JACO2_FINGER_SPEED_CAP_MDEG_S);
    ck_assert_double_eq(seed_limits(2).min_mdeg, JACO2_NODE2_POS_MIN_MDEG);
    ck_assert_double_eq(seed_limits(2).max_mdeg, JACO2_NODE2_POS_MAX_MDEG);
    ck_assert_double_eq(seed_limits(3).min_mdeg, JACO2_NODE3_POS_MIN_MDEG);
    ck_assert_double_eq(seed_limits(3).max_mdeg, JACO2_NODE3_POS_MAX_MDEG);
    ck_assert_double_eq(seed_limits(1).max_mdeg, JACO2_NODE1_POS_MAX_MDEG);
    ck_assert_double_eq(seed_limits(5).min_mdeg, JACO2_NODE5_POS_MIN_MDEG);
    ck_assert_double_eq(seed_limits(9).max_mdeg, JACO2_FINGER_TRAVEL_MDEG);
    ck_assert_double_eq(seed_limits(9).min_mdeg, 0.0);
    ck_assert_double_eq(seed_limits(0).vmax_mdeg_s, 0.0);   /* no such node */
    ck_assert_double_eq(seed_limits(10).vmax_mdeg_s, 0.0);
}
END_TEST

/* Check records every passing assertion; hot loops count violations in plain
 * code and assert once. */
START_TEST(moves_end_together)
{
    size_t bad = 0, checked = 0;
    char first[200] = {};
    for (uint32_t seed = 1; seed <= 200; seed++) {
        Move m = random_move(seed);
        Trajectory t;
        PlanResult r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes,
                                 kFrac, t);
        ck_assert_msg(r.ok(), "%s", r.text);
        for (size_t i = 0; i < kAxes; i++) {
            bool ok = std::fabs(t.position(i, t.duration_s) - m.goal[i]) < 1e-6 &&
                      std::fabs(t.position(i, 0) - m.start[i]) < 1e-9;
            const double d = std::fabs(m.goal[i] - m.start[i]);
            if (d >= 1.0) {
                checked++;
                /* still moving just before the end: nobody arrives early */
                ok = ok && std::fabs(m.goal[i] - t.position(i, t.duration_s - 0.02)) > 1e-6 &&
                     std::fabs(t.velocity(i, t.duration_s * 0.5)) > 0;
            }
            if (!ok && bad++ == 0) std::snprintf(first, sizeof first, "seed %u axis %zu", seed, i);
        }
    }
    ck_assert_msg(bad == 0, "%zu axes did not end together, first %s", bad, first);
    ck_assert_uint_gt(checked, 1000);
}
END_TEST

START_TEST(the_slowest_axis_sets_the_pace)
{
    Move m;
    for (size_t i = 0; i < kAxes; i++) m.lim[i] = seed_limits(m.ids[i]);
    m.start = {0, 100000, 100000, 0, 0, 0, 0, 0, 0};
    m.goal = {90000, 100000, 100000, 90000, 0, 0, 0, 0, 0};   /* joint 1 and joint 4, 90 deg */
    Trajectory t;
    ck_assert(plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, 1.0, t).ok());
    /* joint 1 at 36 deg/s, ramp 0.5 s: 90/36 + 0.5 = 3.0 s */
    ck_assert_double_eq_tol(t.duration_s, 3.0, 1e-9);
    ck_assert_double_eq_tol(t.p[0].v_mdeg_s, JACO2_BIG_SPEED_CAP_MDEG_S, 1e-6);
    ck_assert(t.p[3].v_mdeg_s < JACO2_SMALL_SPEED_CAP_MDEG_S * 0.8);   /* joint 4 slowed down */
    ck_assert_double_eq_tol(t.p[3].v_mdeg_s * (t.duration_s - t.p[3].t_acc_s), 90000.0, 1e-6);
}
END_TEST

START_TEST(never_over_a_cap_never_outside_limits)
{
    size_t outside = 0, over_speed = 0, over_acc = 0, over_v = 0, ends = 0, samples = 0;
    for (uint32_t seed = 1; seed <= 100; seed++) {
        Move m = random_move(seed * 7919u);
        Trajectory t;
        ck_assert(plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t).ok());
        auto s = sample(t);
        for (size_t k = 0; k < s.size(); k++) {
            for (size_t i = 0; i < kAxes; i++) {
                samples++;
                const double lo = std::fmin(m.start[i], m.goal[i]) - 0.5;
                const double hi = std::fmax(m.start[i], m.goal[i]) + 0.5;
                if (s[k][i] < lo || s[k][i] > hi || s[k][i] < m.lim[i].min_mdeg ||
                    s[k][i] > m.lim[i].max_mdeg)
                    outside++;
                if (k == 0) continue;
                const double step = std::fabs(static_cast<double>(s[k][i] - s[k - 1][i]));
                if (step > m.lim[i].vmax_mdeg_s * kFrac * kDt + 1.0) over_speed++;
                if (k < 2) continue;
                const double acc = std::fabs(static_cast<double>(s[k][i] - 2 * s[k - 1][i] + s[k - 2][i]));
                if (acc > m.lim[i].amax_mdeg_s2 * kDt * kDt + 2.0) over_acc++;
            }
        }
        /* fine analytic check of the velocity */
        for (double tt = 0; tt <= t.duration_s; tt += 0.001)
            for (size_t i = 0; i < kAxes; i++)
                if (std::fabs(t.velocity(i, tt)) > m.lim[i].vmax_mdeg_s * kFrac * (1 + 1e-9)) over_v++;
        /* continuous: first sample is the start, the last the goal */
        for (size_t i = 0; i < kAxes; i++)
            if (s.front()[i] != std::lround(m.start[i]) || s.back()[i] != std::lround(m.goal[i])) ends++;
    }
    ck_assert_uint_gt(samples, 10000);
    ck_assert_uint_eq(outside, 0);
    ck_assert_uint_eq(over_speed, 0);
    ck_assert_uint_eq(over_acc, 0);
    ck_assert_uint_eq(over_v, 0);
    ck_assert_uint_eq(ends, 0);
}
END_TEST

START_TEST(short_move_is_a_triangle)
{
    AxisLimits l = seed_limits(1);
    uint8_t id = 1;
    double s0 = 0, g = 1000;   /* 1 deg: no time to reach 36 deg/s */
    Trajectory t;
    ck_assert(plan_move(&s0, &g, &l, &id, 1, 1.0, t).ok());
    ck_assert_double_eq_tol(t.duration_s, 2.0 * std::sqrt(1000.0 / l.amax_mdeg_s2), 1e-9);
    ck_assert(t.p[0].v_mdeg_s < l.vmax_mdeg_s);
    ck_assert_double_eq_tol(t.position(0, t.duration_s / 2), 500.0, 1e-6);
}
END_TEST

START_TEST(goals_outside_the_limits_are_refused)
{
    Move m;
    for (size_t i = 0; i < kAxes; i++) m.lim[i] = seed_limits(m.ids[i]);
    m.start = {0, 180000, 180000, 0, 0, 0, 0, 0, 0};
    m.goal = m.start;
    Trajectory t;
    m.goal[1] = 40000;
    PlanResult r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t);
    ck_assert(r.error == PlanError::out_of_limits);
    ck_assert_uint_eq(r.axis, 1);
    ck_assert_str_eq(r.text, "refused: joint 2 target 40.000 deg is outside its software position "
                             "limits 50.000 ... 310.000 deg");
    m.goal[1] = 180000;
    m.goal[2] = 341001;
    r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t);
    ck_assert_str_eq(r.text, "refused: joint 3 target 341.001 deg is outside its software position "
                             "limits 19.000 ... 341.000 deg");
    m.goal[2] = 180000;
    m.goal[7] = 6900000;
    r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t);
    ck_assert_str_eq(r.text, "refused: finger 2 target 6900.000 deg is outside its software "
                             "position limits 0.000 ... 6800.000 deg");
    m.goal[7] = 0;
    m.goal[0] = 10000001;
    r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t);
    ck_assert(r.error == PlanError::out_of_limits);
    m.goal[0] = NAN;
    r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t);
    ck_assert(r.error == PlanError::not_finite);
    m.goal[0] = 0;
    r = plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, 1.5, t);
    ck_assert(r.error == PlanError::bad_argument);
    /* the limits themselves at the edge are fine */
    m.goal[1] = JACO2_NODE2_POS_MIN_MDEG;
    m.goal[2] = JACO2_NODE3_POS_MAX_MDEG;
    ck_assert(plan_move(m.start.data(), m.goal.data(), m.lim.data(), m.ids.data(), kAxes, kFrac, t).ok());
}
END_TEST

/* ---- the Arm on scripted nodes ---- */

START_TEST(arm_move_ends_together_on_the_bus)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    for (auto &n : r.nodes) n->targets.clear();
    Targets g = arm.commanded();
    g[0] = 45000;      /* joint 1: 45 deg */
    g[3] = -90000;     /* joint 4: -90 deg */
    g[5] = 30000;      /* joint 6 */
    g[6] = 3000000;    /* finger 1: 3000 deg of the finger motor */
    ck_assert_msg(arm.move_to(g, err, sizeof err), "%s", err);
    ck_assert_msg(arm.wait_done(10000000, err, sizeof err), "%s", err);
    r.m().pump(100000);
    /* at the node: the SYNC of its last change is the same for every moving axis */
    std::vector<size_t> last_change;
    for (size_t i : {0u, 3u, 5u, 6u}) {
        auto &tg = r.nodes[i]->targets;
        ck_assert_int_eq(tg.back(), static_cast<int32_t>(g[i]));
        size_t last = 0;
        const double cap = seed_limits(r.nodes[i]->id).vmax_mdeg_s * 0.95 * kDt + 1.0;
        size_t over = 0;
        for (size_t k = 1; k < tg.size(); k++) {
            if (tg[k] != tg[k - 1]) last = k;
            if (std::fabs(static_cast<double>(tg[k] - tg[k - 1])) > cap) over++;
        }
        ck_assert_uint_eq(over, 0);
        last_change.push_back(last);
    }
    for (size_t k = 1; k < last_change.size(); k++)
        ck_assert_uint_le(std::max(last_change[k], last_change[0]) -
                              std::min(last_change[k], last_change[0]), 1);
    /* joint 4 is the slowest: 90 deg at full speed 48 deg/s, ramps at 96 deg/s^2,
     * takes 90 / 48 + 48 / 96 = 2.375 s; at 0.95 (45.6 deg/s, ramps at
     * 96 x 0.95^2 = 86.64 deg/s^2) 1 / 0.95 times that, 2.5 s */
    ck_assert_double_eq_tol(arm.trajectory().duration_s, 90.0 / 45.6 + 45.6 / 86.64, 1e-6);
    ck_assert_double_eq_tol(arm.trajectory().duration_s, 2.5, 1e-6);
    /* axes that were not asked to move never moved */
    size_t moved = 0;
    for (int32_t tv : r.nodes[1]->targets) moved += tv != 100000;
    ck_assert_uint_eq(moved, 0);
}
END_TEST

START_TEST(arm_refuses_out_of_range_and_nothing_moves)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    r.drain_events();
    ck_assert(!arm.move_axis_deg(2, 320.0, err, sizeof err));
    ck_assert_str_eq(err, "refused: joint 2 target 320.000 deg is outside its software position "
                          "limits 50.000 ... 310.000 deg");
    ck_assert(!arm.moving());
    const std::string ev = r.drain_events();
    ck_assert(ev.find("refused: refused: joint 2 target 320.000 deg") != std::string::npos);
    for (auto &n : r.nodes) n->targets.clear();
    r.m().pump(200000);
    size_t moved = 0;
    for (auto &n : r.nodes)
        for (int32_t tv : n->targets) moved += tv != (n->id == 2 || n->id == 3 ? 100000 : 0);
    ck_assert_uint_eq(moved, 0);
    ck_assert(!arm.move_axis_deg(12, 1.0, err, sizeof err));
    ck_assert_str_eq(err, "refused: no node 12 on this arm");
}
END_TEST

START_TEST(arm_uses_the_narrower_node_limits)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    r.node(1).set(0x607D, 2, 90000);   /* node narrowed to +90 deg */
    r.node(4).set(0x6080, 0, 4);       /* and to 4 rpm = 24 deg/s */
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    ck_assert_double_eq(arm.limits(0).max_mdeg, 90000.0);
    ck_assert_double_eq(arm.limits(3).vmax_mdeg_s, 24000.0);
    ck_assert(!arm.move_axis_deg(1, 95.0, err, sizeof err));
    ck_assert_msg(arm.move_axis_deg(4, 48.0, err, sizeof err), "%s", err);
    /* 24 deg/s, ramps at 48 deg/s^2: 48 / 24 + 24 / 48 = 2.5 s at full speed */
    ck_assert_double_eq_tol(arm.trajectory().duration_s, (48.0 / 24.0 + 24.0 / 48.0) / 0.95, 1e-6);
}
END_TEST

/* The speed fraction slows the whole move down in time (issue 14: LCM's
 * speed_fraction was validated, then ignored): at 0.1 a move takes 10 times
 * as long as at 1.0, along the same path, under every cap. */
START_TEST(speed_fraction_scales_the_move)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m(), 1.0);
    Targets g = arm.commanded();
    g[0] = 130000;     /* joint 1: 130 deg */
    g[1] = 150000;     /* joint 2: 50 deg */
    ck_assert_msg(arm.move_to(g, 1.0, err, sizeof err), "%s", err);
    const Trajectory full = arm.trajectory();
    /* 130 deg at 36 deg/s with ramps of 72 deg/s^2: 130 / 36 + 0.5 */
    ck_assert_double_eq_tol(full.duration_s, 130.0 / 36.0 + 0.5, 1e-9);
    ck_assert_msg(arm.move_to(g, 0.1, err, sizeof err), "%s", err);
    const Trajectory slow = arm.trajectory();
    ck_assert_double_eq_tol(slow.duration_s, 10.0 * full.duration_s, 1e-6);
    for (size_t i : {0u, 1u}) {
        ck_assert_double_eq_tol(slow.p[i].v_mdeg_s, 0.1 * full.p[i].v_mdeg_s, 1e-6);
        ck_assert_double_eq_tol(slow.p[i].a_mdeg_s2, 0.01 * full.p[i].a_mdeg_s2, 1e-6);
        for (double t = 0; t <= full.duration_s; t += 0.05)   /* the same path */
            ck_assert_double_eq_tol(slow.position(i, 10.0 * t), full.position(i, t), 1e-3);
    }
    /* the Arm's own fraction is the ceiling: an Arm at 0.5 asked for 1.0 moves at 0.5 */
    Arm half(r.m(), 0.5);
    ck_assert_msg(half.move_to(g, 1.0, err, sizeof err), "%s", err);
    ck_assert_double_eq_tol(half.trajectory().duration_s, 2.0 * full.duration_s, 1e-6);
    ck_assert_msg(half.move_to(g, 0.1, err, sizeof err), "%s", err);
    ck_assert_double_eq_tol(half.trajectory().duration_s, 10.0 * full.duration_s, 1e-6);
    /* a fraction outside (0, 1] is refused and nothing starts */
    Arm idle(r.m(), 1.0);
    ck_assert(!idle.move_to(g, 0.0, err, sizeof err));
    ck_assert_str_eq(err, "bad move request (9 axes, speed fraction 0)");
    ck_assert(!idle.move_to(g, 1.5, err, sizeof err));
    ck_assert_str_eq(err, "bad move request (9 axes, speed fraction 1.5)");
    ck_assert(!idle.moving());
}
END_TEST

/* A move keeps the axes it does not move at their targets clamped into the
 * limits: a finger resting one encoder count below 0 never refuses a move of
 * a joint; a commanded axis past a limit still is refused, its range named. */
START_TEST(unmoved_axes_keep_their_targets_clamped)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    r.node(8).position_mdeg = -703;    /* finger 2, one count below 0 */
    r.node(3).position_mdeg = (JACO2_NODE3_POS_MAX_MDEG + 400);  /* joint 3, 0.4 deg above its 341 deg limit */
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    ck_assert_int_eq(r.m().node_at(7).target_mdeg, -703);
    const Targets c = arm.commanded();
    ck_assert_double_eq(c[7], 0.0);
    ck_assert_double_eq(c[2], JACO2_NODE3_POS_MAX_MDEG);
    ck_assert_double_eq(c[1], 100000.0);
    ck_assert_msg(arm.move_axis_deg(2, 120.0, err, sizeof err), "%s", err);
    const Trajectory &t = arm.trajectory();
    ck_assert_double_eq(t.goal(1), 120000.0);
    ck_assert_double_eq(t.goal(7), 0.0);          /* into its range, from -0.703 deg */
    ck_assert_double_eq(t.p[7].start_mdeg, -703.0);
    ck_assert_double_eq(t.goal(2), JACO2_NODE3_POS_MAX_MDEG);
    ck_assert_msg(arm.wait_done(10000000, err, sizeof err), "%s", err);
    /* a commanded axis past a limit is refused, naming its range */
    ck_assert(!arm.move_axis_deg(8, -1.0, err, sizeof err));
    ck_assert_str_eq(err, "refused: finger 2 target -1.000 deg is outside its software position "
                          "limits 0.000 ... 6800.000 deg");
    ck_assert(!arm.move_axis_deg(3, 342.0, err, sizeof err));
    ck_assert_str_eq(err, "refused: joint 3 target 342.000 deg is outside its software position "
                          "limits 19.000 ... 341.000 deg");
    /* the finger was brought into its range by the move */
    ck_assert_int_eq(r.m().node_at(7).target_mdeg, 0);
}
END_TEST

START_TEST(reset_position_and_fingers)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 10000;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    ck_assert_msg(arm.reset_position(err, sizeof err), "%s", err);
    ck_assert_msg(arm.wait_done(20000000, err, sizeof err), "%s", err);
    r.m().pump(50000);
    for (auto &n : r.nodes) ck_assert_int_eq(n->position_mdeg, n->id <= 6 ? 180000 : 10000);
    ck_assert(arm.fingers(true, err, sizeof err));
    ck_assert(arm.wait_done(5000000, err, sizeof err));
    r.m().pump(50000);
    ck_assert_int_eq(r.node(8).position_mdeg, JACO2_FINGER_TRAVEL_MDEG);
    ck_assert(arm.fingers(false, err, sizeof err));
    ck_assert(arm.wait_done(5000000, err, sizeof err));
    r.m().pump(50000);
    ck_assert_int_eq(r.node(9).position_mdeg, 0);
}
END_TEST

START_TEST(torque_zero_procedure)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 20000;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    for (auto &n : r.nodes) n->set(0x6077, 0, static_cast<uint32_t>(n->id * 3));
    TorqueZeroReport rep;
    ck_assert_msg(arm.zero_torque(rep), "%s", rep.text);
    const int32_t want[6] = {20000, 180000, 180000, 0, 0, 180000};
    for (uint8_t id = 1; id <= 6; id++) {
        ck_assert_int_eq(r.node(id).position_mdeg, want[id - 1]);
        ck_assert_uint_eq(r.node(id).get(0x2030, 0), 1);
        bool written = false;
        for (auto &w : r.node(id).writes) written = written || (w.index == 0x2030 && w.value == 1);
        ck_assert(written);
    }
    for (uint8_t id = 7; id <= 9; id++) ck_assert_uint_eq(r.node(id).get(0x2030, 0), 0);
    ck_assert_uint_eq(rep.joints, 6);
    ck_assert_int_eq(rep.offset_permille[4], 15);
    ck_assert_str_eq(rep.text, "torque zero at [q1, 180, 180, 0, 0, 180]: joint 1 offset 3/1000; "
                               "joint 2 offset 6/1000; joint 3 offset 9/1000; joint 4 offset "
                               "12/1000; joint 5 offset 15/1000; joint 6 offset 18/1000;");
}
END_TEST

START_TEST(torque_zero_reports_a_refusal)
{
    Rig r;
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 180000 : 0;
    char err[256] = {};
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    r.node(5).obj(0x2030, 0)->writable = false;
    TorqueZeroReport rep;
    ck_assert(!arm.zero_torque(rep));
    ck_assert(rep.zeroed[0] && !rep.zeroed[4]);
    ck_assert_uint_eq(rep.abort_code[4], 0x06010002);
    ck_assert(std::strstr(rep.text, "joint 5 refused (0x06010002 Attempt to write a read only object)"));
}
END_TEST

START_TEST(quick_stop_cancels_the_move)
{
    Rig r;
    char err[256] = {};
    for (auto &n : r.nodes) n->position_mdeg = n->id == 2 || n->id == 3 ? 100000 : 0;
    ck_assert_msg(r.m().bring_up(err, sizeof err), "%s", err);
    Arm arm(r.m());
    Targets g = arm.commanded();
    g[0] = 300000;   /* a long move: 300 deg */
    ck_assert(arm.move_to(g, err, sizeof err));
    r.m().pump(1000000);
    r.node(6).alive = false;
    ck_assert(!arm.wait_done(20000000, err, sizeof err));
    ck_assert_str_eq(err, "move stopped: node 6 lost (no heartbeat or PDO for 350 ms)");
    ck_assert(!arm.moving());
    const int32_t at = r.node(1).position_mdeg;
    ck_assert(at > 0 && at < 300000);
    r.m().pump(1000000);
    ck_assert_int_eq(r.node(1).position_mdeg, at);   /* nothing more moves */
    ck_assert(!arm.move_to(g, err, sizeof err));
    ck_assert_str_eq(err, "refused: the arm is not running (node 6 lost (no heartbeat or PDO for 350 ms))");
}
END_TEST

static Suite *master_planner_suite(void)
{
    Suite *s = suite_create("master_planner");
    TCase *tc = tcase_create("planner");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, seed_caps_and_limits);
    tcase_add_test(tc, moves_end_together);
    tcase_add_test(tc, the_slowest_axis_sets_the_pace);
    tcase_add_test(tc, never_over_a_cap_never_outside_limits);
    tcase_add_test(tc, short_move_is_a_triangle);
    tcase_add_test(tc, goals_outside_the_limits_are_refused);
    tcase_add_test(tc, arm_move_ends_together_on_the_bus);
    tcase_add_test(tc, arm_refuses_out_of_range_and_nothing_moves);
    tcase_add_test(tc, arm_uses_the_narrower_node_limits);
    tcase_add_test(tc, speed_fraction_scales_the_move);
    tcase_add_test(tc, unmoved_axes_keep_their_targets_clamped);
    tcase_add_test(tc, reset_position_and_fingers);
    tcase_add_test(tc, torque_zero_procedure);
    tcase_add_test(tc, torque_zero_reports_a_refusal);
    tcase_add_test(tc, quick_stop_cancels_the_move);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_planner_suite)
