/*
 * canbus_bus.h -- the Master's Bus on the project's frame transport
 * (sim/bus/canbus.h): "socketcan:IFNAME" (vcan0, can0, ...) or "sim:PATH"
 * (the simulated bus, jaco2-bus). The host needs no change but the bus name.
 *
 * Only classic frames reach the master: CAN FD frames on the bus are counted
 * and dropped. On a lockstep simulated bus the master takes part as a
 * non-holding client (CANBUS_LS_NONE): it runs on the system clock.
 */
#ifndef JACO2_CANOPEN_CANBUS_BUS_H
#define JACO2_CANOPEN_CANBUS_BUS_H

#include "bus.h"

#include <cstddef>
#include <cstdint>

struct canbus;

namespace jaco2::canopen {

class CanbusBus final : public Bus {
public:
    CanbusBus() = default;
    ~CanbusBus() override;
    CanbusBus(const CanbusBus &) = delete;
    CanbusBus &operator=(const CanbusBus &) = delete;

    /* Opens spec; false with the transport's reason in err. */
    bool open(const char *spec, const char *client_name, char *err, size_t cap);
    void close();
    bool is_open() const { return bus_ != nullptr; }

    BusStatus send(const can_frame &f) override;
    BusStatus receive(can_frame &f, int64_t timeout_us) override;
    int fd() const override;

    /* The transport's last error in words. */
    const char *error() const;
    uint32_t fd_frames_dropped() const { return fd_dropped_; }

private:
    struct canbus *bus_ = nullptr;
    uint32_t fd_dropped_ = 0;
};

}  // namespace jaco2::canopen

#endif
