// Frame pacing on a KMS display: from the times page flips complete, how many frames
// came late (a flip more than one refresh after the one before) and how many refreshes
// were missed in all. Pure arithmetic, so it is tested with synthetic timelines.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace spheremap {

class FramePacing {
public:
    void setRefresh(int hz) { period_ = 1.0 / (hz > 0 ? hz : 60); last_ = -1.0; }

    // A flip completed at `seconds` (the kernel's timestamp).
    void flipped(double seconds)
    {
        ++frames_;
        if (last_ >= 0.0) {
            const double interval = seconds - last_;
            const long periods = std::lround(interval / period_);
            if (periods > 1) {
                ++late_;
                missed_ += periods - 1;
            }
            total_ += interval;
            ++intervals_;
        }
        last_ = seconds;
    }
    // A frame shown by a blocking modeset (no flip event): counted, not timed.
    void shown(std::chrono::steady_clock::time_point) { ++frames_; last_ = -1.0; }

    long frames() const { return frames_; }
    long late() const { return late_; }
    long missed() const { return missed_; }

    std::string describe() const
    {
        char line[160];
        std::snprintf(line, sizeof line, "frames %ld, late %ld, missed refreshes %ld, mean interval %.1f ms (refresh %.1f ms)",
                      frames_, late_, missed_, intervals_ ? 1000.0 * total_ / double(intervals_) : 0.0, 1000.0 * period_);
        return line;
    }

private:
    double period_ = 1.0 / 60.0;
    double last_ = -1.0;
    double total_ = 0.0;
    long frames_ = 0, late_ = 0, missed_ = 0, intervals_ = 0;
};

}  // namespace spheremap
