// The input sources behind app/show/input.hpp: evdev keys (keyboards, keypads, gpio-keys),
// GPIO lines read directly (libgpiod), the terminal on stdin, and touch panels (evdev).
// Choosing which to open is the caller's business; each factory opens one and says what
// it found.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "errors.hpp"
#include "input.hpp"

namespace spheremap {

struct EvdevSettings {
    // Empty: every device that has at least one of the keys (docs/platform-notes.md, evdev: a gpio-keys
    // device has one or two, so "looks like a keyboard" would miss it). Otherwise device
    // names as evtest shows them ("gpio-keys") or paths (/dev/input/event3,
    // /dev/input/by-id/...).
    std::vector<std::string> devices;
    bool grab = false;  // EVIOCGRAB: no other reader (console, X) sees the keys
    // Said here rather than through the source's Warn (when set): "no device yet; waiting
    // for one" (a wait), and "reading DEVICE" for a device read as configured (news).
    Warn waiting = {};
    Warn news = {};
};

// Key names are Linux's ("KEY_E", "BTN_0"); an unknown one throws InputError. Edges carry
// the name as written. Devices that are not there yet are waited for (hotplug), so this
// only fails on bad names or when inotify is unavailable. nullptr when keyNames is empty.
std::unique_ptr<InputSource> openEvdevSource(const EvdevSettings& settings,
                                             const std::vector<std::string>& keyNames,
                                             const Warn& warn);

struct GpioSettings {
    std::string chip = "gpiochip0";  // name, label ("pinctrl-bcm2711"), path or number
    bool activeLow = true;           // buttons to ground with pull-ups: pressed reads low
    std::string bias = "pull-up";    // pull-up | pull-down | none | as-is
};

// Lines are offsets ("17") or line names ("GPIO17"); edges are named "gpio:" + what was
// written. Any problem (chip, line, busy, permission, bias) throws a one-line InputError.
// nullptr when lines is empty.
std::unique_ptr<InputSource> openGpioSource(const GpioSettings& settings,
                                            const std::vector<std::string>& lines,
                                            const Warn& warn);

// Keys typed on stdin, each a press and a release "tty:<lower-case char>" at once. Takes
// the terminal (no echo, no line buffering) until destroyed. nullptr when stdin is not a
// terminal, when we are in the background of one, or when keys is empty.
std::unique_ptr<InputSource> openTerminalSource(const std::vector<char>& keys, const Warn& warn);

struct TouchPanelSettings {
    // Empty: every evdev device that says INPUT_PROP_DIRECT and has ABS_MT_POSITION_X or
    // ABS_X with BTN_TOUCH. Otherwise names as evtest shows them, or paths.
    std::vector<std::string> devices;
    bool swapAxes = false, invertX = false, invertY = false;  // applied to the panel's fractions
    Warn waiting = {};  // "no touch panel yet; waiting for one"
    Warn news = {};     // "reading touch panel ..."
};

// Touch panels through libevdev: multitouch protocol B (slots), protocol A (through
// libmtdev) and single-touch (ABS_X/ABS_Y + BTN_TOUCH). Each report (SYN_REPORT) is one
// TouchFrame of every contact, in the panel's fractions; hotplugged like the keys.
std::unique_ptr<InputSource> openTouchSource(const TouchPanelSettings& settings, const Warn& warn);

struct Settings;
// The sources the keymap and [touch] need; one that fails is reported through warn and skipped.
std::vector<std::unique_ptr<InputSource>> openInputSources(const Settings& settings, const InputReports& reports);

}  // namespace spheremap
