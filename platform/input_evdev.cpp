// Keys from evdev devices (keyboards, USB keypads, gpio-keys), through libevdev. Devices
// are chosen by capability or by name/path, and come and go: /dev/input is watched with
// inotify, and a device whose read says ENODEV is dropped (docs/platform-notes.md, evdev).
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>

#include <dirent.h>
#include <fcntl.h>
#include <libevdev/libevdev.h>
#include <sys/inotify.h>
#include <unistd.h>

#include "inputs.hpp"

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

std::string joinNames(const std::vector<std::string>& names, const std::string& last)
{
    std::string out;
    for (size_t i = 0; i < names.size(); ++i) {
        if (i > 0) out += i + 1 == names.size() ? " " + last + " " : ", ";
        out += names[i];
    }
    return out;
}

struct Device {
    std::string node;   // /dev/input/eventN
    std::string label;  // "\"gpio-keys\" (/dev/input/event3)"
    int fd = -1;
    libevdev* dev = nullptr;
};

enum class Opened { yes, notWanted, denied, gone };

class EvdevSource final : public InputSource {
public:
    EvdevSource(EvdevSettings settings, std::map<int, std::vector<std::string>> keys, Warn warn)
        : settings_(std::move(settings)), keys_(std::move(keys)), warn_(std::move(warn))
    {
        notify_ = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
        if (notify_ < 0) throw InputError(std::string("evdev: cannot watch /dev/input for keypads (inotify: ") + std::strerror(errno) + ")");
        // Where hotplug shows up: /dev/input, and the folders of configured paths
        // (/dev/input/by-id links appear after the node they point to).
        wantedDirs_.insert(kInputDir);
        for (const std::string& entry : settings_.devices)
            if (entry.starts_with("/")) wantedDirs_.insert(parentOf(entry));
        addWatches();
        startupScan();
    }

    ~EvdevSource() override
    {
        for (Device& device : devices_) close(device);
        ::close(notify_);
    }
    EvdevSource(const EvdevSource&) = delete;
    EvdevSource& operator=(const EvdevSource&) = delete;

    std::string name() const override { return "evdev"; }

    std::vector<int> pollFds() const override
    {
        std::vector<int> fds{notify_};
        for (const Device& device : devices_) fds.push_back(device.fd);
        return fds;
    }

    void handleReadable(int fd, double now, std::vector<ButtonEdge>& edges) override
    {
        if (fd == notify_) return readNotify(now, edges);
        for (size_t i = 0; i < devices_.size(); ++i) {
            if (devices_[i].fd != fd) continue;
            const int rc = readDevice(devices_[i], now, edges);
            if (rc != -EAGAIN) drop(i, now, edges, rc == -ENODEV ? "was unplugged" : std::string("cannot be read (") + std::strerror(-rc) + "); dropped");
            return;
        }
    }

private:
    void say(const std::string& line) const
    {
        if (warn_) warn_(line);
    }
    void sayWaiting(const std::string& line) const
    {
        if (settings_.waiting) settings_.waiting(line);
        else say(line);
    }

    // inotify_add_watch on a path already watched returns its existing descriptor, so
    // this is safe to repeat. A folder that does not exist yet (no /dev/input before the
    // first input driver loads) is waited for by watching its parent, until it exists.
    void addWatches()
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

    std::vector<std::string> eventNodes() const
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

    bool isOpen(const std::string& node) const
    {
        return std::any_of(devices_.begin(), devices_.end(), [&](const Device& d) { return d.node == node; });
    }

    void startupScan()
    {
        std::vector<std::string> denied;
        for (const std::string& node : eventNodes())
            if (tryOpen(node) == Opened::denied) denied.push_back(node);
        if (!denied.empty())
            say("evdev: no permission to read " + joinNames(denied, "and") +
                "; add the user to the 'input' group (or SupplementaryGroups=input under systemd)");
        if (!devices_.empty()) return;
        std::vector<std::string> what;
        if (settings_.devices.empty()) {
            for (const auto& [code, names] : keys_) what.push_back(names.front());
            sayWaiting("evdev: no input device has " + joinNames(what, "or") + " yet; waiting for one to be plugged in");
        } else {
            for (const std::string& entry : settings_.devices) what.push_back(entry.starts_with("/") ? entry : "'" + entry + "'");
            sayWaiting("evdev: no input device " + joinNames(what, "or") + " yet; waiting for one to be plugged in");
        }
    }

    void scan()
    {
        for (const std::string& node : eventNodes())
            if (!isOpen(node) && !notWanted_.contains(node)) tryOpen(node);
    }

    bool hasAnyKey(libevdev* dev) const
    {
        return std::any_of(keys_.begin(), keys_.end(), [&](const auto& key) { return libevdev_has_event_code(dev, EV_KEY, key.first); });
    }

    bool wanted(libevdev* dev, const std::string& node) const
    {
        if (settings_.devices.empty()) return hasAnyKey(dev);
        const char* name = libevdev_get_name(dev);
        for (const std::string& entry : settings_.devices) {
            if (entry.starts_with("/") ? canonical(entry) == node : entry == (name ? name : "")) return true;
        }
        return false;
    }

    Opened tryOpen(const std::string& node)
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
        Device device{node, "\"" + std::string(libevdev_get_name(dev) ? libevdev_get_name(dev) : "") + "\" (" + node + ")", fd, dev};
        std::string note;
        bool problem = false;  // read as configured is news for the journal (info), not a problem
        if (!hasAnyKey(dev)) note = "; it has none of the configured keys", problem = true;
        if (settings_.grab) {
            const int rc = libevdev_grab(dev, LIBEVDEV_GRAB);
            note += rc == 0 ? ", grabbed" : std::string("; cannot grab it (") + std::strerror(-rc) + "), so other readers see its keys too";
            problem = problem || rc != 0;
        }
        if (problem || !settings_.news) say("evdev: reading " + device.label + note);
        else settings_.news("evdev: reading " + device.label + note);
        devices_.push_back(device);
        return Opened::yes;
    }

    // Returns -EAGAIN once drained, or the error that ends this device.
    int readDevice(Device& device, double now, std::vector<ButtonEdge>& edges)
    {
        unsigned flags = LIBEVDEV_READ_FLAG_NORMAL;
        for (;;) {
            input_event ev{};
            const int rc = libevdev_next_event(device.dev, flags, &ev);
            if (rc == LIBEVDEV_READ_STATUS_SYNC) {
                // The kernel's buffer overflowed (SYN_DROPPED). What follows in sync mode
                // is the state now, as changes against what we saw: replay it as edges.
                if (flags == LIBEVDEV_READ_FLAG_NORMAL) flags = LIBEVDEV_READ_FLAG_SYNC;
                else key(ev, now, edges);
            } else if (rc == LIBEVDEV_READ_STATUS_SUCCESS) {
                key(ev, now, edges);
            } else if (rc == -EAGAIN && flags == LIBEVDEV_READ_FLAG_SYNC) {
                flags = LIBEVDEV_READ_FLAG_NORMAL;  // resynced; go on with what is queued
            } else if (rc != -EINTR) {
                return rc;
            }
        }
    }

    void key(const input_event& ev, double now, std::vector<ButtonEdge>& edges) const
    {
        if (ev.type != EV_KEY || (ev.value != 0 && ev.value != 1)) return;  // 2: autorepeat
        const auto found = keys_.find(ev.code);
        if (found == keys_.end()) return;
        for (const std::string& name : found->second) edges.push_back({name, ev.value == 1, now});
    }

    void drop(size_t index, double now, std::vector<ButtonEdge>& edges, const std::string& why)
    {
        Device& device = devices_[index];
        // A key held while the keypad is pulled out must not stay held (a hold action
        // would repeat forever): release what libevdev last saw down.
        for (const auto& [code, names] : keys_)
            if (libevdev_get_event_value(device.dev, EV_KEY, code) == 1)
                for (const std::string& name : names) edges.push_back({name, false, now});
        say("evdev: " + device.label + " " + why);
        close(device);
        devices_.erase(devices_.begin() + std::ptrdiff_t(index));
    }

    static void close(Device& device)
    {
        libevdev_free(device.dev);  // frees only libevdev's state; a grab ends with the fd
        ::close(device.fd);
    }

    void readNotify(double now, std::vector<ButtonEdge>& edges)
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
                    nodeChanged(kInputDir + "/" + name, event->mask, now, edges);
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
            for (const std::string& entry : settings_.devices)
                if (entry.starts_with("/")) notWanted_.erase(canonical(entry));
            scan();
        }
    }

    void nodeChanged(const std::string& node, uint32_t mask, double now, std::vector<ButtonEdge>& edges)
    {
        if (mask & (IN_CREATE | IN_DELETE | IN_MOVED_TO)) notWanted_.erase(node);  // a new device, or none
        if (mask & IN_DELETE) {
            for (size_t i = 0; i < devices_.size(); ++i)
                if (devices_[i].node == node) return drop(i, now, edges, "was unplugged");
            return;
        }
        // IN_CREATE comes before udev sets the node's owner and mode: opening may fail
        // then, and is retried on the IN_ATTRIB that follows.
        if (!isOpen(node) && !notWanted_.contains(node)) tryOpen(node);
    }

    EvdevSettings settings_;
    std::map<int, std::vector<std::string>> keys_;  // code -> the names it was configured as
    Warn warn_;
    int notify_ = -1;
    std::set<std::string> wantedDirs_;
    std::map<int, std::string> watches_;  // inotify watch -> folder
    std::set<std::string> notWanted_;     // nodes opened and passed over
    std::vector<Device> devices_;
};

}  // namespace

std::unique_ptr<InputSource> openEvdevSource(const EvdevSettings& settings,
                                             const std::vector<std::string>& keyNames,
                                             const Warn& warn)
{
    std::map<int, std::vector<std::string>> keys;
    for (const std::string& name : keyNames) {
        const int code = libevdev_event_code_from_name(EV_KEY, name.c_str());
        if (code < 0)
            throw InputError("unknown key name '" + name + "' (use Linux names like KEY_E or BTN_0; `evtest` lists a device's keys)");
        auto& names = keys[code];
        if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    if (keys.empty()) return nullptr;
    return std::make_unique<EvdevSource>(settings, std::move(keys), warn);
}

}  // namespace spheremap
