// DRM hotplug events from udev: a cable plugged or pulled (change, HOTPLUG=1) and a card
// that appears (add). Without a running udev daemon (/run/udev/control absent: an
// initramfs, a container) nothing would ever arrive, so the monitor is left off and the
// caller re-probes on a timer instead.
#pragma once

#include <memory>
#include <string>

struct udev;
struct udev_monitor;

namespace spheremap {

class DrmHotplug {
public:
    enum class Event { None, Hotplug, CardAdded };

    DrmHotplug();
    bool active() const { return monitor_ != nullptr; }
    int fd() const;  // -1 when not active
    // Takes one event off the monitor (call when fd() is readable).
    Event receive();
    std::string describe() const { return active() ? "hotplug by udev" : "hotplug by re-probing every second"; }

private:
    struct UdevUnref {
        void operator()(udev* u) const;
    };
    struct MonitorUnref {
        void operator()(udev_monitor* m) const;
    };
    std::unique_ptr<udev, UdevUnref> udev_;
    std::unique_ptr<udev_monitor, MonitorUnref> monitor_;
};

}  // namespace spheremap
