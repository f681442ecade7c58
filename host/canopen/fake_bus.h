/*
 * fake_bus.h -- an in-memory bus with a simulated clock, for tests.
 *
 * The master under test sends through send(); every frame is logged and
 * handed to each attached FakePeer (a scripted node), which may answer with
 * inject(). receive() returns injected frames in order; when none is waiting it
 * advances the simulated clock (to the timeout, or to the next wake-up a peer
 * asked for, whichever is first) and lets the peers run. Time only moves inside
 * receive() and advance(), so a test is deterministic and runs in no real time.
 *
 * CAN FD (set_fd(true)): the master's FD frames (send_fd) are logged like its
 * classic ones (the first 8 bytes; sent_fd_total() counts them) and handed to
 * the peers' on_frame_fd; a peer answers FD frames with inject_fd().
 *
 * Capacities are fixed: the receive queue holds kRxCap frames (inject beyond
 * it counts an overflow), the log keeps the last kLogCap frames sent.
 */
#ifndef JACO2_CANOPEN_FAKE_BUS_H
#define JACO2_CANOPEN_FAKE_BUS_H

#include "bus.h"

#include <array>
#include <cstddef>
#include <cstdint>

namespace jaco2::canopen {

class FakeBus;

class FakePeer {
public:
    virtual ~FakePeer() = default;
    /* A frame the master sent. */
    virtual void on_frame(FakeBus &bus, const can_frame &f) = 0;
    /* A CAN FD frame the master sent; default: as a classic frame of its
     * first 8 bytes. */
    virtual void on_frame_fd(FakeBus &bus, const canfd_frame &f);
    /* The clock reached now_us (called at every advance). */
    virtual void on_time(FakeBus &bus, int64_t now_us) = 0;
    /* The next time this peer wants on_time(), or INT64_MAX. */
    virtual int64_t next_wake_us() const = 0;
};

class FakeBus final : public Bus, public Clock {
public:
    static constexpr size_t kRxCap = 1024;
    static constexpr size_t kLogCap = 8192;
    static constexpr size_t kMaxPeers = 16;

    BusStatus send(const can_frame &f) override;
    BusStatus receive(can_frame &f, int64_t timeout_us) override;
    int fd() const override { return -1; }
    int64_t now_us() override { return now_; }
    bool fd_capable() const override { return fd_; }
    BusStatus send_fd(const canfd_frame &f) override;
    BusStatus receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us) override;
    void set_fd(bool on) { fd_ = on; }
    /* A CAN FD frame from the bus to the master. */
    void inject_fd(const canfd_frame &f);
    size_t sent_fd_total() const { return sent_fd_total_; }

    bool attach(FakePeer &p);
    /* A frame from the bus to the master (a peer's answer, or a test's). */
    void inject(const can_frame &f);
    /* Moves the clock forward, letting peers run. */
    void advance(int64_t dt_us);

    /* Frames the master sent, oldest first (the last kLogCap). */
    size_t sent_count() const { return sent_total_ < kLogCap ? sent_total_ : kLogCap; }
    const can_frame &sent(size_t i) const;
    /* The simulated time at which sent(i) was sent. */
    int64_t sent_time_us(size_t i) const;
    size_t sent_total() const { return sent_total_; }
    void clear_log() { sent_total_ = 0; }
    size_t rx_overflows() const { return rx_overflow_; }
    /* When set, send() answers this status and drops the frame. */
    void fail_sends(BusStatus s) { fail_ = s; }
    /* Frame loss: each frame, in either direction, is lost with probability
     * per_mille / 1000, from a seeded generator (the same seed, the same
     * losses). A lost frame sent by the master is logged but reaches no peer;
     * a lost injected frame never reaches the master. 0 = none. */
    void drop_frames(unsigned per_mille, uint64_t seed)
    {
        drop_per_mille_ = per_mille;
        rng_ = seed ? seed : 1;
    }
    size_t dropped() const { return dropped_; }

private:
    void run_peers_until(int64_t t);
    void queue(const canfd_frame &f, bool is_fd);
    std::array<canfd_frame, kRxCap> rx_{};
    std::array<bool, kRxCap> rx_fd_{};
    bool fd_ = false;
    size_t sent_fd_total_ = 0;
    size_t rx_head_ = 0, rx_len_ = 0, rx_overflow_ = 0;
    std::array<can_frame, kLogCap> log_{};
    std::array<int64_t, kLogCap> log_t_{};
    size_t sent_total_ = 0;
    std::array<FakePeer *, kMaxPeers> peers_{};
    size_t npeers_ = 0;
    int64_t now_ = 0;
    BusStatus fail_ = BusStatus::ok;
    bool lose();
    unsigned drop_per_mille_ = 0;
    uint64_t rng_ = 1;
    size_t dropped_ = 0;
};

}  // namespace jaco2::canopen

#endif
