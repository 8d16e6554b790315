// The timer a display runs while it waits for something to show on (a cable, a card).
// Each tick feeds systemd's watchdog: waiting by design is not a hang. And where no
// hotplug events come (no udev), a tick is also the time to look again. While frames are
// flowing the timer is off, so only completed flips feed the watchdog then.
#pragma once

#include <algorithm>
#include <chrono>
#include <optional>

#include "service_notify.hpp"

namespace spheremap {

class WaitingTimer {
public:
    using Clock = std::chrono::steady_clock;
    static constexpr std::chrono::milliseconds kReprobe{1000};

    // `reprobes`: nothing tells us when to look again, so look every second.
    WaitingTimer(ServiceNotifier& notifier, bool reprobes) : notifier_(notifier), reprobes_(reprobes) {}

    void start(Clock::time_point now) { next_ = period() ? std::optional(now + *period()) : std::nullopt; }
    void stop() { next_.reset(); }
    bool running() const { return next_.has_value(); }
    std::optional<Clock::time_point> next() const { return next_; }

    // Call once next() has passed: feeds the watchdog and sets the next tick. True when
    // this tick should also re-probe.
    bool tick(Clock::time_point now)
    {
        if (!next_) return false;
        notifier_.alive();
        start(now);
        return reprobes_;
    }

private:
    // The shorter of the re-probe interval and the watchdog's; none if neither applies.
    std::optional<std::chrono::milliseconds> period() const
    {
        std::optional<std::chrono::milliseconds> p;
        if (reprobes_) p = kReprobe;
        if (const int ms = notifier_.intervalMs(); ms > 0)
            p = std::min(p.value_or(std::chrono::milliseconds(ms)), std::chrono::milliseconds(ms));
        return p;
    }

    ServiceNotifier& notifier_;
    bool reprobes_;
    std::optional<Clock::time_point> next_;
};

}  // namespace spheremap
