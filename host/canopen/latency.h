/*
 * A histogram of latencies in microseconds with fixed 5 us bins up to 50 ms
 * (bin b holds (5 (b - 1), 5 b] us; the last one anything longer):
 * percentiles to 5 us, rounded up, no allocation per sample, constant memory
 * (40 kB). The SYNC cycle's latencies (docs/host.md,
 * "Cycle latency") are kept in it.
 */
#ifndef JACO2_HOST_CANOPEN_LATENCY_H
#define JACO2_HOST_CANOPEN_LATENCY_H

#include <array>
#include <cstdint>

namespace jaco2::canopen {

class LatencyHistogram {
public:
    static constexpr int64_t kBinUs = 5;
    static constexpr int64_t kMaxUs = 50000;

    void add(int64_t us)
    {
        if (us < 0) us = 0;
        const int64_t b = us >= kMaxUs ? kBins - 1 : (us + kBinUs - 1) / kBinUs;
        bins_[static_cast<std::size_t>(b)]++;
        count_++;
        if (us > max_) max_ = us;
    }
    uint64_t count() const { return count_; }
    int64_t max() const { return max_; }
    /* The upper edge of the bin holding the p-th percentile (0 < p <= 100):
     * kMaxUs when it lies in the last bin, 0 with no samples. */
    int64_t percentile(double p) const
    {
        if (count_ == 0) return 0;
        const double want = p / 100.0 * static_cast<double>(count_);
        uint64_t seen = 0;
        for (std::size_t b = 0; b < bins_.size(); b++) {
            seen += bins_[b];
            if (static_cast<double>(seen) >= want) return static_cast<int64_t>(b) * kBinUs;
        }
        return kMaxUs;
    }

private:
    static constexpr int64_t kBins = kMaxUs / kBinUs + 1;
    std::array<uint32_t, static_cast<std::size_t>(kBins)> bins_{};
    uint64_t count_ = 0;
    int64_t max_ = 0;
};

}  // namespace jaco2::canopen

#endif
