#include "kms_hotplug.hpp"

#include <cstring>

#include <libudev.h>
#include <unistd.h>

namespace spheremap {

void DrmHotplug::UdevUnref::operator()(udev* u) const { udev_unref(u); }
void DrmHotplug::MonitorUnref::operator()(udev_monitor* m) const { udev_monitor_unref(m); }

DrmHotplug::DrmHotplug()
{
    if (access("/run/udev/control", F_OK) != 0) return;  // no udev daemon: no events would come
    udev_.reset(udev_new());
    if (!udev_) return;
    monitor_.reset(udev_monitor_new_from_netlink(udev_.get(), "udev"));
    if (!monitor_) return;
    if (udev_monitor_filter_add_match_subsystem_devtype(monitor_.get(), "drm", nullptr) != 0 ||
        udev_monitor_enable_receiving(monitor_.get()) != 0)
        monitor_.reset();
}

int DrmHotplug::fd() const { return monitor_ ? udev_monitor_get_fd(monitor_.get()) : -1; }

DrmHotplug::Event DrmHotplug::receive()
{
    if (!monitor_) return Event::None;
    udev_device* device = udev_monitor_receive_device(monitor_.get());
    if (!device) return Event::None;
    Event event = Event::None;
    const char* action = udev_device_get_action(device);
    const char* hotplug = udev_device_get_property_value(device, "HOTPLUG");
    if (action && std::strcmp(action, "add") == 0) event = Event::CardAdded;
    else if (hotplug && std::strcmp(hotplug, "1") == 0) event = Event::Hotplug;
    udev_device_unref(device);
    return event;
}

}  // namespace spheremap
