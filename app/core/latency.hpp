// Latency figures from a stream of samples: the last kSamples kept in a fixed ring (no
// allocation per sample), percentiles worked out when asked (rarely: a stats line, a
// status request).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>

namespace spheremap {

class LatencyStats {
public:
    static constexpr std::size_t kSamples = 1024;

    void add(double seconds)
    {
        if (!(seconds >= 0.0) || !std::isfinite(seconds)) return;  // clocks that disagree: no figure
        samples_[next_] = seconds;
        next_ = (next_ + 1) % kSamples;
        count_ = std::min(count_ + 1, kSamples);
        ++total_;
    }
    long total() const { return total_; }  // samples since start (the ring keeps the last kSamples)

    // The fraction-th latency of the ring's samples (0.5: the median), seconds.
    std::optional<double> percentile(double fraction) const
    {
        if (count_ == 0) return std::nullopt;
        std::array<double, kSamples> sorted = samples_;
        const auto end = sorted.begin() + std::ptrdiff_t(count_);
        const auto at = sorted.begin() + std::ptrdiff_t(std::min(count_ - 1, std::size_t(fraction * double(count_))));
        std::nth_element(sorted.begin(), at, end);
        return *at;
    }

private:
    std::array<double, kSamples> samples_{};
    std::size_t next_ = 0, count_ = 0;
    long total_ = 0;
};

}  // namespace spheremap
