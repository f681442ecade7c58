/* fake_bus.cpp -- in-memory bus with a simulated clock. */
#include "fake_bus.h"

#include <climits>
#include <cstring>
#include <ctime>

namespace jaco2::canopen {

const char *bus_status_text(BusStatus s)
{
    switch (s) {
    case BusStatus::ok: return "ok";
    case BusStatus::timeout: return "timeout";
    case BusStatus::error: return "bus error";
    case BusStatus::closed: return "bus closed";
    case BusStatus::full: return "transmit queue full";
    }
    return "?";
}

int64_t SteadyClock::now_us()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

bool FakeBus::attach(FakePeer &p)
{
    if (npeers_ == kMaxPeers) return false;
    peers_[npeers_++] = &p;
    return true;
}

BusStatus FakeBus::send(const can_frame &f)
{
    if (fail_ != BusStatus::ok) return fail_;
    log_[sent_total_ % kLogCap] = f;
    log_t_[sent_total_ % kLogCap] = now_;
    sent_total_++;
    if (lose()) return BusStatus::ok;
    for (size_t i = 0; i < npeers_; i++) peers_[i]->on_frame(*this, f);
    return BusStatus::ok;
}

void FakePeer::on_frame_fd(FakeBus &bus, const canfd_frame &f)
{
    can_frame c{};
    c.can_id = f.can_id;
    c.can_dlc = f.len <= 8 ? f.len : 8;
    std::memcpy(c.data, f.data, c.can_dlc);
    on_frame(bus, c);
}

BusStatus FakeBus::send_fd(const canfd_frame &f)
{
    if (!fd_) return BusStatus::error;
    if (fail_ != BusStatus::ok) return fail_;
    can_frame c{};
    c.can_id = f.can_id;
    c.can_dlc = f.len <= 8 ? f.len : 8;
    std::memcpy(c.data, f.data, c.can_dlc);
    log_[sent_total_ % kLogCap] = c;
    log_t_[sent_total_ % kLogCap] = now_;
    sent_total_++;
    sent_fd_total_++;
    if (lose()) return BusStatus::ok;
    for (size_t i = 0; i < npeers_; i++) peers_[i]->on_frame_fd(*this, f);
    return BusStatus::ok;
}

const can_frame &FakeBus::sent(size_t i) const
{
    size_t first = sent_total_ < kLogCap ? 0 : sent_total_ - kLogCap;
    return log_[(first + i) % kLogCap];
}

int64_t FakeBus::sent_time_us(size_t i) const
{
    size_t first = sent_total_ < kLogCap ? 0 : sent_total_ - kLogCap;
    return log_t_[(first + i) % kLogCap];
}

bool FakeBus::lose()
{
    if (drop_per_mille_ == 0) return false;
    rng_ ^= rng_ << 13;   /* xorshift64 */
    rng_ ^= rng_ >> 7;
    rng_ ^= rng_ << 17;
    if (rng_ % 1000 >= drop_per_mille_) return false;
    dropped_++;
    return true;
}

void FakeBus::inject(const can_frame &f)
{
    canfd_frame ff{};
    std::memcpy(&ff, &f, sizeof f);
    queue(ff, false);
}

void FakeBus::inject_fd(const canfd_frame &f) { queue(f, true); }

void FakeBus::queue(const canfd_frame &f, bool is_fd)
{
    if (lose()) return;
    if (rx_len_ == kRxCap) {
        rx_overflow_++;
        return;
    }
    rx_[(rx_head_ + rx_len_) % kRxCap] = f;
    rx_fd_[(rx_head_ + rx_len_) % kRxCap] = is_fd;
    rx_len_++;
}

void FakeBus::run_peers_until(int64_t t)
{
    /* Step through the peers' wake-ups up to t, then stop at t. */
    for (;;) {
        int64_t wake = INT64_MAX;
        for (size_t i = 0; i < npeers_; i++) {
            int64_t w = peers_[i]->next_wake_us();
            if (w < wake) wake = w;
        }
        if (wake <= now_) wake = now_ + 1;
        int64_t step = wake < t ? wake : t;
        now_ = step;
        for (size_t i = 0; i < npeers_; i++) peers_[i]->on_time(*this, now_);
        if (step >= t || rx_len_ > 0) return;
    }
}

void FakeBus::advance(int64_t dt_us)
{
    int64_t t = now_ + dt_us;
    while (now_ < t) run_peers_until(t);
}

BusStatus FakeBus::receive_any(canfd_frame &f, bool &is_fd, int64_t timeout_us)
{
    int64_t deadline = now_ + (timeout_us > 0 ? timeout_us : 0);
    while (rx_len_ == 0 && now_ < deadline) run_peers_until(deadline);
    if (rx_len_ == 0) return BusStatus::timeout;
    f = rx_[rx_head_];
    is_fd = rx_fd_[rx_head_];
    rx_head_ = (rx_head_ + 1) % kRxCap;
    rx_len_--;
    return BusStatus::ok;
}

/* Classic frames only: an FD frame in the queue is passed over. */
BusStatus FakeBus::receive(can_frame &f, int64_t timeout_us)
{
    canfd_frame ff{};
    bool is_fd = false;
    for (;;) {
        BusStatus s = receive_any(ff, is_fd, timeout_us);
        if (s != BusStatus::ok) return s;
        if (is_fd) continue;
        std::memcpy(&f, &ff, sizeof f);
        return BusStatus::ok;
    }
}

}  // namespace jaco2::canopen
