// Attract mode: after a while with no press, the kiosk cycles its environments by
// itself; any press hands control back. Pure: time is passed in.
#pragma once

#include <optional>

namespace spheremap {

class AttractMode {
public:
    // idleSeconds 0 = off; interval = seconds between environment changes once idle.
    AttractMode(double idleSeconds, double interval) : idle_(idleSeconds), interval_(interval) {}

    bool enabled() const { return idle_ > 0.0; }
    // How many NextEnvironment steps are due by `now`, given the last press (or the start).
    int advance(double now, double lastActivity)
    {
        if (!enabled()) return 0;
        if (lastActivity != activity_) {  // a press: back to manual, the clock starts again
            activity_ = lastActivity;
            next_ = lastActivity + idle_;
        }
        int steps = 0;
        for (; now >= next_; next_ += interval_) ++steps;
        return steps;
    }
    // When advance() next returns a step (absent while off).
    std::optional<double> nextDeadline() const { return enabled() ? std::optional(next_) : std::nullopt; }

private:
    double idle_, interval_;
    double activity_ = -1.0;
    double next_ = 0.0;
};

}  // namespace spheremap
