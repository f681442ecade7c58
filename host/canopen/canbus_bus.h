/*
 * canbus_bus.h -- the Master's Bus on the project's frame transport
 * (firmware/can/canbus.h): "socketcan:IFNAME" (vcan0, can0, ...) or "sim:PATH"
 * (the simulated bus, jaco2-bus). The host needs no change but the bus name.
 *
 * receive() gives classic frames only (CAN FD frames are counted and
 * dropped); receive_any() both kinds (the master on a CAN FD bus, whose PDOs
 * are FD frames). CAN FD is on where the simulated bus carries it (its
 * welcome); a SocketCAN interface stays classic for now (an FD-capable vcan
 * is shared with classic tools; docs/decisions.md, "CAN FD"). On a lockstep simulated bus a CanbusBus takes part as a
 * non-holding client (CANBUS_LS_NONE): it runs on the system clock.
 *
 * LockstepBus is the Bus and the Clock of a master that is a lockstep
 * participant of the simulated bus (docs/simbus.md, "The lockstep protocol";
 * jaco2-sim -c lockstep -H 1): its time is the bus's virtual time, and a
 * receive with a timeout says "done until now + timeout", then waits for the
 * next frame (ok) or for that time (timeout). Virtual time does not pass
 * while the master works, so a slow host never misses a deadline and the
 * same run gives the same frames.
 */
#ifndef JACO2_CANOPEN_CANBUS_BUS_H
#define JACO2_CANOPEN_CANBUS_BUS_H

#include "bus.h"

#include <cstddef>
#include <cstdint>

struct canbus;

namespace jaco2::canopen {

/* What both share: the transport's handle, sending, its fd, its error, the
 * count of dropped FD frames. */
class CanbusPort : public Bus {
public:
    CanbusPort() = default;
    ~CanbusPort() override;
    CanbusPort(const CanbusPort &) = delete;
    CanbusPort &operator=(const CanbusPort &) = delete;

    bool is_open() const { return bus_ != nullptr; }
    BusStatus send(const can_frame &f) override;
    BusStatus send_fd(const canfd_frame &f) override;
    bool fd_capable() const override;
    uint32_t data_bitrate_bps() const override;
    int fd() const override;
    /* The transport's last error in words. */
    const char *error() const;
    uint32_t fd_frames_dropped() const { return fd_dropped_; }

protected:
    /* Opens spec as client_name with the given lockstep role (a
     * canbus_lockstep); false with the transport's reason in err. */
    bool open_port(const char *spec, const char *client_name, int lockstep, char *err, size_t cap);
    void close_port();

    struct canbus *bus_ = nullptr;
    uint32_t fd_dropped_ = 0;
};

class CanbusBus final : public CanbusPort {
public:
    /* Opens spec; false with the transport's reason in err. */
    bool open(const char *spec, const char *client_name, char *err, size_t cap);
    void close() { close_port(); }

    BusStatus receive(can_frame &f, int64_t timeout_us) override;
    BusStatus receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us) override;

private:
    BusStatus get(canfd_frame &f, bool &is_fd, int64_t timeout_us, bool fd_ok);
};

class LockstepBus final : public CanbusPort, public Clock {
public:
    /* Opens spec as a lockstep participant, woken at its deadlines and by
     * every frame but the PDOs (wake filters, docs/simbus.md): those wait
     * for its next wake-up and are read then, each with its own time.
     * Refuses, with the reason in err, anything but a simulated bus running
     * the lockstep clock. */
    bool open(const char *spec, const char *client_name, char *err, size_t cap);
    void close();

    /* timeout_us <= 0: a frame already delivered, if any (time stands);
     * otherwise done until now + timeout_us, then the next frame or that
     * time (BusStatus::timeout, now_us() = that time exactly). */
    BusStatus receive(can_frame &f, int64_t timeout_us) override;
    BusStatus receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us) override;
    /* The bus's virtual time (microseconds since the bus started). Once the
     * bus has gone away, time goes on by the timeouts asked for, so that a
     * master's timers still end (an exiting host's last pump). */
    int64_t now_us() override;

private:
    BusStatus gone(int64_t timeout_us);
    BusStatus get(canfd_frame &f, bool &is_fd, int64_t timeout_us, bool fd_ok);

    bool gone_ = false;
    int64_t after_us_ = 0;
};

}  // namespace jaco2::canopen

#endif
