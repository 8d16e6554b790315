// The display power schedule: on/off times per weekday in local time, and the state the
// screen should be in from the schedule, `ctl display on|off` and a waking button press.
// Pure: the caller passes the time in (seconds since the epoch), so tests fake the clock
// and set TZ.
#pragma once

#include <array>
#include <ctime>
#include <optional>
#include <string>

namespace spheremap {

// One day's window, in minutes after local midnight: on from `on` until `off`.
// {0, 1440} is on all day; on == off is off all day.
struct DayWindow {
    int on = 0;
    int off = 24 * 60;
    bool operator==(const DayWindow&) const = default;
};

struct ScheduleSettings {
    bool enabled = false;           // a [schedule] table was given
    std::array<DayWindow, 7> days;  // by tm_wday: 0 = Sunday
    double wakeMinutes = 0.0;       // a button press while off: on for this long; 0 = presses don't wake
};

// "07:00-22:30", "on" or "off" -> the window; nullopt if it is none of those.
std::optional<DayWindow> parseDayWindow(const std::string& text);

// What the schedule says at `now` (local time, through localtime_r: DST is the C library's).
bool scheduledOn(const ScheduleSettings& schedule, std::time_t now);

// The first instant after `now` at which scheduledOn() changes, within the next eight
// days; none if it never does (every day the same all-day window). Scans minute
// boundaries, so a spring-forward gap or a fall-back hour lands where the wall clock
// really crosses the time (every zone's UTC offset is a whole number of minutes).
std::optional<std::time_t> nextTransition(const ScheduleSettings& schedule, std::time_t now);

// The screen's wanted state: the schedule, overridden by `ctl display on|off` until the
// schedule's next transition, and a waking button press for wakeMinutes.
class DisplayPower {
public:
    explicit DisplayPower(ScheduleSettings schedule = {}) : schedule_(schedule) {}

    bool on(double now) const;
    // When on() may change next (to wake the loop for it); none: not without an action.
    std::optional<double> nextChange(double now) const;
    // ctl display on|off.
    void set(bool on, double now);
    // A button press. True when it woke a dark screen (the press is then only that).
    bool press(double now);
    // Why it is in its state now: "schedule", "ctl", "wake" or "always".
    std::string reason(double now) const;

private:
    std::optional<double> scheduleChange(double now) const;

    ScheduleSettings schedule_;
    std::optional<bool> override_;
    double overrideUntil_ = 0.0;  // the schedule's next transition after the override; inf without one
    double wakeUntil_ = 0.0;
    // nextTransition() scans; the answer holds until it passes or the clock steps back.
    mutable std::optional<std::time_t> cachedFrom_, cachedNext_;
};

}  // namespace spheremap
