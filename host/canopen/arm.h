/*
 * arm.h -- motion of the whole arm on top of the Master: planned joint-space
 * moves sampled at the SYNC rate into CSP targets, the reset position, finger
 * open/close, and the seed's torque-sensor zeroing procedure.
 *
 * The Arm is the Master's CycleHook: at every SYNC it samples the active
 * trajectory and sets each drive's target. A quick stop (Master::halted())
 * cancels the trajectory at once. Positions in 0.001 deg (issue 4 units);
 * the helpers taking degrees say so in their names.
 */
#ifndef JACO2_CANOPEN_ARM_H
#define JACO2_CANOPEN_ARM_H

#include "master.h"
#include "planner.h"

#include <array>
#include <cstddef>
#include <cstdint>

namespace jaco2::motion {

using Targets = std::array<double, kAxes>;   /* mdeg, index = node index in the Master */

struct TorqueZeroReport {
    bool ok = false;
    size_t joints = 0;
    std::array<uint8_t, 6> node{};
    std::array<bool, 6> zeroed{};
    std::array<int16_t, 6> offset_permille{};   /* torque reading taken as zero (of 0x6076) */
    std::array<uint32_t, 6> abort_code{};
    char text[600] = {};
};

class Arm final : public canopen::CycleHook {
public:
    /* speed_fraction: the cruise speed of every move, as a fraction of each
     * cap (planner.h); a move may ask for less, never for more. */
    explicit Arm(canopen::Master &m, double speed_fraction = 0.95);
    double speed_fraction() const { return frac_; }

    /* Limits of node index i: the node's own (0x607D, 0x6080) when read at
     * bring-up, never wider than the seed's. */
    AxisLimits limits(size_t i) const;

    /* Starts a move of every axis to goal (mdeg) at the Arm's speed fraction,
     * or at speed_fraction (0, 1] of each cap when that is slower (the Arm's
     * fraction is the ceiling). False, with the reason in err and a "refused"
     * event, when the arm is not running, a goal is outside the limits or the
     * fraction outside (0, 1]; nothing moves then. */
    bool move_to(const Targets &goal_mdeg, char *err, size_t cap);
    bool move_to(const Targets &goal_mdeg, double speed_fraction, char *err, size_t cap);
    /* Moves one axis (node ID), the others hold. */
    bool move_axis_deg(uint8_t node_id, double goal_deg, char *err, size_t cap);
    /* Joints 1-6 to 180 deg (the seed's reset position); fingers hold. */
    bool reset_position(char *err, size_t cap);
    bool reset_position(double speed_fraction, char *err, size_t cap);
    /* Fingers fully open (0) or closed (the limit). */
    bool fingers(bool close, char *err, size_t cap);
    /* Pumps the master until the move ends (true) or the arm halts or the
     * timeout passes (false, reason in err). */
    bool wait_done(int64_t timeout_us, char *err, size_t cap);
    bool moving() const { return active_; }
    const Trajectory &trajectory() const { return traj_; }
    /* The commanded position of every axis (mdeg), clamped into its limits:
     * what a move keeps for the axes it does not move (a finger resting an
     * encoder count below 0 is kept at 0, never a reason to refuse the
     * move). */
    Targets commanded() const;

    /* The seed's procedure: move to [q1, 180, 180, 0, 0, 180] deg, wait until
     * every joint is still, write 1 to 0x2030 on each joint, report. */
    bool zero_torque(TorqueZeroReport &rep, int64_t timeout_us = 60000000);

    void on_cycle(canopen::Master &m, int64_t now_us) override;

private:
    canopen::Master &m_;
    double frac_;
    Trajectory traj_{};
    bool active_ = false;
    bool pending_start_ = false;
    int64_t t0_us_ = 0;
};

}  // namespace jaco2::motion

#endif
