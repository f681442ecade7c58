/* client.cpp -- the command line as a client of a running daemon (client.hpp). */
#include "client.hpp"
#include "command_channel.hpp"

#include "canopen/text.h"
#include "cli.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace jaco2::telemetry {

using jaco2::arm_status_t;
using jaco2::command_t;
using jaco2::event_t;

namespace {

/* A finite number, nothing trailing: the command line's own parser. */
bool number(const std::string &s, double &v) { return cli::parse_number(s.c_str(), v); }

void json_text(std::string &out, const std::string &s) { out += jaco2::text::json_string(s); }

std::string num(double v, const char *fmt = "%.3f")
{
    if (!std::isfinite(v)) return "null";
    char b[40];
    std::snprintf(b, sizeof b, fmt, v);
    return b;
}

}  // namespace

int64_t wall_us()
{
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int64_t monotonic_ms()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

/* ---- requests -------------------------------------------------------------------- */

bool make_request(const std::string &sub, const std::vector<std::string> &ops, double speed,
                  const kin::Model &model, Request &out)
{
    out = Request{};
    command_t &c = out.cmd;
    c.speed_fraction = speed;
    const std::size_t n = ops.size();
    if (sub == "status" || sub == "up") {
        out.type = sub == "status" ? Request::Type::status : Request::Type::up;
        return n == 0;
    }
    if (sub == "move") {
        if (n != kJoints) return false;
        c.kind = command_t::KIND_MOVE_JOINTS;
        for (std::size_t j = 0; j < kJoints; j++) {
            if (!number(ops[j], c.joint_target_deg[j])) return false;
            c.joint_mask[j] = true;
        }
        return true;
    }
    if (sub == "joint") {
        double id = 0, deg = 0;
        if (n != 2 || !number(ops[0], id) || !number(ops[1], deg) || id != std::floor(id) ||
            id < 1 || id > static_cast<double>(kNodes))
            return false;
        const auto k = static_cast<std::size_t>(id) - 1;
        if (k < kJoints) {
            c.kind = command_t::KIND_MOVE_JOINTS;
            c.joint_target_deg[k] = deg;
            c.joint_mask[k] = true;
        } else {
            c.kind = command_t::KIND_MOVE_FINGERS;
            c.finger_target_mm[k - kJoints] = deg / model.finger.motor_deg_per_mm;
            c.finger_mask[k - kJoints] = true;
        }
        return true;
    }
    if (sub == "fingers") {
        if (n != 1 || (ops[0] != "open" && ops[0] != "close")) return false;
        c.kind = command_t::KIND_MOVE_FINGERS;
        for (std::size_t f = 0; f < kFingers; f++) {
            c.finger_target_mm[f] = ops[0] == "close" ? model.finger.max_mm : model.finger.min_mm;
            c.finger_mask[f] = true;
        }
        return true;
    }
    if (n != 0) return false;
    if (sub == "reset") c.kind = command_t::KIND_RESET_POSITION;
    else if (sub == "zero-torque") c.kind = command_t::KIND_ZERO_TORQUE;
    else if (sub == "recover") c.kind = command_t::KIND_FAULT_RESET;
    else return false;
    return true;
}

std::string canonical_bus(const char *spec)
{
    if (std::strncmp(spec, "sim:", 4) != 0) return spec;
    char buf[PATH_MAX];
    if (realpath(spec + 4, buf) == nullptr) return spec;
    return std::string("sim:") + buf;
}

/* ---- JSON ------------------------------------------------------------------------ */

std::string event_kind_name(int8_t kind)
{
    switch (kind) {
    case event_t::KIND_EMCY: return "emcy";
    case event_t::KIND_NODE_LOST: return "node_lost";
    case event_t::KIND_NODE_BACK: return "node_back";
    case event_t::KIND_FAULT: return "fault";
    case event_t::KIND_FAULT_RESET: return "fault_reset";
    case event_t::KIND_NODE_RESET: return "node_reset";
    case event_t::KIND_QUICK_STOP: return "quick_stop";
    case event_t::KIND_REFUSED: return "refused";
    case event_t::KIND_INFO: return "info";
    case event_t::KIND_ACCEPTED: return "accepted";
    case event_t::KIND_DONE: return "done";
    case event_t::KIND_FAILED: return "failed";
    default: break;
    }
    return "kind " + std::to_string(kind);
}

std::string event_json(const event_t &e)
{
    std::string s = "{\"utime\": " + std::to_string(e.utime) + ", \"event\": ";
    json_text(s, event_kind_name(e.kind));
    s += ", \"node\": " + std::to_string(e.node_id) +
         ", \"code\": " + std::to_string(e.emcy_error_code & 0xFFFF) +
         ", \"clock_us\": " + std::to_string(e.clock_us) +
         ", \"command_seq\": " + std::to_string(e.command_seq) + ", \"run_id\": \"" +
         run_id_text(e.run_id) + "\", \"text\": ";
    json_text(s, e.text);
    return s + "}";
}

int drives_enabled(const arm_status_t &s)
{
    int n = 0;
    for (std::size_t i = 0; i < kJoints; i++)
        n += s.joint_drive_state[i] == arm_status_t::DRIVE_STATE_OPERATION_ENABLED;
    for (std::size_t i = 0; i < kFingers; i++)
        n += s.finger_drive_state[i] == arm_status_t::DRIVE_STATE_OPERATION_ENABLED;
    return n;
}

std::string status_json(const arm_status_t &s)
{
    std::string o = "{\"daemon\": {\"pid\": " + std::to_string(s.host_pid) + ", \"bus\": ";
    json_text(o, s.host_bus);
    o += std::string(", \"accepts_commands\": ") + (s.host_accepts_commands ? "true" : "false") +
         ", \"run_id\": \"" + run_id_text(s.run_id) + "\"" +
         ", \"utime\": " + std::to_string(s.utime) + ", \"sync_count\": " +
         std::to_string(s.sync_count) + "}, \"status\": [";
    for (std::size_t i = 0; i < kNodes; i++) {
        const bool joint = i < kJoints;
        const std::size_t k = joint ? i : i - kJoints;
        const int8_t drive = joint ? s.joint_drive_state[k] : s.finger_drive_state[k];
        const int sw = (joint ? s.joint_statusword[k] : s.finger_statusword[k]) & 0xFFFF;
        const int fault = (joint ? s.joint_fault_code[k] : s.finger_fault_code[k]) & 0xFFFF;
        o += i ? ", {" : "{";
        o += "\"node\": " + std::to_string(i + 1) + ", \"name\": ";
        json_text(o, node_name(static_cast<uint8_t>(i + 1)));
        o += ", \"nmt\": ";
        json_text(o, nmt_state_name(s.node_nmt_state[i]));
        o += ", \"drive\": ";
        json_text(o, drive_state_name(drive));
        o += ", \"statusword\": " + std::to_string(sw);
        if (joint)
            o += ", \"position_deg\": " + num(s.joint_position_deg[k]) + ", \"velocity_deg_s\": " +
                 num(s.joint_velocity_deg_s[k]) + ", \"current_A\": " + num(s.joint_current_A[k]) +
                 ", \"temperature_C\": " + num(s.joint_temperature_degC[k], "%.1f");
        else
            o += ", \"position_mm\": " + num(s.finger_position_mm[k]) + ", \"velocity_mm_s\": " +
                 num(s.finger_velocity_mm_s[k]) + ", \"current_A\": " + num(s.finger_current_A[k]) +
                 ", \"temperature_C\": " + num(s.finger_temperature_degC[k], "%.1f");
        o += ", \"fault_code\": " + std::to_string(fault) +
             ", \"heartbeat_age_ms\": " + std::to_string(s.node_heartbeat_age_ms[i]) +
             ", \"pdo_age_us\": " + std::to_string(s.node_pdo_age_us[i]) + ", \"can\": ";
        json_text(o, can_state_name(s.node_can_state[i]));
        o += ", \"bus_offs\": " + std::to_string(s.node_bus_off_count[i]) + ", \"lost\": " +
             (s.node_nmt_state[i] == arm_status_t::NMT_LOST ? "true" : "false") + "}";
    }
    return o + "], \"drives_enabled\": " + std::to_string(drives_enabled(s)) + "}";
}

/* ---- LCM ------------------------------------------------------------------------- */

DaemonLink::DaemonLink(const char *url) : lcm_(url)
{
    ok_ = lcm_.good();
    if (!ok_) return;
    sub_status_ = lcm_subscribe(lcm_.getUnderlyingLCM(), kChannelStatus, &DaemonLink::on_status, this);
    sub_event_ = lcm_subscribe(lcm_.getUnderlyingLCM(), kChannelEvent, &DaemonLink::on_event, this);
    ok_ = sub_status_ != nullptr && sub_event_ != nullptr;
}

DaemonLink::~DaemonLink()
{
    if (sub_status_ != nullptr) lcm_unsubscribe(lcm_.getUnderlyingLCM(), sub_status_);
    if (sub_event_ != nullptr) lcm_unsubscribe(lcm_.getUnderlyingLCM(), sub_event_);
}

/* LCM's C callbacks (as the daemon's: the C++ wrapper's member subscription
 * trips UBSan); a message that does not decode is ignored. */
void DaemonLink::on_status(const lcm_recv_buf_t *rbuf, const char *, void *user)
{
    auto *d = static_cast<DaemonLink *>(user);
    arm_status_t s;
    if (!decode_message(rbuf, s)) return;
    /* the first run heard is the one spoken to: another daemon on this URL
     * is not the one the command went to */
    if (d->have_status_ && s.run_id != d->status_.run_id) return;
    d->status_ = s;
    d->have_status_ = true;
    d->last_heard_ms_ = monotonic_ms();
}

void DaemonLink::on_event(const lcm_recv_buf_t *rbuf, const char *, void *user)
{
    auto *d = static_cast<DaemonLink *>(user);
    event_t e;
    if (!decode_message(rbuf, e)) return;
    if (d->have_status_ && e.run_id != d->status_.run_id) return;
    d->events_.push_back(e);
    d->last_heard_ms_ = monotonic_ms();
}

bool DaemonLink::look(int ms)
{
    const int64_t end = monotonic_ms() + ms;
    while (!have_status_) {
        const int64_t left = end - monotonic_ms();
        if (left <= 0) break;
        handle(static_cast<int>(left));
    }
    return have_status_;
}

bool DaemonLink::send(const command_t &cmd, std::string &err)
{
    command_t c = cmd;
    c.run_id = status_.run_id; /* the run heard: the daemon refuses any other */
    std::string channel;
    if (!read_command_channel(status_.host_pid, channel, err)) {
        err = "the daemon's command channel: " + err;
        return false;
    }
    if (lcm_.publish(channel, &c) != 0) {
        err = "LCM could not send on " + channel;
        return false;
    }
    return true;
}

void DaemonLink::handle(int ms)
{
    if (ok_) (void)lcm_.handleTimeout(ms);
}

bool DaemonLink::next_event(event_t &e)
{
    if (next_ >= events_.size()) {
        events_.clear();
        next_ = 0;
        return false;
    }
    e = events_[next_++];
    return true;
}

int64_t DaemonLink::silent_ms() const { return monotonic_ms() - last_heard_ms_; }

}  // namespace jaco2::telemetry
