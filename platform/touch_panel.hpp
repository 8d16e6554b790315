// One touch panel's events as TouchFrames (app/show/touch.hpp): multitouch protocol B
// (slots) as they come, protocol A through libmtdev (which makes it protocol B), single
// touch (ABS_X/ABS_Y + BTN_TOUCH, resistive panels) as one contact with id 0. Described
// from a libevdev (its axes and slots), then fed events: no device of its own, so every
// rule is tested on made-up events here as well as through uinput in vm_kms.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "input_devices.hpp"

struct mtdev;

namespace spheremap {

struct PanelAxis {
    int minimum = 0, maximum = 0;  // the device's absinfo
};

// A panel wired the wrong way round ([touch] swap_axes, invert_x, invert_y).
struct PanelOrientation {
    bool swapAxes = false, invertX = false, invertY = false;
};

// A position in the device's units as fractions of the panel (0..1, x right, y down): each
// axis over its own range (clamped), then swapped (swapAxes), then inverted.
glm::vec2 panelFraction(int x, int y, PanelAxis xAxis, PanelAxis yAxis, PanelOrientation orientation);

// Wider than this, a contact is a palm (or a forearm), not a finger.
constexpr int kPalmMillimetres = 25;

class TouchPanel final : public EvdevReader {
public:
    enum class Protocol { Slots, TypeA, SingleTouch };

    // What the device's capabilities make of it. nullptr, with `why` set ("its X axis runs
    // from 5 to 5"), when it is no touch panel this can read. `monotonic`: its events are
    // stamped with CLOCK_MONOTONIC (libevdev_set_clock_id took), so kernelTime can be set.
    static std::unique_ptr<TouchPanel> describe(libevdev* dev, PanelOrientation orientation, bool monotonic, std::string& why);
    ~TouchPanel() override;
    TouchPanel(const TouchPanel&) = delete;
    TouchPanel& operator=(const TouchPanel&) = delete;

    // Every SYN_REPORT appends one frame of every contact down to events.touches.
    void event(const input_event& ev, bool resync, double now, InputEvents& events) override;
    // Gone mid-drag: a frame with no contacts, so the gesture ends.
    void ending(double now, InputEvents& events) override;

    Protocol protocol() const { return protocol_; }
    std::string description() const;  // "multitouch, 10 slots", for the journal

private:
    struct Slot {
        int id = -1;  // the tracking id; -1: no contact
        int x = 0, y = 0, major = 0, tool = 0;
    };
    TouchPanel(Protocol protocol, PanelOrientation orientation, bool monotonic);
    bool startTypeA(libevdev* dev);
    void apply(const input_event& ev);
    void typeA(const input_event& ev, bool resync, double now, InputEvents& events);
    void drainTypeA();
    void frame(const input_event& report, double now, InputEvents& events);
    bool palm(const Slot& slot) const;

    Protocol protocol_;
    PanelOrientation orientation_;
    bool monotonic_;
    PanelAxis x_, y_;
    int majorPerMillimetre_ = 0;  // ABS_MT_TOUCH_MAJOR's resolution; 0: unknown
    bool hasTouchKey_ = false;
    bool touching_ = false;       // BTN_TOUCH, as last read
    std::vector<Slot> slots_;     // sized once: nothing is allocated per event
    int current_ = 0;             // the slot ABS_MT_* events are for
    bool shownContacts_ = false;  // the last frame had some
    mtdev* mtdev_ = nullptr;      // protocol A's converter
};

}  // namespace spheremap
