/*
 * bus.h -- the frame interface the CANopen master sees.
 *
 * The master talks to the CAN bus through a Bus (send one frame, receive one
 * frame with a timeout, a pollable descriptor) and reads time through a Clock.
 * Two implementations ship with the library:
 *   - CanbusBus (canbus_bus.h): the project's transport, "socketcan:IFNAME"
 *     or "sim:PATH";
 *   - FakeBus (fake_bus.h): in memory, with a simulated clock, for tests.
 * Frames are classic CAN, 11-bit identifiers, as struct can_frame; on a CAN FD
 * bus (fd_capable()) the PDOs are CAN FD frames (struct canfd_frame, BRS:
 * send_fd(), receive_any()). The FD calls' defaults are a classic bus's.
 *
 * Return codes of every Bus call: BusStatus::ok, or a specific failure.
 * No call allocates memory.
 */
#ifndef JACO2_CANOPEN_BUS_H
#define JACO2_CANOPEN_BUS_H

#include <linux/can.h>

#include <cstdint>

namespace jaco2::canopen {

enum class BusStatus : int {
    ok = 0,
    timeout = -1,    /* receive: nothing arrived before the timeout */
    error = -2,      /* a system call failed (errno kept by the adapter) */
    closed = -3,     /* the bus is gone (peer closed, interface down) */
    full = -4,       /* send: the transmit queue is full, frame dropped */
};

const char *bus_status_text(BusStatus s);

/* Monotonic time in microseconds. */
class Clock {
public:
    virtual ~Clock() = default;
    virtual int64_t now_us() = 0;
};

class Bus {
public:
    virtual ~Bus() = default;
    /* Queues one frame for transmission. Never blocks for long. */
    virtual BusStatus send(const can_frame &f) = 0;
    /* Waits up to timeout_us (0 = poll) for one received frame. */
    virtual BusStatus receive(can_frame &f, int64_t timeout_us) = 0;
    /* A descriptor that becomes readable when a frame is waiting, or -1. */
    virtual int fd() const = 0;
    /* Whether the bus carries CAN FD frames. */
    virtual bool fd_capable() const { return false; }
    /* The CAN FD data phase's bitrate in bit/s, 0 when the bus does not say. */
    virtual uint32_t data_bitrate_bps() const { return 0; }
    /* Queues one CAN FD frame (error on a classic bus). */
    virtual BusStatus send_fd(const canfd_frame &f)
    {
        (void)f;
        return BusStatus::error;
    }
    /* receive() of either kind: a classic frame fills f's first bytes (the
     * layout of struct can_frame) with is_fd false. */
    virtual BusStatus receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us)
    {
        can_frame c{};
        const BusStatus s = receive(c, timeout_us);
        is_fd = false;
        if (s == BusStatus::ok) {
            f = canfd_frame{};
            f.can_id = c.can_id;
            f.len = c.can_dlc <= 8 ? c.can_dlc : 8;
            for (unsigned i = 0; i < f.len; i++) f.data[i] = c.data[i];
        }
        return s;
    }
};

/* The system's monotonic clock (CLOCK_MONOTONIC). */
class SteadyClock final : public Clock {
public:
    int64_t now_us() override;
};

}  // namespace jaco2::canopen

#endif
