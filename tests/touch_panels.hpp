// Test support: touch panels of each kind as uinput devices describe them (protocol B
// with slots, protocol A, single-touch), for test_touch_source and vm_kms's touch player.
#pragma once

#include <string>
#include <vector>

#include <libevdev/libevdev.h>

namespace spheremap::testing {

inline input_absinfo axis(int minimum, int maximum, int resolution = 0)
{
    input_absinfo info{};
    info.minimum = minimum;
    info.maximum = maximum;
    info.resolution = resolution;
    return info;
}

struct AxisCode {
    unsigned code;
    input_absinfo info;
};

inline libevdev* describePanel(const std::string& name, const std::vector<AxisCode>& axes, bool touchKey, bool direct = true)
{
    libevdev* dev = libevdev_new();
    libevdev_set_name(dev, name.c_str());
    if (direct) libevdev_enable_property(dev, INPUT_PROP_DIRECT);
    for (const AxisCode& a : axes) libevdev_enable_event_code(dev, EV_ABS, a.code, &a.info);
    if (touchKey) libevdev_enable_event_code(dev, EV_KEY, BTN_TOUCH, nullptr);
    return dev;
}

// Protocol B: X from 100 to 2100 (not from 0: the range is the device's own), Y 0..1000,
// ten slots, TOUCH_MAJOR at 10 units a millimetre, a tool type.
inline libevdev* slotsPanel(const std::string& name, input_absinfo x = axis(100, 2100))
{
    return describePanel(name, {{ABS_MT_SLOT, axis(0, 9)}, {ABS_MT_TRACKING_ID, axis(0, 65535)}, {ABS_MT_POSITION_X, x},
                                {ABS_MT_POSITION_Y, axis(0, 1000)}, {ABS_MT_TOUCH_MAJOR, axis(0, 1000, 10)},
                                {ABS_MT_TOOL_TYPE, axis(0, MT_TOOL_MAX)}},
                         false);
}

// Protocol A: MT positions without slots or tracking ids, BTN_TOUCH.
inline libevdev* typeAPanel(const std::string& name)
{
    return describePanel(name, {{ABS_MT_POSITION_X, axis(0, 1000)}, {ABS_MT_POSITION_Y, axis(0, 1000)}, {ABS_MT_TOUCH_MAJOR, axis(0, 500, 10)}},
                         true);
}

// A resistive panel: ABS_X/ABS_Y and BTN_TOUCH.
inline libevdev* singleTouchPanel(const std::string& name)
{
    return describePanel(name, {{ABS_X, axis(0, 4000)}, {ABS_Y, axis(0, 3000)}}, true);
}

}  // namespace spheremap::testing
