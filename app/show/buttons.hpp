// Buttons: from raw edges (a GPIO line, an evdev key, a terminal key) to actions, the way
// gpiozero's Button behaves. Pure: the loop passes time in (seconds, monotonic), so the
// state machine is tested on synthetic timelines.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "show.hpp"

namespace spheremap {

// An input's name, parsed: the settings, check and the sources read and write names only
// through it, so what each prefix means is written once.
struct InputName {
    enum class Kind { Evdev, Gpio, Terminal };
    Kind kind = Kind::Evdev;
    std::string id;  // "KEY_E" or "BTN_0"; a GPIO line's offset or name, "17" or "GPIO17"; a key, "e"

    // "KEY_E", "BTN_0", "gpio:17", "tty:e"; nullopt for anything else ("gpio:", "tty:ab").
    static std::optional<InputName> parse(std::string_view text);
    std::string text() const;  // the name again, as the keymap holds it
};

// A raw level change of one input, as a source reads it.
struct ButtonEdge {
    std::string input;  // "KEY_E", "gpio:17", "tty:e": what the keymap names
    bool pressed = false;
    double time = 0.0;  // seconds, the loop's monotonic clock
};

struct ButtonConfig {
    std::string input;  // an InputName's text
    std::optional<Action> press;  // fires on a press, or on release when there is a hold action
    std::optional<Action> hold;   // fires once held for holdTime
    double debounce = 0.020;      // a level counts once it has held this long (stabilisation);
                                  // the settings default it to 0 for evdev and terminal keys
    double holdTime = 1.0;
    double repeat = 0.0;          // > 0: the hold action repeats at this interval while held
};

class Buttons {
public:
    explicit Buttons(std::vector<ButtonConfig> configs);

    // Feeds a raw edge; edges of inputs not in the keymap are ignored. Times must not go back.
    void edge(const ButtonEdge& edge);
    // The actions due by `now`, in time order.
    std::vector<Action> advance(double now);
    // When advance() next has something to do (a debounce or hold timer), if ever.
    std::optional<double> nextDeadline() const;
    // Whether any configured input is `input` (sources use it to pick devices).
    bool knows(const std::string& input) const;
    // Time of the last accepted press (for attract mode); nullopt if none yet.
    std::optional<double> lastPress() const { return lastPress_; }

private:
    struct State {
        ButtonConfig config;
        bool raw = false;         // the last level read
        double rawSince = 0.0;    // when it last changed
        bool stable = false;      // the debounced level
        double pressedAt = 0.0;   // when the stable press began
        bool holdFired = false;
        double nextRepeat = 0.0;

        std::optional<double> transitionAt() const;  // when a differing raw level becomes stable
        std::optional<double> timerAt() const;       // when the hold or its next repeat fires
    };
    // Runs every transition and timer due by `until`, in time order, into due_.
    void settle(double until);

    std::vector<State> states_;
    std::optional<double> lastPress_;
    // Settled but not yet returned: edge() settles what fell due before it changes a raw
    // level, so a late advance() loses nothing.
    std::vector<std::pair<double, Action>> due_;
};

}  // namespace spheremap
