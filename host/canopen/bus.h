/*
 * bus.h -- the frame interface the CANopen master sees.
 *
 * The master talks to the CAN bus through a Bus (send one frame, receive one
 * frame with a timeout, a pollable descriptor) and reads time through a Clock.
 * Two implementations ship with the library:
 *   - CanbusBus (canbus_bus.h): the project's transport, "socketcan:IFNAME"
 *     or "sim:PATH";
 *   - FakeBus (fake_bus.h): in memory, with a simulated clock, for tests.
 * Frames are classic CAN, 11-bit identifiers, as struct can_frame.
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
};

/* The system's monotonic clock (CLOCK_MONOTONIC). */
class SteadyClock final : public Clock {
public:
    int64_t now_us() override;
};

}  // namespace jaco2::canopen

#endif
