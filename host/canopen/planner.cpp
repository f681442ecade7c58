/* planner.cpp -- synchronized trapezoidal joint-space moves. */
#include "planner.h"

#include <cmath>
#include <cstdio>

#include "jaco2_arm.h"

namespace jaco2::motion {

AxisLimits seed_limits(uint8_t id)
{
    static const int32_t kMin[] = JACO2_POS_MIN_MDEG_BY_NODE;
    static const int32_t kMax[] = JACO2_POS_MAX_MDEG_BY_NODE;
    AxisLimits l{};
    if (id < 1 || id > kAxes) return l;
    const int32_t vmax = id >= 7 ? JACO2_FINGER_SPEED_CAP_MDEG_S
                         : id >= 4 ? JACO2_SMALL_SPEED_CAP_MDEG_S : JACO2_BIG_SPEED_CAP_MDEG_S;
    l = {static_cast<double>(kMin[id - 1]), static_cast<double>(kMax[id - 1]),
         static_cast<double>(vmax), 0};
    l.amax_mdeg_s2 = l.vmax_mdeg_s / kRampTime_s;
    return l;
}

const char *axis_name(uint8_t id, char *buf, size_t cap)
{
    if (id >= 7 && id <= 9)
        std::snprintf(buf, cap, "finger %u", id - 6u);
    else
        std::snprintf(buf, cap, "joint %u", id);
    return buf;
}

double Trajectory::position(size_t i, double t) const
{
    const AxisProfile &a = p[i];
    const double T = duration_s;
    const double d = std::fabs(a.dist_mdeg);
    const double sgn = a.dist_mdeg < 0 ? -1.0 : 1.0;
    double s = 0;
    if (d == 0 || t <= 0) s = 0;
    else if (t >= T) s = d;
    else if (t < a.t_acc_s) s = 0.5 * a.a_mdeg_s2 * t * t;
    else if (t <= T - a.t_acc_s) s = 0.5 * a.a_mdeg_s2 * a.t_acc_s * a.t_acc_s + a.v_mdeg_s * (t - a.t_acc_s);
    else s = d - 0.5 * a.a_mdeg_s2 * (T - t) * (T - t);
    if (s > d) s = d;
    if (s < 0) s = 0;
    return a.start_mdeg + sgn * s;
}

double Trajectory::velocity(size_t i, double t) const
{
    const AxisProfile &a = p[i];
    const double T = duration_s;
    const double sgn = a.dist_mdeg < 0 ? -1.0 : 1.0;
    double v = 0;
    if (a.dist_mdeg == 0 || t <= 0 || t >= T) v = 0;
    else if (t < a.t_acc_s) v = a.a_mdeg_s2 * t;
    else if (t <= T - a.t_acc_s) v = a.v_mdeg_s;
    else v = a.a_mdeg_s2 * (T - t);
    return sgn * v;
}

namespace {
/* Minimum time to cover d with speed cap v and acceleration a. */
double min_time(double d, double v, double a)
{
    if (d <= 0) return 0;
    if (d >= v * v / a) return d / v + v / a;
    return 2.0 * std::sqrt(d / a);
}
}  // namespace

PlanResult plan_move(const double *start, const double *goal, const AxisLimits *lim,
                     const uint8_t *ids, size_t n, double frac, Trajectory &out)
{
    PlanResult r;
    char name[16];
    if (n == 0 || n > kAxes || !(frac > 0.0 && frac <= 1.0)) {
        r.error = PlanError::bad_argument;
        std::snprintf(r.text, sizeof r.text, "bad move request (%zu axes, speed fraction %g)", n,
                      frac);
        return r;
    }
    for (size_t i = 0; i < n; i++) {
        axis_name(ids[i], name, sizeof name);
        const AxisLimits &l = lim[i];
        if (!std::isfinite(start[i]) || !std::isfinite(goal[i])) {
            r.error = PlanError::not_finite;
            r.axis = i;
            std::snprintf(r.text, sizeof r.text, "%s: target is not a number", name);
            return r;
        }
        if (!(l.vmax_mdeg_s > 0) || !(l.amax_mdeg_s2 > 0) || l.min_mdeg > l.max_mdeg) {
            r.error = PlanError::bad_limits;
            r.axis = i;
            std::snprintf(r.text, sizeof r.text, "%s: unusable limits (speed %.3f deg/s, "
                                                 "acceleration %.3f deg/s^2, %.3f...%.3f deg)",
                          name, l.vmax_mdeg_s / 1000, l.amax_mdeg_s2 / 1000, l.min_mdeg / 1000,
                          l.max_mdeg / 1000);
            return r;
        }
        if (goal[i] < l.min_mdeg || goal[i] > l.max_mdeg) {
            r.error = PlanError::out_of_limits;
            r.axis = i;
            std::snprintf(r.text, sizeof r.text,
                          "refused: %s target %.3f deg is outside its software position limits "
                          "%.3f ... %.3f deg",
                          name, goal[i] / 1000, l.min_mdeg / 1000, l.max_mdeg / 1000);
            return r;
        }
    }
    /* slowed down in time by 1/frac: speed x frac, acceleration x frac^2 */
    const double afrac = frac * frac;
    double T = 0;
    for (size_t i = 0; i < n; i++) {
        const double t = min_time(std::fabs(goal[i] - start[i]), lim[i].vmax_mdeg_s * frac,
                                  lim[i].amax_mdeg_s2 * afrac);
        if (t > T) T = t;
    }
    out = Trajectory{};
    out.axes = n;
    out.duration_s = T;
    for (size_t i = 0; i < n; i++) {
        AxisProfile &p = out.p[i];
        p.start_mdeg = start[i];
        p.dist_mdeg = goal[i] - start[i];
        const double d = std::fabs(p.dist_mdeg);
        const double a = lim[i].amax_mdeg_s2 * afrac;
        if (d == 0 || T == 0) continue;
        /* cruise speed v so that the trapezoid with acceleration a takes T:
         * d = v (T - v/a)  ->  v = (aT - sqrt(a^2 T^2 - 4 a d)) / 2 */
        double disc = a * a * T * T - 4.0 * a * d;
        if (disc < 0) disc = 0;
        double v = (a * T - std::sqrt(disc)) / 2.0;
        const double vcap = lim[i].vmax_mdeg_s * frac;
        if (v > vcap) v = vcap;   /* rounding only: T >= this axis's minimum time */
        p.v_mdeg_s = v;
        p.t_acc_s = v / a;
        /* make the area exact: a' such that v (T - v/a') = d */
        const double cruise = d / v;            /* = T - t_acc */
        p.t_acc_s = T - cruise;
        if (p.t_acc_s <= 0) p.t_acc_s = 1e-9;
        if (p.t_acc_s > T / 2) p.t_acc_s = T / 2;
        p.a_mdeg_s2 = v / p.t_acc_s;
    }
    return r;
}

}  // namespace jaco2::motion
