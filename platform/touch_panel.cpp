// TouchPanel: one panel's protocol (B, A through mtdev, single touch) as contact frames.
#include "touch_panel.hpp"

#include <algorithm>

#include <libevdev/libevdev.h>
#include <mtdev-plumbing.h>
#include <mtdev.h>

namespace spheremap {

namespace {

// mtdev's own slot count for a protocol A panel (its DIM_FINGER): it hands out slot numbers
// below it, the lowest free first.
constexpr int kTypeASlots = 32;

float fraction(int value, PanelAxis axis)
{
    const double at = (double(value) - axis.minimum) / (double(axis.maximum) - axis.minimum);
    return float(std::clamp(at, 0.0, 1.0));
}

bool isReport(const input_event& ev) { return ev.type == EV_SYN && ev.code == SYN_REPORT; }

input_event synEvent(const input_event& like, int code)
{
    input_event ev = like;
    ev.type = EV_SYN;
    ev.code = uint16_t(code);
    ev.value = 0;
    return ev;
}

}  // namespace

glm::vec2 panelFraction(int x, int y, PanelAxis xAxis, PanelAxis yAxis, PanelOrientation orientation)
{
    glm::vec2 at(fraction(x, xAxis), fraction(y, yAxis));
    if (orientation.swapAxes) std::swap(at.x, at.y);
    if (orientation.invertX) at.x = 1.0f - at.x;
    if (orientation.invertY) at.y = 1.0f - at.y;
    return at;
}

std::unique_ptr<TouchPanel> TouchPanel::describe(libevdev* dev, PanelOrientation orientation, bool monotonic, std::string& why)
{
    const auto has = [&](unsigned type, unsigned code) { return libevdev_has_event_code(dev, type, code) == 1; };
    const bool multitouch = has(EV_ABS, ABS_MT_POSITION_X) && has(EV_ABS, ABS_MT_POSITION_Y);
    if (!multitouch && !(has(EV_ABS, ABS_X) && has(EV_ABS, ABS_Y) && has(EV_KEY, BTN_TOUCH))) {
        why = "it has neither ABS_MT_POSITION_X/Y nor ABS_X/ABS_Y with BTN_TOUCH";
        return nullptr;
    }
    PanelAxis axes[2];
    const unsigned codes[2] = {multitouch ? unsigned(ABS_MT_POSITION_X) : ABS_X, multitouch ? unsigned(ABS_MT_POSITION_Y) : ABS_Y};
    for (int i = 0; i < 2; ++i) {
        axes[i] = {libevdev_get_abs_minimum(dev, codes[i]), libevdev_get_abs_maximum(dev, codes[i])};
        if (axes[i].maximum <= axes[i].minimum) {
            why = std::string("its ") + "XY"[i] + " axis runs from " + std::to_string(axes[i].minimum) + " to " + std::to_string(axes[i].maximum);
            return nullptr;
        }
    }
    const Protocol protocol = !multitouch ? Protocol::SingleTouch : has(EV_ABS, ABS_MT_SLOT) ? Protocol::Slots : Protocol::TypeA;
    std::unique_ptr<TouchPanel> panel(new TouchPanel(protocol, orientation, monotonic));
    panel->x_ = axes[0], panel->y_ = axes[1];
    panel->hasTouchKey_ = has(EV_KEY, BTN_TOUCH);
    panel->touching_ = libevdev_get_event_value(dev, EV_KEY, BTN_TOUCH) == 1;
    if (has(EV_ABS, ABS_MT_TOUCH_MAJOR)) panel->majorPerMillimetre_ = libevdev_get_abs_resolution(dev, ABS_MT_TOUCH_MAJOR);
    switch (protocol) {
    case Protocol::Slots: {
        const int slots = libevdev_get_num_slots(dev);
        if (slots <= 0) {
            why = "it has ABS_MT_SLOT but libevdev finds no slots";
            return nullptr;
        }
        // Fingers already down when it is opened: libevdev read their slots.
        panel->slots_.resize(size_t(slots));
        for (int s = 0; s < slots; ++s)
            panel->slots_[size_t(s)] = {libevdev_get_slot_value(dev, unsigned(s), ABS_MT_TRACKING_ID),
                                        libevdev_get_slot_value(dev, unsigned(s), ABS_MT_POSITION_X),
                                        libevdev_get_slot_value(dev, unsigned(s), ABS_MT_POSITION_Y),
                                        libevdev_get_slot_value(dev, unsigned(s), ABS_MT_TOUCH_MAJOR),
                                        libevdev_get_slot_value(dev, unsigned(s), ABS_MT_TOOL_TYPE)};
        panel->current_ = std::max(0, libevdev_get_current_slot(dev));
        break;
    }
    case Protocol::TypeA:
        panel->slots_.resize(kTypeASlots);
        if (!panel->startTypeA(dev)) {
            why = "libmtdev cannot take its protocol A contacts (out of memory?)";
            return nullptr;
        }
        break;
    case Protocol::SingleTouch:
        panel->slots_.resize(1);
        panel->slots_[0] = {panel->touching_ ? 0 : -1, libevdev_get_event_value(dev, EV_ABS, ABS_X), libevdev_get_event_value(dev, EV_ABS, ABS_Y)};
        break;
    }
    return panel;
}

TouchPanel::TouchPanel(Protocol protocol, PanelOrientation orientation, bool monotonic)
    : protocol_(protocol), orientation_(orientation), monotonic_(monotonic)
{
}

TouchPanel::~TouchPanel()
{
    if (mtdev_) mtdev_close_delete(mtdev_);
}

// mtdev is told the axes the way mtdev_configure would read them from the device, but from
// libevdev (so it needs no device), and without the smoothing mtdev adds of its own where
// the device says no fuzz: what the panel reports is what the gestures get, as for protocol B.
bool TouchPanel::startTypeA(libevdev* dev)
{
    mtdev_ = mtdev_new();
    if (!mtdev_ || mtdev_init(mtdev_) != 0) return false;
    for (int code = ABS_MT_TOUCH_MAJOR; code <= ABS_MT_TOOL_Y; ++code) {
        if (!libevdev_has_event_code(dev, EV_ABS, unsigned(code))) continue;
        mtdev_set_mt_event(mtdev_, code, 1);
        mtdev_set_abs_minimum(mtdev_, code, libevdev_get_abs_minimum(dev, unsigned(code)));
        mtdev_set_abs_maximum(mtdev_, code, libevdev_get_abs_maximum(dev, unsigned(code)));
        mtdev_set_abs_fuzz(mtdev_, code, libevdev_get_abs_fuzz(dev, unsigned(code)));
        mtdev_set_abs_resolution(mtdev_, code, libevdev_get_abs_resolution(dev, unsigned(code)));
    }
    if (!mtdev_has_mt_event(mtdev_, ABS_MT_TRACKING_ID)) {  // mtdev makes the ids
        mtdev_set_abs_minimum(mtdev_, ABS_MT_TRACKING_ID, MT_ID_MIN);
        mtdev_set_abs_maximum(mtdev_, ABS_MT_TRACKING_ID, MT_ID_MAX);
    }
    return true;
}

std::string TouchPanel::description() const
{
    switch (protocol_) {
    case Protocol::Slots: return "multitouch, " + std::to_string(slots_.size()) + " slots";
    case Protocol::TypeA: return "multitouch protocol A, through libmtdev";
    case Protocol::SingleTouch: return "single touch";
    }
    return "";
}

void TouchPanel::event(const input_event& ev, bool resync, double now, InputEvents& events)
{
    if (protocol_ == Protocol::TypeA) return typeA(ev, resync, now, events);
    // A resync (protocol B, single touch) is the same kind of events, the state's changes.
    apply(ev);
    if (isReport(ev)) frame(ev, now, events);
}

// One protocol B event (the panel's own, or mtdev's), or single touch's.
void TouchPanel::apply(const input_event& ev)
{
    if (ev.type == EV_KEY && ev.code == BTN_TOUCH) {
        touching_ = ev.value != 0;
        if (protocol_ == Protocol::SingleTouch) slots_[0].id = touching_ ? 0 : -1;
        return;
    }
    if (ev.type != EV_ABS) return;
    if (protocol_ == Protocol::SingleTouch) {
        if (ev.code == ABS_X) slots_[0].x = ev.value;
        if (ev.code == ABS_Y) slots_[0].y = ev.value;
        return;
    }
    if (ev.code == ABS_MT_SLOT) {
        current_ = ev.value;
        return;
    }
    if (current_ < 0 || size_t(current_) >= slots_.size()) return;  // a slot the panel did not declare
    Slot& slot = slots_[size_t(current_)];
    switch (ev.code) {
    case ABS_MT_TRACKING_ID: slot.id = ev.value < 0 ? -1 : ev.value; break;
    case ABS_MT_POSITION_X: slot.x = ev.value; break;
    case ABS_MT_POSITION_Y: slot.y = ev.value; break;
    case ABS_MT_TOUCH_MAJOR: slot.major = ev.value; break;
    case ABS_MT_TOOL_TYPE: slot.tool = ev.value; break;
    default: break;
    }
}

void TouchPanel::typeA(const input_event& ev, bool resync, double now, InputEvents& events)
{
    if (ev.type == EV_KEY && ev.code == BTN_TOUCH) touching_ = ev.value != 0;
    if (resync) {
        // libevdev keeps no state of protocol A's contacts: its replay is of keys and the
        // single axes only. Lifted meanwhile (BTN_TOUCH 0, or no BTN_TOUCH to say): an empty
        // report ends every contact. Still down: the panel's next report has them all.
        if (!isReport(ev)) return;
        if (!touching_ || !hasTouchKey_) {
            const input_event none = synEvent(ev, SYN_MT_REPORT);
            mtdev_put_event(mtdev_, &none);
            mtdev_put_event(mtdev_, &ev);
            drainTypeA();
        }
        return frame(ev, now, events);
    }
    mtdev_put_event(mtdev_, &ev);
    if (!isReport(ev)) return;
    drainTypeA();
    frame(ev, now, events);
}

void TouchPanel::drainTypeA()
{
    while (!mtdev_empty(mtdev_)) {
        input_event out{};
        mtdev_get_event(mtdev_, &out);
        apply(out);
    }
}

bool TouchPanel::palm(const Slot& slot) const
{
    return slot.tool == MT_TOOL_PALM || (majorPerMillimetre_ > 0 && slot.major > kPalmMillimetres * majorPerMillimetre_);
}

void TouchPanel::frame(const input_event& report, double now, InputEvents& events)
{
    TouchFrame out;
    out.time = now;
    if (monotonic_) out.kernelTime = double(report.input_event_sec) + double(report.input_event_usec) * 1e-6;
    for (const Slot& slot : slots_)
        if (slot.id >= 0) out.add({slot.id, panelFraction(slot.x, slot.y, x_, y_, orientation_), palm(slot)});
    shownContacts_ = out.count > 0;
    events.touches.push_back(out);
}

void TouchPanel::ending(double now, InputEvents& events)
{
    for (Slot& slot : slots_) slot.id = -1;
    if (!shownContacts_) return;
    TouchFrame lifted;  // no contacts; kernelTime 0: no event said when
    lifted.time = now;
    shownContacts_ = false;
    events.touches.push_back(lifted);
}

}  // namespace spheremap
