// EvdevDevices: finding evdev devices, following them through hotplug, reading them
// through libevdev (SYN_DROPPED resynced) and dropping the ones that go.
#include "input_devices.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

#include <dirent.h>
#include <fcntl.h>
#include <libevdev/libevdev.h>
#include <sys/inotify.h>
#include <unistd.h>

namespace spheremap {

namespace {

const std::string kInputDir = "/dev/input";
constexpr uint32_t kWatchMask = IN_CREATE | IN_ATTRIB | IN_DELETE | IN_MOVED_TO;

bool isEventNode(const std::string& name) { return name.rfind("event", 0) == 0; }

std::string canonical(const std::string& path)
{
    char resolved[PATH_MAX];
    return realpath(path.c_str(), resolved) ? std::string(resolved) : path;
}

std::string parentOf(const std::string& path)
{
    const auto slash = path.find_last_of('/');
    return slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
}

void close(EvdevDevice& device)
{
    libevdev_free(device.dev);  // frees only libevdev's state; a grab ends with the fd
    ::close(device.fd);
}

}  // namespace

std::string joinNames(const std::vector<std::string>& names, const std::string& last)
{
    std::string out;
    for (size_t i = 0; i < names.size(); ++i) {
        if (i > 0) out += i + 1 == names.size() ? " " + last + " " : ", ";
        out += names[i];
    }
    return out;
}

EvdevDevices::EvdevDevices(EvdevChoice choice, EvdevClient& client, Warn warn)
    : choice_(std::move(choice)), client_(client), warn_(std::move(warn))
{
    notify_ = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (notify_ < 0)
        throw InputError(choice_.source + ": cannot watch /dev/input for " + choice_.lookingFor + " (inotify: " + std::strerror(errno) + ")");
    // Where hotplug shows up: /dev/input, and the folders of configured paths
    // (/dev/input/by-id links appear after the node they point to).
    wantedDirs_.insert(kInputDir);
    for (const std::string& entry : choice_.devices)
        if (entry.starts_with("/")) wantedDirs_.insert(parentOf(entry));
    addWatches();
}

EvdevDevices::~EvdevDevices()
{
    for (Open& open : devices_) {
        open.reader.reset();  // before the device it reads
        close(open.device);
    }
    ::close(notify_);
}

void EvdevDevices::say(const std::string& line) const
{
    if (warn_) warn_(line);
}

std::vector<int> EvdevDevices::pollFds() const
{
    std::vector<int> fds{notify_};
    for (const Open& open : devices_) fds.push_back(open.device.fd);
    return fds;
}

void EvdevDevices::handleReadable(int fd, double now, InputEvents& events)
{
    if (fd == notify_) return readNotify(now, events);
    for (size_t i = 0; i < devices_.size(); ++i) {
        if (devices_[i].device.fd != fd) continue;
        const int rc = readDevice(devices_[i], now, events);
        if (rc != -EAGAIN) drop(i, now, events, rc == -ENODEV ? "was unplugged" : std::string("cannot be read (") + std::strerror(-rc) + "); dropped");
        return;
    }
}

// inotify_add_watch on a path already watched returns its existing descriptor, so this is
// safe to repeat. A folder that does not exist yet (no /dev/input before the first input
// driver loads) is waited for by watching its parent, until it exists.
void EvdevDevices::addWatches()
{
    std::map<int, std::string> watches;
    for (const std::string& dir : wantedDirs_) {
        std::string path = dir;
        int wd = inotify_add_watch(notify_, path.c_str(), kWatchMask);
        while (wd < 0 && errno == ENOENT && path != "/") {
            path = parentOf(path);
            wd = inotify_add_watch(notify_, path.c_str(), kWatchMask);
        }
        if (wd >= 0) watches[wd] = path;
    }
    for (const auto& [wd, path] : watches_)
        if (!watches.contains(wd)) inotify_rm_watch(notify_, wd);
    watches_ = std::move(watches);
}

std::vector<std::string> EvdevDevices::eventNodes() const
{
    std::vector<std::string> nodes;
    if (DIR* dir = opendir(kInputDir.c_str())) {
        while (const dirent* entry = readdir(dir))
            if (isEventNode(entry->d_name)) nodes.push_back(kInputDir + "/" + entry->d_name);
        closedir(dir);
    }
    // event2 before event10: the order the kernel made them.
    std::sort(nodes.begin(), nodes.end(), [](const std::string& a, const std::string& b) {
        return a.size() != b.size() ? a.size() < b.size() : a < b;
    });
    return nodes;
}

bool EvdevDevices::isOpen(const std::string& node) const
{
    return std::any_of(devices_.begin(), devices_.end(), [&](const Open& open) { return open.device.node == node; });
}

void EvdevDevices::start()
{
    std::vector<std::string> denied;
    for (const std::string& node : eventNodes())
        if (tryOpen(node) == Opened::denied) denied.push_back(node);
    if (!denied.empty())
        say(choice_.source + ": no permission to read " + joinNames(denied, "and") +
            "; add the user to the 'input' group (or SupplementaryGroups=input under systemd)");
    if (!devices_.empty()) return;
    std::string what = choice_.byCapability;
    if (!choice_.devices.empty()) {
        std::vector<std::string> names;
        for (const std::string& entry : choice_.devices) names.push_back(entry.starts_with("/") ? entry : "'" + entry + "'");
        what = choice_.kind + " " + joinNames(names, "or");
    }
    const std::string line = choice_.source + ": no " + what + " yet; waiting for one to be plugged in";
    if (choice_.waiting) choice_.waiting(line);
    else say(line);
}

void EvdevDevices::scan()
{
    for (const std::string& node : eventNodes())
        if (!isOpen(node) && !notWanted_.contains(node)) tryOpen(node);
}

bool EvdevDevices::wanted(libevdev* dev, const std::string& node) const
{
    if (choice_.devices.empty()) return client_.suits(dev);
    const char* name = libevdev_get_name(dev);
    for (const std::string& entry : choice_.devices) {
        if (entry.starts_with("/") ? canonical(entry) == node : entry == (name ? name : "")) return true;
    }
    return false;
}

EvdevDevices::Opened EvdevDevices::tryOpen(const std::string& node)
{
    const int fd = ::open(node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return errno == EACCES || errno == EPERM ? Opened::denied : Opened::gone;
    libevdev* dev = nullptr;
    if (libevdev_new_from_fd(fd, &dev) < 0 || !wanted(dev, node)) {
        if (dev) libevdev_free(dev);
        ::close(fd);
        notWanted_.insert(node);  // capabilities and names do not change while it exists
        return Opened::notWanted;
    }
    const char* name = libevdev_get_name(dev);
    EvdevDevice device{node, "\"" + std::string(name ? name : "") + "\" (" + node + ")", fd, dev};
    std::unique_ptr<EvdevReader> reader = client_.read(device);
    if (!reader) {
        close(device);
        notWanted_.insert(node);
        return Opened::notWanted;
    }
    devices_.push_back({std::move(device), std::move(reader)});
    return Opened::yes;
}

// Returns -EAGAIN once drained, or the error that ends this device.
int EvdevDevices::readDevice(Open& open, double now, InputEvents& events)
{
    unsigned flags = LIBEVDEV_READ_FLAG_NORMAL;
    for (;;) {
        input_event ev{};
        const int rc = libevdev_next_event(open.device.dev, flags, &ev);
        if (rc == LIBEVDEV_READ_STATUS_SYNC) {
            // The kernel's buffer overflowed (SYN_DROPPED). What follows in sync mode is the
            // state now, as changes against what was read: the reader replays it.
            if (flags == LIBEVDEV_READ_FLAG_NORMAL) flags = LIBEVDEV_READ_FLAG_SYNC;
            else open.reader->event(ev, true, now, events);
        } else if (rc == LIBEVDEV_READ_STATUS_SUCCESS) {
            open.reader->event(ev, false, now, events);
        } else if (rc == -EAGAIN && flags == LIBEVDEV_READ_FLAG_SYNC) {
            flags = LIBEVDEV_READ_FLAG_NORMAL;  // resynced; go on with what is queued
        } else if (rc != -EINTR) {
            return rc;
        }
    }
}

void EvdevDevices::drop(size_t index, double now, InputEvents& events, const std::string& why)
{
    Open& open = devices_[index];
    open.reader->ending(now, events);
    say(choice_.source + ": " + open.device.label + " " + why);
    open.reader.reset();
    close(open.device);
    devices_.erase(devices_.begin() + std::ptrdiff_t(index));
}

void EvdevDevices::readNotify(double now, InputEvents& events)
{
    alignas(inotify_event) char buffer[4096];
    bool rewatch = false, rescan = false;
    for (;;) {
        const ssize_t n = read(notify_, buffer, sizeof buffer);
        if (n <= 0) break;
        for (ssize_t at = 0; at < n;) {
            const auto* event = reinterpret_cast<const inotify_event*>(buffer + at);
            at += ssize_t(sizeof(inotify_event) + event->len);
            const auto watch = watches_.find(event->wd);
            if (event->mask & IN_Q_OVERFLOW) {
                notWanted_.clear();
                rescan = true;
            }
            if (watch == watches_.end()) continue;
            const std::string dir = watch->second;
            if (event->mask & IN_IGNORED) {  // the folder itself went away
                watches_.erase(watch);
                rewatch = true;
                continue;
            }
            const std::string name = event->len ? event->name : "";
            if (dir == kInputDir && isEventNode(name) && !(event->mask & IN_ISDIR)) {
                nodeChanged(kInputDir + "/" + name, event->mask, now, events);
            } else {
                // A folder came or went (by-id, or one we wait for), or a link in one
                // changed: watch what exists now and look again.
                rewatch = rewatch || !wantedDirs_.contains(dir) || (event->mask & IN_ISDIR);
                rescan = true;
            }
        }
    }
    if (rewatch) addWatches();
    if (rescan) {
        // A configured link may now point at a node we passed over.
        for (const std::string& entry : choice_.devices)
            if (entry.starts_with("/")) notWanted_.erase(canonical(entry));
        scan();
    }
}

void EvdevDevices::nodeChanged(const std::string& node, uint32_t mask, double now, InputEvents& events)
{
    if (mask & (IN_CREATE | IN_DELETE | IN_MOVED_TO)) notWanted_.erase(node);  // a new device, or none
    if (mask & IN_DELETE) {
        for (size_t i = 0; i < devices_.size(); ++i)
            if (devices_[i].device.node == node) return drop(i, now, events, "was unplugged");
        return;
    }
    // IN_CREATE comes before udev sets the node's owner and mode: opening may fail then,
    // and is retried on the IN_ATTRIB that follows.
    if (!isOpen(node) && !notWanted_.contains(node)) tryOpen(node);
}

}  // namespace spheremap
