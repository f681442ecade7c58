/* canbus_bus.cpp -- the Master's Bus on firmware/can/canbus.h: CanbusBus (system
 * clock) and LockstepBus (a lockstep participant, virtual time). */
#include "canbus_bus.h"

#include "canbus.h"
#include "protocol.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace jaco2::canopen {

namespace {

BusStatus send_status(int r)
{
    if (r == 0) return BusStatus::ok;
    if (r == -ENOBUFS || r == -EAGAIN) return BusStatus::full;
    if (r == -EPIPE || r == -ENETDOWN || r == -ENODEV) return BusStatus::closed;
    return BusStatus::error;
}

/* A received message of canbus_recv(): r is its answer. A classic frame,
 * or an FD frame where fd_ok, is taken (true, is_fd says which); an FD frame
 * otherwise is counted. */
bool take(int r, bool fd_ok, bool &is_fd, uint32_t &fd_dropped)
{
    is_fd = r == static_cast<int>(CANFD_MTU);
    if (is_fd && !fd_ok) {
        fd_dropped++;
        return false;
    }
    return true;
}

/* A received classic frame, from the FD frame's layout it was read in. */
BusStatus to_classic(BusStatus s, const canfd_frame &in, can_frame &f)
{
    if (s == BusStatus::ok) std::memcpy(&f, &in, sizeof f);
    return s;
}

}  // namespace

/* ---- CanbusPort: what both share ---------------------------------------------- */

CanbusPort::~CanbusPort() { close_port(); }

namespace {

/* What to do next, after the transport's reason in err: how to start a
 * simulated arm on a sim: bus, how to make a vcan. */
void advise(const char *spec, char *err, size_t cap)
{
    const size_t n = std::strlen(err);
    if (std::strncmp(spec, "sim:", 4) == 0)
        std::snprintf(err + n, cap - n,
                      "; start the simulated arm and its bus with `build/bin/jaco2-sim --bus %s` "
                      "(or `make run`), or give another bus with --bus", spec);
    else if (std::strstr(err, "no such interface") != nullptr) {
        const char *ifname = std::strchr(spec, ':') + 1;   /* a socketcan spec: parsed */
        std::snprintf(err + n, cap - n,
                      "; a virtual one: `ip link add dev %s type vcan && ip link set up %s` "
                      "(root), or the simulated bus: --bus sim:PATH", ifname, ifname);
    }
}

}  // namespace

bool CanbusPort::open_port(const char *spec, const char *client_name, int lockstep, char *err,
                           size_t cap)
{
    close_port();
    canbus_opts o{};
    o.name = client_name;
    o.lockstep = static_cast<canbus_lockstep>(lockstep);
    o.recv_own = 0;
    /* CAN FD on the simulated bus where it carries it, on SocketCAN where the
     * spec asks for it (socketcan-fd:IFNAME; docs/decisions.md, "CAN FD") */
    bus_ = canbus_open(spec, &o, err, cap);
    if (bus_ == nullptr) advise(spec, err, cap);
    return bus_ != nullptr;
}

void CanbusPort::close_port()
{
    if (bus_) canbus_close(bus_);
    bus_ = nullptr;
}

BusStatus CanbusPort::send(const can_frame &f)
{
    if (!bus_) return BusStatus::closed;
    return send_status(canbus_send(bus_, &f, CAN_MTU));
}

BusStatus CanbusPort::send_fd(const canfd_frame &f)
{
    if (!bus_) return BusStatus::closed;
    return send_status(canbus_send(bus_, &f, CANFD_MTU));
}

bool CanbusPort::fd_capable() const { return bus_ && canbus_fd_capable(bus_) != 0; }
uint32_t CanbusPort::data_bitrate_bps() const { return bus_ ? canbus_data_bitrate(bus_) : 0u; }

int CanbusPort::fd() const { return bus_ ? canbus_fd(bus_) : -1; }

const char *CanbusPort::error() const { return bus_ ? canbus_error(bus_) : "bus not open"; }

/* ---- CanbusBus: the system's clock -------------------------------------------- */

bool CanbusBus::open(const char *spec, const char *client_name, char *err, size_t cap)
{
    return open_port(spec, client_name, CANBUS_LS_NONE, err, cap);
}

BusStatus CanbusBus::receive(can_frame &f, int64_t timeout_us)
{
    canfd_frame in{};
    bool is_fd = false;
    return to_classic(get(in, is_fd, timeout_us, false), in, f);
}

BusStatus CanbusBus::receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us)
{
    return get(f, is_fd, timeout_us, true);
}

BusStatus CanbusBus::get(canfd_frame &f, bool &is_fd, int64_t timeout_us, bool fd_ok)
{
    if (!bus_) return BusStatus::closed;
    /* canbus_recv() waits in milliseconds: round up so that a short wait
     * does not become a busy poll. */
    int ms = timeout_us <= 0 ? 0 : static_cast<int>((timeout_us + 999) / 1000);
    for (;;) {
        canbus_meta meta{};
        int r = canbus_recv(bus_, &f, ms, &meta);
        if (r == 0 || r == CANBUS_TICK) return BusStatus::timeout;
        if (r == -EPIPE) return BusStatus::closed;
        if (r < 0) return r == -EINTR ? BusStatus::timeout : BusStatus::error;
        if (take(r, fd_ok, is_fd, fd_dropped_)) return BusStatus::ok;
        ms = 0;   /* do not wait again for the whole timeout */
    }
}

/* ---- LockstepBus: a participant of the lockstep clock --------------------------- */

namespace {

/* The frames that wake the master (docs/simbus.md, "Wake filters"): all but
 * the PDOs (function codes 0x180..0x500), which the master reads at its next
 * wake-up, its SYNC or a timer, in order and with their own times: the
 * master answers no PDO within its SYNC period, so a cycle is one wake-up
 * instead of one per TPDO. Extended identifiers are no CANopen frames:
 * they wake it. */
constexpr canid_t kFnMask = 0x780;
constexpr can_filter kWakeFilters[] = {
    {kCobNmt, kFnMask},       {kCobSync, kFnMask},           {0x100, kFnMask} /* TIME */,
    {kCobSdoTx, kFnMask},     {kCobSdoRx, kFnMask},          {0x680, kFnMask},
    {kCobHeartbeat, kFnMask}, {0x780, kFnMask} /* LSS */,    {CAN_EFF_FLAG, CAN_EFF_FLAG},
};

}  // namespace

bool LockstepBus::open(const char *spec, const char *client_name, char *err, size_t cap)
{
    close();
    canbus_spec sp{};
    if (canbus_spec_parse(spec, &sp, err, cap) != 0) return false;
    if (sp.kind != CANBUS_SIM) {
        std::snprintf(err, cap,
                      "%s: the lockstep clock needs the simulated bus (sim:PATH, "
                      "jaco2-sim -c lockstep -H 1); SocketCAN runs in real time",
                      spec);
        return false;
    }
    if (!open_port(spec, client_name, CANBUS_LS_WAKE_ON_RX, err, cap)) return false;
    if (!canbus_is_lockstep(bus_)) {
        std::snprintf(err, cap,
                      "%s: this simulated bus runs in real time, not lockstep "
                      "(start it with jaco2-sim -c lockstep -H 1, or jaco2-bus --lockstep)",
                      spec);
        close();
        return false;
    }
    if (canbus_set_wake_filters(bus_, kWakeFilters, sizeof kWakeFilters / sizeof kWakeFilters[0]) !=
        0) {
        std::snprintf(err, cap, "%s", canbus_error(bus_));
        close();
        return false;
    }
    return true;
}

void LockstepBus::close()
{
    close_port();
    gone_ = false;
    after_us_ = 0;
}

int64_t LockstepBus::now_us()
{
    const int64_t bus_us = bus_ ? static_cast<int64_t>(canbus_time_ns(bus_) / 1000u) : 0;
    return bus_us + after_us_;
}

BusStatus LockstepBus::gone(int64_t timeout_us)
{
    gone_ = true;
    if (timeout_us > 0) after_us_ += timeout_us;
    return BusStatus::closed;
}

BusStatus LockstepBus::receive(can_frame &f, int64_t timeout_us)
{
    canfd_frame in{};
    bool is_fd = false;
    return to_classic(get(in, is_fd, timeout_us, false), in, f);
}

BusStatus LockstepBus::receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us)
{
    return get(f, is_fd, timeout_us, true);
}

BusStatus LockstepBus::get(canfd_frame &f, bool &is_fd, int64_t timeout_us, bool fd_ok)
{
    if (!bus_) return BusStatus::closed;
    if (gone_) return gone(timeout_us);
    const bool wait = timeout_us > 0;
    /* On whole microseconds (the master's clock), after the bus's time. */
    const uint64_t until = wait ? static_cast<uint64_t>(now_us() + timeout_us) * 1000u : 0;
    if (wait && canbus_done(bus_, until) != 0) return gone(timeout_us);
    for (;;) {
        canbus_meta meta{};
        int r = canbus_recv(bus_, &f, wait ? -1 : 0, &meta);
        if (r == 0) return BusStatus::timeout;   /* poll: nothing waiting */
        if (r == -EPIPE) return gone(timeout_us);
        if (r == -EINTR) {
            if (!wait) return BusStatus::timeout;
            continue;
        }
        if (r < 0) return BusStatus::error;
        if (r == CANBUS_TICK) {
            if (!wait || meta.time_ns >= until) return BusStatus::timeout;
            /* the tick of an earlier deadline, sent before our last done():
             * that done() was stale; say it again */
            if (canbus_done(bus_, until) != 0) return gone(timeout_us);
            continue;
        }
        if (take(r, fd_ok, is_fd, fd_dropped_)) return BusStatus::ok;
        /* an FD frame woke us: done again with the same time */
        if (wait && canbus_done(bus_, until) != 0) return gone(timeout_us);
    }
}

}  // namespace jaco2::canopen
