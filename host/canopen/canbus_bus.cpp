/* canbus_bus.cpp -- the Master's Bus on sim/bus/canbus.h. */
#include "canbus_bus.h"

#include "canbus.h"

#include <cerrno>
#include <cstring>

namespace jaco2::canopen {

CanbusBus::~CanbusBus() { close(); }

bool CanbusBus::open(const char *spec, const char *client_name, char *err, size_t cap)
{
    close();
    canbus_opts o{};
    o.name = client_name;
    o.lockstep = CANBUS_LS_NONE;
    o.recv_own = 0;
    o.no_fd = 1;
    bus_ = canbus_open(spec, &o, err, cap);
    return bus_ != nullptr;
}

void CanbusBus::close()
{
    if (bus_) canbus_close(bus_);
    bus_ = nullptr;
}

BusStatus CanbusBus::send(const can_frame &f)
{
    if (!bus_) return BusStatus::closed;
    int r = canbus_send(bus_, &f, CAN_MTU);
    if (r == 0) return BusStatus::ok;
    if (r == -ENOBUFS || r == -EAGAIN) return BusStatus::full;
    if (r == -EPIPE || r == -ENETDOWN || r == -ENODEV) return BusStatus::closed;
    return BusStatus::error;
}

BusStatus CanbusBus::receive(can_frame &f, int64_t timeout_us)
{
    if (!bus_) return BusStatus::closed;
    /* canbus_recv() waits in milliseconds: round up so that a short wait
     * does not become a busy poll. */
    int ms = timeout_us <= 0 ? 0 : static_cast<int>((timeout_us + 999) / 1000);
    for (;;) {
        canfd_frame in{};
        canbus_meta meta{};
        int r = canbus_recv(bus_, &in, ms, &meta);
        if (r == 0 || r == CANBUS_TICK) return BusStatus::timeout;
        if (r == -EPIPE) return BusStatus::closed;
        if (r < 0) return r == -EINTR ? BusStatus::timeout : BusStatus::error;
        if (r != static_cast<int>(CAN_MTU)) {
            fd_dropped_++;
            ms = 0;   /* do not wait again for the whole timeout */
            continue;
        }
        std::memcpy(&f, &in, sizeof f);
        return BusStatus::ok;
    }
}

int CanbusBus::fd() const { return bus_ ? canbus_fd(bus_) : -1; }

const char *CanbusBus::error() const { return bus_ ? canbus_error(bus_) : "bus not open"; }

}  // namespace jaco2::canopen
