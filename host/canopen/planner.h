/*
 * planner.h -- joint-space motion planning for the arm's nine axes.
 *
 * A move from start to goal on every axis is a trapezoidal velocity profile
 * per axis (constant acceleration, cruise, constant deceleration; a triangle
 * when the distance is short), all axes ending at the same time: the duration
 * is the slowest axis's minimum time, and every other axis cruises slower so
 * that it takes exactly as long. No axis ever exceeds its speed cap or its
 * acceleration limit; positions stay between start and goal, so a goal inside
 * the software position limits keeps the whole move inside.
 *
 * Units: 0.001 deg (mdeg) of the actuator's output (fingers: of the finger
 * motor), mdeg/s, mdeg/s^2, seconds -- issue 4's units. Pure functions; no
 * allocation.
 */
#ifndef JACO2_CANOPEN_PLANNER_H
#define JACO2_CANOPEN_PLANNER_H

#include <array>
#include <cstddef>
#include <cstdint>

namespace jaco2::motion {

constexpr size_t kAxes = 9;   /* joints 1-6, fingers 1-3 (node IDs 1-9) */

struct AxisLimits {
    double min_mdeg;
    double max_mdeg;
    double vmax_mdeg_s;    /* speed cap */
    double amax_mdeg_s2;   /* acceleration limit */
};

/* The seed's limits for node 1..9 (jaco2_arm.h, docs/arm.md): position
 * limits, speed caps (fingers: 1798 rpm of the finger motor, just below
 * 30 mm/s), and this project's acceleration limit: the cap reached in
 * kRampTime_s (docs/decisions.md). All zero outside 1..9. */
constexpr double kRampTime_s = 0.5;
AxisLimits seed_limits(uint8_t node_id);
/* "joint 3" or "finger 2" for node IDs 1..9. */
const char *axis_name(uint8_t node_id, char *buf, size_t cap);

struct AxisProfile {
    double start_mdeg = 0;
    double dist_mdeg = 0;    /* signed */
    double v_mdeg_s = 0;     /* cruise speed, >= 0 */
    double a_mdeg_s2 = 0;    /* acceleration, >= 0 */
    double t_acc_s = 0;      /* time of each ramp */
};

struct Trajectory {
    size_t axes = 0;
    double duration_s = 0;
    std::array<AxisProfile, kAxes> p{};
    double position(size_t axis, double t_s) const;
    double velocity(size_t axis, double t_s) const;
    double goal(size_t axis) const { return p[axis].start_mdeg + p[axis].dist_mdeg; }
};

enum class PlanError : uint8_t { ok, out_of_limits, bad_limits, not_finite, bad_argument };

struct PlanResult {
    PlanError error = PlanError::ok;
    size_t axis = 0;
    char text[200] = {};
    bool ok() const { return error == PlanError::ok; }
};

/* Plans a move of n axes (node IDs ids[i]) from start to goal within lim at
 * speed_fraction f (0 < f <= 1): the move at full speed slowed down in time by
 * 1/f -- speed caps times f, acceleration limits times f^2 -- so that it takes
 * 1/f times as long along the same path. Refuses a goal outside [min, max]
 * with a message naming the axis, the goal and the limits. */
PlanResult plan_move(const double *start_mdeg, const double *goal_mdeg, const AxisLimits *lim,
                     const uint8_t *ids, size_t n, double speed_fraction, Trajectory &out);

}  // namespace jaco2::motion

#endif
