// Touch panels through libevdev: chosen by capability (INPUT_PROP_DIRECT, with multitouch
// or single-touch axes) or as configured, hotplugged like the keys (input_devices.hpp); each
// panel's events become TouchFrames in touch_panel.cpp.
#include <ctime>

#include <libevdev/libevdev.h>

#include "input_devices.hpp"
#include "inputs.hpp"
#include "touch_panel.hpp"

namespace spheremap {

namespace {

bool hasTouchAxes(libevdev* dev)
{
    const auto has = [&](unsigned type, unsigned code) { return libevdev_has_event_code(dev, type, code) == 1; };
    return (has(EV_ABS, ABS_MT_POSITION_X) && has(EV_ABS, ABS_MT_POSITION_Y)) ||
           (has(EV_ABS, ABS_X) && has(EV_ABS, ABS_Y) && has(EV_KEY, BTN_TOUCH));
}

class TouchSource final : public InputSource, private EvdevClient {
public:
    TouchSource(TouchPanelSettings settings, Warn warn)
        : settings_(std::move(settings)), warn_(std::move(warn)),
          devices_({"touch", "touch panels", "touch panel", "touch panel", settings_.devices, settings_.waiting}, *this, warn_)
    {
        devices_.start();
    }

    std::string name() const override { return "touch"; }
    std::vector<int> pollFds() const override { return devices_.pollFds(); }
    void handleReadable(int fd, double now, InputEvents& events) override { devices_.handleReadable(fd, now, events); }

private:
    void say(const std::string& line) const
    {
        if (warn_) warn_(line);
    }

    // A touchpad has the axes too, but moves a pointer: a panel is on the screen (DIRECT).
    bool suits(libevdev* dev) const override { return libevdev_has_property(dev, INPUT_PROP_DIRECT) == 1 && hasTouchAxes(dev); }

    std::unique_ptr<EvdevReader> read(const EvdevDevice& device) override
    {
        // kernelTime is the loop's clock's kind: the latency from the panel to the screen.
        const bool monotonic = libevdev_set_clock_id(device.dev, CLOCK_MONOTONIC) == 0;
        std::string why;
        auto panel = TouchPanel::describe(device.dev, {settings_.swapAxes, settings_.invertX, settings_.invertY}, monotonic, why);
        if (!panel) {
            const std::string advice = hasTouchAxes(device.dev) ? "a fault of its driver or firmware; `evtest` shows its axes"
                                                                : "is it the one meant in [touch] devices? `evtest` lists its axes";
            say("touch: " + device.label + ": " + why + "; not used as a touch panel (" + advice + ")");
            return nullptr;
        }
        const std::string line = "touch: reading touch panel " + device.label + ": " + panel->description();
        if (libevdev_has_property(device.dev, INPUT_PROP_DIRECT) != 1) {
            // Configured by name or path: taken, but a touchpad's fractions are not the screen's.
            say(line + "; it does not say it is on a screen (INPUT_PROP_DIRECT): a touchpad? read as a panel all the same");
        } else if (settings_.news) {
            settings_.news(line);
        } else {
            say(line);
        }
        return panel;
    }

    TouchPanelSettings settings_;
    Warn warn_;
    EvdevDevices devices_;
};

}  // namespace

std::unique_ptr<InputSource> openTouchSource(const TouchPanelSettings& settings, const Warn& warn)
{
    return std::make_unique<TouchSource>(settings, warn);
}

}  // namespace spheremap
