/* telemetry.cpp -- master state to LCM messages (telemetry.hpp). */
#include "telemetry.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include "jaco2_arm.h"
#include "jaco2_units.hpp"

namespace jaco2::telemetry {

using canopen::DriveState;
using canopen::EventType;
using canopen::Master;
using canopen::NmtState;
using canopen::NodeKind;
using canopen::NodeState;
using jaco2::arm_status_t;
using jaco2::command_t;
using jaco2::event_t;

namespace {

constexpr uint16_t kSwInternalLimit = 1u << 11;
/* Internal bit of LimitTracker: an 0x8612 EMCY, min or max resolved at update. */
constexpr int32_t kPosEmcy = 1 << 16;
constexpr int32_t kPosBits = arm_status_t::LIMIT_POSITION_MIN | arm_status_t::LIMIT_POSITION_MAX;
/* How close to a limit or a cap counts as "at" it: 0.05 deg, 2 % of a cap. */
constexpr double kAtLimit_mdeg = 50.0;
constexpr double kAtCap = 0.98;

/* Error register classes (CiA 301 0x1001). */
constexpr uint8_t kErCurrent = 0x02;
constexpr uint8_t kErTemperature = 0x08;
constexpr uint8_t kErProfile = 0x20;

std::size_t node_slot(uint8_t id) { return id >= 1 && id <= kNodes ? id - 1u : kNodes; }

}  // namespace

/* ---- rated values --------------------------------------------------------------- */

Rated Rated::seed()
{
    Rated r;
    for (std::size_t i = 0; i < kNodes; i++) {
        const NodeKind k = canopen::node_kind(static_cast<uint8_t>(i + 1));
        r.current_mA[i] = k == NodeKind::big_joint     ? JACO2_BIG_CURRENT_CAP_MA
                          : k == NodeKind::small_joint ? JACO2_SMALL_CURRENT_CAP_MA
                                                       : JACO2_FINGER_CURRENT_CAP_MA;
        r.torque_mNm[i] = k == NodeKind::big_joint     ? JACO2_BIG_RATED_TORQUE_MNM
                          : k == NodeKind::small_joint ? JACO2_SMALL_RATED_TORQUE_MNM
                                                       : JACO2_FINGER_RATED_TORQUE_MNM;
    }
    return r;
}

std::size_t Rated::read(Master &m)
{
    std::size_t got = 0;
    for (std::size_t i = 0; i < m.node_count(); i++) {
        const NodeState &n = m.node_at(i);
        const std::size_t s = node_slot(n.id);
        if (s >= kNodes || n.lost) continue;
        uint32_t mA = 0, mNm = 0;
        const bool a = m.sdo().read_u32(n.id, 0x6075, 0, mA).ok() && mA > 0;
        const bool b = m.sdo().read_u32(n.id, 0x6076, 0, mNm).ok() && mNm > 0;
        if (a) current_mA[s] = mA;
        if (b) torque_mNm[s] = mNm;
        from_node[s] = a && b;
        if (a && b) got++;
    }
    return got;
}

/* ---- limits ---------------------------------------------------------------------- */

void LimitTracker::on_emcy(std::size_t i, uint16_t code, uint8_t er)
{
    if (i >= kNodes) return;
    int32_t &b = emcy_bits_[i];
    switch (code) {
    case 0x0000:
        if (er == 0) {
            b = 0;
            break;
        }
        if ((er & kErCurrent) == 0) b &= ~arm_status_t::LIMIT_CURRENT;
        if ((er & kErTemperature) == 0) b &= ~arm_status_t::LIMIT_THERMAL;
        if ((er & kErProfile) == 0) b &= ~(kPosEmcy | arm_status_t::LIMIT_SPEED);
        break;
    case 0x8612: b |= kPosEmcy; break;
    case 0x8400: b |= arm_status_t::LIMIT_SPEED; break;
    case 0x2311:
    case 0x2312: b |= arm_status_t::LIMIT_CURRENT; break;
    case 0x4210: b |= arm_status_t::LIMIT_THERMAL; break;
    default: break;
    }
}

int32_t LimitTracker::update(std::size_t i, const NodeState &n, const motion::AxisLimits &lim)
{
    if (i >= kNodes || !n.have_state || n.lost) return 0;
    int32_t &b = emcy_bits_[i];
    const bool holding = (n.statusword & kSwInternalLimit) != 0;
    if (!holding) b &= ~(kPosEmcy | arm_status_t::LIMIT_SPEED | arm_status_t::LIMIT_CURRENT);
    if (n.derated_cap_permille >= 1000) b &= ~arm_status_t::LIMIT_THERMAL;

    int32_t out = b & ~kPosEmcy;
    const double p = n.position_mdeg;
    const bool near_min = p <= lim.min_mdeg + kAtLimit_mdeg;
    const bool near_max = p >= lim.max_mdeg - kAtLimit_mdeg;
    if ((b & kPosEmcy) != 0) {
        /* the side the actuator is on */
        out |= std::fabs(p - lim.min_mdeg) <= std::fabs(p - lim.max_mdeg)
                   ? static_cast<int32_t>(arm_status_t::LIMIT_POSITION_MIN)
                   : static_cast<int32_t>(arm_status_t::LIMIT_POSITION_MAX);
    }
    if (holding) {
        if (near_min) out |= arm_status_t::LIMIT_POSITION_MIN;
        if (near_max) out |= arm_status_t::LIMIT_POSITION_MAX;
        if (lim.vmax_mdeg_s > 0 && std::fabs(static_cast<double>(n.velocity_mdeg_s)) >=
                                       kAtCap * lim.vmax_mdeg_s)
            out |= arm_status_t::LIMIT_SPEED;
        if (n.derated_cap_permille > 0 &&
            std::abs(static_cast<int>(n.current_permille)) >=
                kAtCap * static_cast<double>(n.derated_cap_permille))
            out |= arm_status_t::LIMIT_CURRENT;
    }
    if (n.derated_cap_permille < 1000) out |= arm_status_t::LIMIT_THERMAL;
    if ((out & kPosBits) == kPosBits) out &= ~arm_status_t::LIMIT_POSITION_MAX; /* never both */
    return out;
}

/* ---- bus load -------------------------------------------------------------------- */

double BusLoad::sample(int64_t now_us, uint64_t total_bits)
{
    if (len_ == kRing) len_--; /* drop the oldest */
    head_ = (head_ + 1) % kRing;
    t_[head_] = now_us;
    bits_[head_] = total_bits;
    len_++;
    /* Keep the newest sample that is at least 1 s old as the window's start. */
    while (len_ > 2) {
        const std::size_t second = (head_ + kRing - (len_ - 2)) % kRing;
        if (now_us - t_[second] < 1000000) break;
        len_--;
    }
    const std::size_t oldest = (head_ + kRing - (len_ - 1)) % kRing;
    const int64_t dt = now_us - t_[oldest];
    if (len_ < 2 || dt <= 0 || bitrate_ <= 0) return 0.0;
    const double bits = static_cast<double>(total_bits - bits_[oldest]);
    return 100.0 * bits / (bitrate_ * static_cast<double>(dt) * 1e-6);
}

/* ---- state constants ------------------------------------------------------------- */

int8_t lcm_drive_state(DriveState d)
{
    switch (d) {
    case DriveState::not_ready: return arm_status_t::DRIVE_STATE_NOT_READY;
    case DriveState::switch_on_disabled: return arm_status_t::DRIVE_STATE_SWITCH_ON_DISABLED;
    case DriveState::ready_to_switch_on: return arm_status_t::DRIVE_STATE_READY_TO_SWITCH_ON;
    case DriveState::switched_on: return arm_status_t::DRIVE_STATE_SWITCHED_ON;
    case DriveState::operation_enabled: return arm_status_t::DRIVE_STATE_OPERATION_ENABLED;
    case DriveState::quick_stop_active: return arm_status_t::DRIVE_STATE_QUICK_STOP_ACTIVE;
    case DriveState::fault_reaction_active: return arm_status_t::DRIVE_STATE_FAULT_REACTION_ACTIVE;
    case DriveState::fault: return arm_status_t::DRIVE_STATE_FAULT;
    }
    return arm_status_t::DRIVE_STATE_UNKNOWN;
}

int8_t lcm_drive_state(const NodeState &n)
{
    if (!n.have_state || n.lost) return arm_status_t::DRIVE_STATE_UNKNOWN;
    return lcm_drive_state(n.drive);
}

int8_t lcm_nmt_state(NmtState s)
{
    switch (s) {
    case NmtState::bootup: return arm_status_t::NMT_BOOTUP;
    case NmtState::stopped: return arm_status_t::NMT_STOPPED;
    case NmtState::operational: return arm_status_t::NMT_OPERATIONAL;
    case NmtState::preop: return arm_status_t::NMT_PRE_OPERATIONAL;
    case NmtState::unknown: break;
    }
    return arm_status_t::NMT_LOST; /* never heard */
}

int8_t lcm_nmt_state(const NodeState &n)
{
    return n.lost ? arm_status_t::NMT_LOST : lcm_nmt_state(n.nmt);
}

const char *drive_state_name(int8_t v)
{
    static const DriveState kAll[] = {DriveState::not_ready, DriveState::switch_on_disabled,
                                      DriveState::ready_to_switch_on, DriveState::switched_on,
                                      DriveState::operation_enabled, DriveState::quick_stop_active,
                                      DriveState::fault_reaction_active, DriveState::fault};
    for (DriveState d : kAll)
        if (lcm_drive_state(d) == v) return canopen::drive_state_text(d);
    return "unknown";
}

const char *nmt_state_name(int8_t v)
{
    static const NmtState kAll[] = {NmtState::bootup, NmtState::stopped, NmtState::operational,
                                    NmtState::preop};
    for (NmtState s : kAll)
        if (lcm_nmt_state(s) == v) return canopen::nmt_state_text(s);
    return "lost";
}

const char *can_state_name(int8_t v)
{
    switch (v) {
    case arm_status_t::CAN_STATE_ERROR_ACTIVE: return "error active";
    case arm_status_t::CAN_STATE_ERROR_PASSIVE: return "error passive";
    case arm_status_t::CAN_STATE_BUS_OFF: return "bus-off";
    default: return "unknown";
    }
}

/* ---- LCM URL --------------------------------------------------------------------- */

const char *default_lcm_url()
{
    const char *url = std::getenv("LCM_DEFAULT_URL");
    return url != nullptr && *url != '\0' ? url : kDefaultLcmUrl;
}

bool lcm_url_ok(const char *url)
{
    static const char *const kProviders[] = {"udpm://", "tcpq://", "memq://", "file://"};
    for (const char *p : kProviders)
        if (std::strncmp(url, p, std::strlen(p)) == 0) return true;
    return false;
}

/* ---- runs ------------------------------------------------------------------------ */

int64_t new_run_id()
{
    uint64_t v = 0;
    while (v == 0) {
        if (getrandom(&v, sizeof v, 0) != static_cast<ssize_t>(sizeof v)) {
            /* no entropy source: the clock and the pid, still one per run */
            timespec ts{};
            clock_gettime(CLOCK_REALTIME, &ts);
            const uint64_t ns = static_cast<uint64_t>(ts.tv_sec) * UINT64_C(1000000000) +
                                static_cast<uint64_t>(ts.tv_nsec);
            v = ns * UINT64_C(0x9E3779B97F4A7C15) ^ static_cast<uint64_t>(getpid());
        }
    }
    return static_cast<int64_t>(v);
}

bool parse_run_id(const char *text, int64_t &out)
{
    if (text == nullptr) return false;
    if (text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) text += 2;
    const std::size_t n = std::strlen(text);
    if (n == 0 || n > 16 || std::strspn(text, "0123456789abcdefABCDEF") != n) return false;
    const uint64_t v = std::strtoull(text, nullptr, 16);
    if (v == 0) return false;
    out = static_cast<int64_t>(v);
    return true;
}

std::string run_id_text(int64_t id)
{
    char b[20];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(static_cast<uint64_t>(id)));
    return b;
}

bool run_id_for_daemon(int64_t &out, std::string &err)
{
    const char *env = std::getenv("JACO2_RUN_ID");
    if (env == nullptr || *env == '\0') {
        out = new_run_id();
        return true;
    }
    if (parse_run_id(env, out)) return true;
    err = std::string("$JACO2_RUN_ID '") + env + "': expected 1 to 16 hex digits, not all 0 (or unset it: "
                                                 "the daemon then draws one)";
    return false;
}

std::string check_run_id(const command_t &c, int64_t run)
{
    if (c.run_id == run) return "";
    char b[240];
    if (c.run_id == 0) {
        if (c.kind == command_t::KIND_STOP) return "";
        std::snprintf(b, sizeof b,
                      "it carries no run id (0), and only a stop may come without one: set run_id "
                      "to this run's, %s (arm_status_t.run_id; `jaco2 joint ...` does)",
                      run_id_text(run).c_str());
    } else {
        std::snprintf(b, sizeof b,
                      "it is for run %s, and this daemon is run %s (another run's command, or a "
                      "replayed log)",
                      run_id_text(c.run_id).c_str(), run_id_text(run).c_str());
    }
    return b;
}

/* ---- CAN controller state --------------------------------------------------------- */

void CanStateTracker::on_emcy(std::size_t i, uint16_t code, uint8_t error_register,
                              const uint8_t vendor[5])
{
    if (i >= kNodes) return;
    constexpr uint8_t kErCommunication = 0x10;
    if (code == od::emcy::can_passive) {
        passive_[i] = true;
    } else if (code == od::emcy::bus_off_recovered) {
        passive_[i] = false;
        bus_offs_[i] += vendor != nullptr && vendor[0] != 0 ? vendor[0] : 1;
    } else if (code == od::emcy::none && (error_register & kErCommunication) == 0) {
        passive_[i] = false;
    }
}

void CanStateTracker::on_bootup(std::size_t i)
{
    if (i < kNodes) passive_[i] = false;
}

int8_t CanStateTracker::update(std::size_t i, const NodeState &n)
{
    if (i >= kNodes || !passive_[i]) return arm_status_t::CAN_STATE_ERROR_ACTIVE;
    return n.lost ? arm_status_t::CAN_STATE_BUS_OFF : arm_status_t::CAN_STATE_ERROR_PASSIVE;
}

/* ---- status ---------------------------------------------------------------------- */

StatusBuilder::StatusBuilder() : model_(kin::make_model()), rated_(Rated::seed()) {}

void StatusBuilder::fill_node(const NodeState &n, std::size_t slot, const motion::AxisLimits &lim,
                              int64_t now_us, arm_status_t &s)
{
    if (slot >= kNodes) return; /* build() passes slots of 1..9 only */
    /* The nodes' units in physical ones: firmware/od/jaco2_units.py (the DBC's too). */
    const double A_per_permille = units::permille.factor * rated_.current_mA[slot] * units::A.factor;
    const double cur_A = n.current_permille * A_per_permille;
    const double cap_A = n.derated_cap_permille * A_per_permille;
    const bool faulted = n.drive == DriveState::fault || n.drive == DriveState::fault_reaction_active;
    const int32_t fault =
        faulted && n.have_state ? (n.error_code != 0 ? n.error_code : n.last_emcy.code) : 0;
    const int32_t limits = limits_.update(slot, n, lim);
    s.node_nmt_state[slot] = lcm_nmt_state(n);
    s.node_heartbeat_age_ms[slot] =
        n.last_heartbeat_us > 0 ? static_cast<int32_t>((now_us - n.last_heartbeat_us) / 1000) : -1;
    s.node_pdo_age_us[slot] =
        n.tpdo_count > 0 ? static_cast<int32_t>(std::min<int64_t>(now_us - n.last_tpdo_us, INT32_MAX)) : -1;
    s.node_can_state[slot] = can_.update(slot, n);
    s.node_bus_off_count[slot] = can_.bus_offs(slot);
    if (slot < kJoints) {
        const std::size_t j = slot;
        s.joint_position_deg[j] = n.position_mdeg * units::deg.factor;
        s.joint_velocity_deg_s[j] = n.velocity_mdeg_s * units::deg_s.factor;
        s.joint_current_A[j] = cur_A;
        s.joint_torque_Nm[j] =
            n.torque_permille * units::permille.factor * rated_.torque_mNm[slot] * units::Nm.factor;
        s.joint_temperature_degC[j] = n.temperature_dC * units::degC.factor;
        s.joint_speed_cap_deg_s[j] = lim.vmax_mdeg_s * units::deg_s.factor;
        s.joint_current_cap_A[j] = cap_A;
        for (std::size_t a = 0; a < 3; a++) s.joint_accel_m_s2[j][a] = n.accel_mm_s2[a] * units::m_s2.factor;
        s.joint_drive_state[j] = lcm_drive_state(n);
        s.joint_statusword[j] = static_cast<int16_t>(n.statusword);
        s.joint_active_limits[j] = limits;
        s.joint_fault_code[j] = fault;
        return;
    }
    const std::size_t f = slot - kJoints;
    s.finger_position_mm[f] = n.position_mdeg * units::finger_mm.factor;
    s.finger_velocity_mm_s[f] = n.velocity_mdeg_s * units::finger_mm_s.factor;
    s.finger_current_A[f] = cur_A;
    s.finger_temperature_degC[f] = n.temperature_dC * units::degC.factor;
    s.finger_speed_cap_mm_s[f] = lim.vmax_mdeg_s * units::finger_mm_s.factor;
    s.finger_current_cap_A[f] = cap_A;
    s.finger_drive_state[f] = lcm_drive_state(n);
    s.finger_statusword[f] = static_cast<int16_t>(n.statusword);
    s.finger_active_limits[f] = limits;
    s.finger_fault_code[f] = fault;
}

void StatusBuilder::fill_models(arm_status_t &s)
{
    kin::Vector6d q_deg;
    for (std::size_t j = 0; j < kJoints; j++) q_deg[static_cast<Eigen::Index>(j)] = s.joint_position_deg[j];
    kin::forward_kinematics(model_, data_, kin::rad_from_deg(q_deg));
    kin::gravity_torques(model_, data_);
    kin::accelerometers_at_rest(model_, data_);
    for (std::size_t j = 0; j < kJoints; j++) {
        s.joint_gravity_torque_Nm[j] = data_.tau_g_Nm[static_cast<Eigen::Index>(j)];
        for (std::size_t a = 0; a < 3; a++)
            s.joint_accel_expected_m_s2[j][a] = data_.accel_at_rest_m_s2[j][static_cast<Eigen::Index>(a)];
    }
    const Eigen::Vector3d p = data_.X_BT.translation();
    Eigen::Quaterniond q(data_.X_BT.rotation());
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    for (std::size_t a = 0; a < 3; a++) s.ee_position_m[a] = p[static_cast<Eigen::Index>(a)];
    s.ee_quaternion_xyzw[0] = q.x();
    s.ee_quaternion_xyzw[1] = q.y();
    s.ee_quaternion_xyzw[2] = q.z();
    s.ee_quaternion_xyzw[3] = q.w();
}

void StatusBuilder::build(const Master &m, const motion::Arm &arm, int64_t utime_us,
                          int64_t now_us, arm_status_t &s)
{
    s = arm_status_t{};
    s.utime = utime_us;
    s.sync_count = m.stats().sync_sent;
    s.cycle_period_us = static_cast<int32_t>(m.config().sync_period_us);
    for (std::size_t i = 0; i < kJoints; i++) {
        s.joint_drive_state[i] = arm_status_t::DRIVE_STATE_UNKNOWN;
        s.joint_position_deg[i] = 180.0;
    }
    for (std::size_t i = 0; i < kFingers; i++)
        s.finger_drive_state[i] = arm_status_t::DRIVE_STATE_UNKNOWN;
    for (std::size_t i = 0; i < kNodes; i++) {
        s.node_nmt_state[i] = arm_status_t::NMT_LOST;
        s.node_heartbeat_age_ms[i] = -1;
        s.node_pdo_age_us[i] = -1;
    }
    for (std::size_t k = 0; k < m.node_count(); k++) {
        const NodeState &n = m.node_at(k);
        const std::size_t slot = node_slot(n.id);
        if (slot < kNodes) fill_node(n, slot, arm.limits(k), now_us, s);
    }
    fill_models(s); /* at the published pose */

    const canopen::MasterStats &st = m.stats();
    /* the master's wire time with exact stuffing, never above 100 % */
    s.bus_load_percent = st.bus_load_percent;
    s.bus_frames_rx = st.frames_rx;
    s.bus_frames_tx = st.frames_tx;
    s.bus_errors = static_cast<int64_t>(st.tx_errors) + st.pdo_short;
}

/* ---- events ---------------------------------------------------------------------- */

std::string node_name(uint8_t id)
{
    char b[32];
    if (id >= 1 && id <= 6) std::snprintf(b, sizeof b, "joint %u", id);
    else if (id >= 7 && id <= 9) std::snprintf(b, sizeof b, "finger %u", id - 6u);
    else if (id == 0) std::snprintf(b, sizeof b, "host");
    else std::snprintf(b, sizeof b, "node %u", id);
    return b;
}

std::string ascii(const char *text)
{
    std::string s;
    for (const char *p = text; p != nullptr && *p != '\0'; p++) {
        const unsigned char c = static_cast<unsigned char>(*p);
        s.push_back(c >= 0x20 && c < 0x7F ? static_cast<char>(c) : '?');
    }
    return s;
}

event_t EventMapper::map(const Master &m, const canopen::Event &e, int64_t utime_us,
                         int64_t command_seq) const
{
    event_t ev{};
    ev.utime = utime_us;
    ev.clock_us = e.time_us;
    ev.node_id = static_cast<int8_t>(e.node <= kNodes ? e.node : 0);
    ev.emcy_error_code = e.code;
    ev.error_register = e.error_register;
    switch (e.type) {
    case EventType::emcy: ev.kind = event_t::KIND_EMCY; break;
    case EventType::node_lost: ev.kind = event_t::KIND_NODE_LOST; break;
    case EventType::node_back: ev.kind = event_t::KIND_NODE_BACK; break;
    case EventType::fault: ev.kind = event_t::KIND_FAULT; break;
    case EventType::quick_stop:
    case EventType::hold: ev.kind = event_t::KIND_QUICK_STOP; break;
    case EventType::bootup: ev.kind = event_t::KIND_NODE_RESET; break;
    case EventType::refused:
        ev.kind = event_t::KIND_REFUSED;
        ev.command_seq = command_seq;
        break;
    case EventType::drive_enabled:
    case EventType::bringup_ok:
    case EventType::bringup_failed:
    case EventType::info: ev.kind = event_t::KIND_INFO; break;
    }
    if (e.type == EventType::emcy) {
        const int i = m.index_of(e.node);
        if (i >= 0) {
            const NodeState &n = m.node_at(static_cast<std::size_t>(i));
            for (std::size_t b = 0; b < 5; b++) ev.emcy_data[b] = n.last_emcy.vendor[b];
        }
    }
    /* The master's text names the node by ID; add the actuator. */
    std::string text = ascii(e.text);
    if (e.node >= 1 && e.node <= kNodes) text += " [" + node_name(e.node) + "]";
    ev.text = text;
    return ev;
}

std::size_t EventMapper::drive_changes(const Master &m, int64_t utime_us, int64_t clock_us,
                                       std::array<event_t, kNodes> &out)
{
    std::size_t count = 0;
    for (std::size_t k = 0; k < m.node_count(); k++) {
        const NodeState &n = m.node_at(k);
        const std::size_t slot = node_slot(n.id);
        if (slot >= kNodes) continue;
        const int8_t now = lcm_drive_state(n);
        const int8_t before = last_drive_[slot];
        if (now == arm_status_t::DRIVE_STATE_UNKNOWN) continue; /* keep what was last known */
        last_drive_[slot] = now;
        if (before == arm_status_t::DRIVE_STATE_FAULT && now != arm_status_t::DRIVE_STATE_FAULT &&
            now != arm_status_t::DRIVE_STATE_FAULT_REACTION_ACTIVE) {
            event_t &ev = out[count++];
            ev = event_t{};
            ev.utime = utime_us;
            ev.clock_us = clock_us;
            ev.kind = event_t::KIND_FAULT_RESET;
            ev.node_id = static_cast<int8_t>(n.id);
            char b[120];
            std::snprintf(b, sizeof b, "node %u left fault (now %s) [%s]", n.id,
                          canopen::drive_state_text(n.drive), node_name(n.id).c_str());
            ev.text = b;
        }
    }
    return count;
}

/* ---- commands -------------------------------------------------------------------- */

std::string check_command(const command_t &c, const motion::Arm &arm, const kin::Model &model)
{
    char b[200];
    switch (c.kind) {
    case command_t::KIND_MOVE_JOINTS:
    case command_t::KIND_MOVE_FINGERS:
    case command_t::KIND_RESET_POSITION:
    case command_t::KIND_ZERO_TORQUE:
    case command_t::KIND_STOP:
    case command_t::KIND_FAULT_RESET: break;
    default:
        std::snprintf(b, sizeof b, "command %lld: unknown kind %d (1..6)",
                      static_cast<long long>(c.seq), c.kind);
        return b;
    }
    const bool move = c.kind == command_t::KIND_MOVE_JOINTS || c.kind == command_t::KIND_MOVE_FINGERS ||
                      c.kind == command_t::KIND_RESET_POSITION;
    if (move && !(c.speed_fraction > 0.0 && c.speed_fraction <= 1.0)) {
        std::snprintf(b, sizeof b, "command %lld: speed_fraction %g is outside (0, 1]",
                      static_cast<long long>(c.seq), c.speed_fraction);
        return b;
    }
    if (c.kind == command_t::KIND_MOVE_JOINTS) {
        bool any = false;
        for (std::size_t j = 0; j < kJoints; j++) {
            if (!c.joint_mask[j]) continue;
            any = true;
            const double v = c.joint_target_deg[j];
            const motion::AxisLimits lim = arm.limits(j);
            if (!std::isfinite(v) || v / units::deg.factor < lim.min_mdeg ||
                v / units::deg.factor > lim.max_mdeg) {
                std::snprintf(b, sizeof b,
                              "command %lld: joint %zu target %g deg is outside [%g, %g] deg",
                              static_cast<long long>(c.seq), j + 1, v, lim.min_mdeg * units::deg.factor,
                              lim.max_mdeg * units::deg.factor);
                return b;
            }
        }
        if (!any) {
            std::snprintf(b, sizeof b, "command %lld: no joint selected (joint_mask all false)",
                          static_cast<long long>(c.seq));
            return b;
        }
    }
    if (c.kind == command_t::KIND_MOVE_FINGERS) {
        bool any = false;
        for (std::size_t f = 0; f < kFingers; f++) {
            if (!c.finger_mask[f]) continue;
            any = true;
            const double v = c.finger_target_mm[f];
            if (!std::isfinite(v) || v < model.finger.min_mm || v > model.finger.max_mm) {
                std::snprintf(b, sizeof b,
                              "command %lld: finger %zu target %g mm is outside [%g, %g] mm",
                              static_cast<long long>(c.seq), f + 1, v, model.finger.min_mm,
                              model.finger.max_mm);
                return b;
            }
        }
        if (!any) {
            std::snprintf(b, sizeof b, "command %lld: no finger selected (finger_mask all false)",
                          static_cast<long long>(c.seq));
            return b;
        }
    }
    return "";
}

motion::Targets command_goal(const command_t &c, const motion::Arm &arm, const kin::Model &model)
{
    motion::Targets g = arm.commanded();
    if (c.kind == command_t::KIND_MOVE_JOINTS) {
        for (std::size_t j = 0; j < kJoints && j < g.size(); j++)
            if (c.joint_mask[j]) g[j] = c.joint_target_deg[j] / units::deg.factor;
    } else if (c.kind == command_t::KIND_MOVE_FINGERS) {
        for (std::size_t f = 0; f < kFingers && kJoints + f < g.size(); f++)
            if (c.finger_mask[f])
                g[kJoints + f] = c.finger_target_mm[f] * model.finger.motor_deg_per_mm * 1000.0;
    }
    return g;
}

}  // namespace jaco2::telemetry
