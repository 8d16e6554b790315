#include "buttons.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace spheremap {

std::optional<InputName> InputName::parse(std::string_view text)
{
    using enum Kind;
    const auto after = [&](std::string_view prefix) { return text.substr(prefix.size()); };
    if (text.starts_with("gpio:") && text.size() > 5) return InputName{Gpio, std::string(after("gpio:"))};
    if (text.starts_with("tty:") && text.size() == 5) return InputName{Terminal, std::string(after("tty:"))};
    if ((text.starts_with("KEY_") || text.starts_with("BTN_")) && text.size() > 4) return InputName{Evdev, std::string(text)};
    return std::nullopt;
}

std::string InputName::text() const
{
    switch (kind) {
    case Kind::Gpio: return "gpio:" + id;
    case Kind::Terminal: return "tty:" + id;
    case Kind::Evdev: break;
    }
    return id;
}

namespace {

std::optional<double> earliest(std::optional<double> a, std::optional<double> b)
{
    if (!a) return b;
    if (!b) return a;
    return std::min(*a, *b);
}

}  // namespace

std::optional<double> Buttons::State::transitionAt() const
{
    // Stabilisation, not lockout: the level counts once it held for `debounce`, so a bounce
    // burst only delays it and a glitch shorter than that never counts.
    if (raw == stable) return std::nullopt;
    return rawSince + std::max(config.debounce, 0.0);
}

std::optional<double> Buttons::State::timerAt() const
{
    if (!stable || !config.hold) return std::nullopt;
    if (!holdFired) return pressedAt + config.holdTime;
    if (config.repeat > 0.0) return nextRepeat;
    return std::nullopt;
}

Buttons::Buttons(std::vector<ButtonConfig> configs)
{
    states_.reserve(configs.size());
    for (ButtonConfig& config : configs) {
        State state;
        state.config = std::move(config);
        states_.push_back(std::move(state));
    }
}

void Buttons::edge(const ButtonEdge& edge)
{
    // A level that became stable before this edge must count before the edge replaces it.
    settle(edge.time);
    for (State& s : states_) {
        // The same level again (an evdev autorepeat, a re-read line) must not restart the wait.
        if (s.config.input != edge.input || s.raw == edge.pressed) continue;
        s.raw = edge.pressed;
        s.rawSince = edge.time;
    }
}

void Buttons::settle(double until)
{
    for (;;) {
        // The earliest event of any button. On a tie the first button goes first, and a hold
        // goes before a release that stabilises at the same moment: it was held holdTime.
        State* next = nullptr;
        bool isTimer = false;
        double at = std::numeric_limits<double>::infinity();
        for (State& s : states_) {
            if (const auto t = s.timerAt(); t && *t < at) {
                next = &s;
                isTimer = true;
                at = *t;
            }
            if (const auto t = s.transitionAt(); t && *t < at) {
                next = &s;
                isTimer = false;
                at = *t;
            }
        }
        if (!next || at > until) return;
        State& s = *next;

        if (isTimer) {
            if (!s.holdFired) {
                s.holdFired = true;
                s.nextRepeat = at;
            }
            s.nextRepeat += s.config.repeat;  // read only when repeat > 0
            due_.emplace_back(at, *s.config.hold);
            continue;
        }

        s.stable = s.raw;
        if (s.stable) {
            s.pressedAt = at;
            s.holdFired = false;
            lastPress_ = at;
            // With a hold action a press is only known to be short once it is released.
            if (!s.config.hold && s.config.press) due_.emplace_back(at, *s.config.press);
        } else if (s.config.hold && !s.holdFired && s.config.press) {
            due_.emplace_back(at, *s.config.press);
        }
    }
}

std::vector<Action> Buttons::advance(double now)
{
    settle(now);
    // due_ is in time order; what an edge stamped after `now` settled waits for a later call.
    const auto end = std::find_if(due_.begin(), due_.end(), [now](const auto& d) { return d.first > now; });
    std::vector<Action> actions;
    for (auto it = due_.begin(); it != end; ++it) actions.push_back(it->second);
    due_.erase(due_.begin(), end);
    return actions;
}

std::optional<double> Buttons::nextDeadline() const
{
    std::optional<double> next;
    if (!due_.empty()) next = due_.front().first;
    for (const State& s : states_) next = earliest(next, earliest(s.timerAt(), s.transitionAt()));
    return next;
}

bool Buttons::knows(const std::string& input) const
{
    return std::ranges::any_of(states_, [&](const State& s) { return s.config.input == input; });
}

}  // namespace spheremap
