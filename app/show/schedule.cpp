#include "schedule.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace spheremap {

namespace {

// "HH:MM" -> minutes after midnight (00:00 to 24:00).
std::optional<int> parseClock(std::string_view text)
{
    int hours = -1, minutes = -1;
    if (text.size() != 5 || text[2] != ':') return std::nullopt;
    if (std::from_chars(text.data(), text.data() + 2, hours).ptr != text.data() + 2) return std::nullopt;
    if (std::from_chars(text.data() + 3, text.data() + 5, minutes).ptr != text.data() + 5) return std::nullopt;
    if (hours < 0 || minutes < 0 || minutes > 59 || hours * 60 + minutes > 24 * 60) return std::nullopt;
    return hours * 60 + minutes;
}

constexpr double kNever = std::numeric_limits<double>::infinity();

}  // namespace

std::optional<DayWindow> parseDayWindow(const std::string& text)
{
    if (text == "on") return DayWindow{0, 24 * 60};
    if (text == "off") return DayWindow{0, 0};
    const auto dash = text.find('-');
    if (dash == std::string::npos) return std::nullopt;
    const auto on = parseClock(std::string_view(text).substr(0, dash));
    const auto off = parseClock(std::string_view(text).substr(dash + 1));
    if (!on || !off || *on >= *off) return std::nullopt;
    return DayWindow{*on, *off};
}

bool scheduledOn(const ScheduleSettings& schedule, std::time_t now)
{
    if (!schedule.enabled) return true;
    std::tm local{};
    if (!localtime_r(&now, &local)) return true;
    const DayWindow& day = schedule.days[std::size_t(local.tm_wday)];
    const int minute = local.tm_hour * 60 + local.tm_min;
    return minute >= day.on && minute < day.off;
}

std::optional<std::time_t> nextTransition(const ScheduleSettings& schedule, std::time_t now)
{
    if (!schedule.enabled) return std::nullopt;
    const bool state = scheduledOn(schedule, now);
    std::time_t t = now - (now % 60 + 60) % 60 + 60;  // the next whole minute
    for (int step = 0; step < 8 * 24 * 60; ++step, t += 60)
        if (scheduledOn(schedule, t) != state) return t;
    return std::nullopt;
}

std::optional<double> DisplayPower::scheduleChange(double now) const
{
    const auto second = std::time_t(std::floor(now));
    if (!cachedFrom_ || second < *cachedFrom_ || (cachedNext_ && second >= *cachedNext_)) {
        cachedFrom_ = second;
        cachedNext_ = nextTransition(schedule_, second);
    }
    if (!cachedNext_) return std::nullopt;
    return double(*cachedNext_);
}

bool DisplayPower::on(double now) const
{
    if (now < wakeUntil_) return true;
    if (override_ && now < overrideUntil_) return *override_;
    return scheduledOn(schedule_, std::time_t(std::floor(now)));
}

std::optional<double> DisplayPower::nextChange(double now) const
{
    std::optional<double> next;
    auto consider = [&](double t) {
        if (t > now && t < kNever && (!next || t < *next)) next = t;
    };
    consider(wakeUntil_);
    if (override_) consider(overrideUntil_);
    if (const auto change = scheduleChange(now)) consider(*change);
    return next;
}

void DisplayPower::set(bool on, double now)
{
    override_ = on;
    overrideUntil_ = scheduleChange(now).value_or(kNever);
    wakeUntil_ = 0.0;  // `display off` means off now, woken or not
}

bool DisplayPower::press(double now)
{
    if (schedule_.wakeMinutes <= 0.0) return false;
    const double until = now + schedule_.wakeMinutes * 60.0;
    if (now < wakeUntil_) {  // awake by a press: another press keeps it awake
        wakeUntil_ = until;
        return false;
    }
    if (on(now)) return false;
    wakeUntil_ = until;
    return true;
}

std::string DisplayPower::reason(double now) const
{
    if (now < wakeUntil_) return "wake";
    if (override_ && now < overrideUntil_) return "ctl";
    return schedule_.enabled ? "schedule" : "always";
}

}  // namespace spheremap
