/* arm.cpp -- planned moves, reset position, fingers, torque-sensor zeroing. */
#include "arm.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "jaco2_arm.h"

namespace jaco2::motion {

using canopen::DriveState;
using canopen::EventType;
using canopen::Master;
using canopen::NodeState;

Arm::Arm(Master &m, double speed_fraction) : m_(m), frac_(speed_fraction)
{
    m_.set_cycle_hook(this);
}

AxisLimits Arm::limits(size_t i) const
{
    const NodeState &n = m_.node_at(i);
    AxisLimits l = seed_limits(n.id);
    if (n.limits_read) {
        if (n.limit_min_mdeg > l.min_mdeg) l.min_mdeg = n.limit_min_mdeg;
        if (n.limit_max_mdeg < l.max_mdeg) l.max_mdeg = n.limit_max_mdeg;
        const double v =
            static_cast<double>(n.max_speed_rpm) * static_cast<double>(canopen::kMdegPerSecPerRpm);
        if (v < l.vmax_mdeg_s) {
            l.vmax_mdeg_s = v;
            l.amax_mdeg_s2 = v / kRampTime_s;
        }
    }
    return l;
}

Targets Arm::commanded() const
{
    Targets t{};
    for (size_t i = 0; i < m_.node_count() && i < kAxes; i++) {
        const AxisLimits l = limits(i);
        t[i] = std::clamp(static_cast<double>(m_.node_at(i).target_mdeg), l.min_mdeg, l.max_mdeg);
    }
    return t;
}

bool Arm::move_to(const Targets &goal, char *err, size_t cap) { return move_to(goal, frac_, err, cap); }

bool Arm::move_to(const Targets &goal, double speed_fraction, char *err, size_t cap)
{
    const size_t n = m_.node_count();
    if (m_.halted() || !m_.armed() || !m_.all_enabled()) {
        char why[canopen::kTextLen] = "drives not all operation enabled:";
        size_t len = std::strlen(why);
        for (size_t i = 0; i < n; i++) {   /* name the drives that are not */
            const NodeState &s = m_.node_at(i);
            if (!s.lost && s.have_state && s.drive == DriveState::operation_enabled) continue;
            const int w = std::snprintf(why + len, sizeof why - len, " node %u (%s)", s.id,
                                        s.lost ? "lost" : canopen::drive_state_text(s.drive));
            if (w < 0 || static_cast<size_t>(w) >= sizeof why - len) break;
            len += static_cast<size_t>(w);
        }
        std::snprintf(err, cap, "refused: the arm is not running (%s)",
                      m_.halted() ? m_.halt_reason() : why);
        m_.post(EventType::refused, 0, 0, 0, "%s", err);
        return false;
    }
    std::array<double, kAxes> start{};
    std::array<AxisLimits, kAxes> lim{};
    std::array<uint8_t, kAxes> ids{};
    for (size_t i = 0; i < n; i++) {
        start[i] = m_.node_at(i).target_mdeg;
        lim[i] = limits(i);
        ids[i] = m_.node_at(i).id;
    }
    Trajectory t;
    /* at most the Arm's own fraction; one outside (0, 1] is the planner's to refuse */
    const double frac = speed_fraction > frac_ && speed_fraction <= 1.0 ? frac_ : speed_fraction;
    PlanResult r = plan_move(start.data(), goal.data(), lim.data(), ids.data(), n, frac, t);
    if (!r.ok()) {
        std::snprintf(err, cap, "%s", r.text);
        m_.post(EventType::refused, ids[r.axis], 0, 0, "%s", r.text);
        return false;
    }
    traj_ = t;
    active_ = true;
    pending_start_ = true;
    return true;
}

bool Arm::move_axis_deg(uint8_t node_id, double goal_deg, char *err, size_t cap)
{
    const int i = m_.index_of(node_id);
    if (i < 0) {
        std::snprintf(err, cap, "refused: no node %u on this arm", node_id);
        m_.post(EventType::refused, node_id, 0, 0, "%s", err);
        return false;
    }
    Targets g = commanded();
    g[static_cast<size_t>(i)] = goal_deg * 1000.0;
    return move_to(g, err, cap);
}

bool Arm::reset_position(char *err, size_t cap) { return reset_position(frac_, err, cap); }

bool Arm::reset_position(double speed_fraction, char *err, size_t cap)
{
    static const int32_t kReset_mdeg[6] = JACO2_RESET_POSE_MDEG_BY_JOINT;
    Targets g = commanded();
    for (size_t i = 0; i < m_.node_count(); i++) {
        const uint8_t id = m_.node_at(i).id;
        if (id >= 1 && id <= 6) g[i] = kReset_mdeg[id - 1];
    }
    return move_to(g, speed_fraction, err, cap);
}

bool Arm::fingers(bool close, char *err, size_t cap)
{
    Targets g = commanded();
    for (size_t i = 0; i < m_.node_count(); i++)
        if (m_.node_at(i).id >= 7) g[i] = close ? limits(i).max_mdeg : limits(i).min_mdeg;
    return move_to(g, err, cap);
}

void Arm::on_cycle(Master &m, int64_t now_us)
{
    if (!active_) return;
    if (m.halted()) {
        active_ = false;
        return;
    }
    if (pending_start_) {
        pending_start_ = false;
        t0_us_ = now_us;
    }
    const double t = static_cast<double>(now_us - t0_us_) * 1e-6;
    for (size_t i = 0; i < traj_.axes; i++)
        m.set_target(i, static_cast<int32_t>(std::lround(traj_.position(i, t))));
    if (t >= traj_.duration_s) active_ = false;
}

bool Arm::wait_done(int64_t timeout_us, char *err, size_t cap)
{
    const int64_t deadline = m_.clock().now_us() + timeout_us;
    while (active_ && !m_.halted() && m_.clock().now_us() < deadline)
        m_.pump(m_.config().sync_period_us);
    if (m_.halted()) {
        std::snprintf(err, cap, "move stopped: %s", m_.halt_reason());
        return false;
    }
    if (active_) {
        std::snprintf(err, cap, "move not finished within %lld ms",
                      static_cast<long long>(timeout_us / 1000));
        return false;
    }
    return true;
}

bool Arm::zero_torque(TorqueZeroReport &rep, int64_t timeout_us)
{
    rep = TorqueZeroReport{};
    char err[256] = {};
    Targets g = commanded();
    /* [q1, 180, 180, 0, 0, 180] deg; fingers hold */
    static const double kPose_deg[5] = JACO2_TORQUE_ZERO_POSE_DEG_J2_6;
    for (size_t i = 0; i < m_.node_count(); i++) {
        const uint8_t id = m_.node_at(i).id;
        if (id >= 2 && id <= 6) g[i] = kPose_deg[id - 2] * 1000.0;
    }
    if (!move_to(g, err, sizeof err) || !wait_done(timeout_us, err, sizeof err)) {
        std::snprintf(rep.text, sizeof rep.text, "torque zero: %s", err);
        m_.post(EventType::info, 0, 0, 0, "%s", rep.text);
        return false;
    }
    /* still: every joint under 0.5 deg/s for 0.5 s */
    constexpr int32_t kStill_mdeg_s = 500;
    const int64_t deadline = m_.clock().now_us() + timeout_us;
    int64_t still_since = m_.clock().now_us();
    for (;;) {
        bool still = true;
        for (size_t i = 0; i < m_.node_count(); i++) {
            const NodeState &n = m_.node_at(i);
            if (n.id <= 6 && std::abs(n.velocity_mdeg_s) > kStill_mdeg_s) still = false;
        }
        const int64_t now = m_.clock().now_us();
        if (!still) still_since = now;
        if (now - still_since >= 500000) break;
        if (m_.halted() || now >= deadline) {
            std::snprintf(rep.text, sizeof rep.text, "torque zero: %s",
                          m_.halted() ? m_.halt_reason() : "the arm did not come to rest");
            m_.post(EventType::info, 0, 0, 0, "%s", rep.text);
            return false;
        }
        m_.pump(m_.config().sync_period_us);
    }
    size_t len = static_cast<size_t>(
        std::snprintf(rep.text, sizeof rep.text, "torque zero at [q1, 180, 180, 0, 0, 180]:"));
    bool all = true;
    for (size_t i = 0; i < m_.node_count() && rep.joints < 6; i++) {
        const NodeState &n = m_.node_at(i);
        if (n.id > 6) continue;
        const size_t k = rep.joints++;
        rep.node[k] = n.id;
        rep.offset_permille[k] = n.torque_permille;
        canopen::SdoResult r = m_.sdo().write_u8(n.id, 0x2030, 0, 1);
        rep.zeroed[k] = r.ok();
        rep.abort_code[k] = r.abort_code;
        all = all && r.ok();
        int w;
        if (r.ok())
            w = std::snprintf(rep.text + len, sizeof rep.text - len, " joint %u offset %d/1000;",
                              n.id, n.torque_permille);
        else
            w = std::snprintf(rep.text + len, sizeof rep.text - len, " joint %u refused (0x%08X %s);",
                              n.id, static_cast<unsigned>(r.abort_code),
                              canopen::sdo_abort_text(r.abort_code));
        if (w > 0 && static_cast<size_t>(w) < sizeof rep.text - len) len += static_cast<size_t>(w);
    }
    rep.ok = all && rep.joints > 0;
    m_.post(EventType::info, 0, 0, 0, "%s", rep.text);
    return rep.ok;
}

}  // namespace jaco2::motion
