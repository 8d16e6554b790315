// Keys from evdev devices (keyboards, USB keypads, gpio-keys), through libevdev. Devices
// are chosen by capability or by name/path, and come and go: input_devices.hpp finds them,
// follows hotplug and drops the ones that go (docs/platform-notes.md, evdev).
#include <algorithm>
#include <cstring>
#include <map>

#include <libevdev/libevdev.h>

#include "input_devices.hpp"
#include "inputs.hpp"

namespace spheremap {

namespace {

using KeyNames = std::map<int, std::vector<std::string>>;  // code -> the names it was configured as

bool hasAnyKey(libevdev* dev, const KeyNames& keys)
{
    return std::any_of(keys.begin(), keys.end(), [&](const auto& key) { return libevdev_has_event_code(dev, EV_KEY, key.first); });
}

// One device's keys as edges.
class KeyReader final : public EvdevReader {
public:
    KeyReader(const KeyNames& keys, libevdev* dev) : keys_(keys), dev_(dev) {}

    // A resync replays what changed as key events too: they are edges all the same.
    void event(const input_event& ev, bool, double now, InputEvents& events) override
    {
        if (ev.type != EV_KEY || (ev.value != 0 && ev.value != 1)) return;  // 2: autorepeat
        const auto found = keys_.find(ev.code);
        if (found == keys_.end()) return;
        for (const std::string& name : found->second) events.edges.push_back({name, ev.value == 1, now});
    }

    // A key held while the keypad is pulled out must not stay held (a hold action would
    // repeat forever): release what libevdev last saw down.
    void ending(double now, InputEvents& events) override
    {
        for (const auto& [code, names] : keys_)
            if (libevdev_get_event_value(dev_, EV_KEY, code) == 1)
                for (const std::string& name : names) events.edges.push_back({name, false, now});
    }

private:
    const KeyNames& keys_;
    libevdev* dev_;
};

EvdevChoice choiceOf(const EvdevSettings& settings, const KeyNames& keys)
{
    std::vector<std::string> what;
    for (const auto& [code, names] : keys) what.push_back(names.front());
    return {"evdev", "keypads", "input device", "input device has " + joinNames(what, "or"), settings.devices, settings.waiting};
}

class EvdevSource final : public InputSource, private EvdevClient {
public:
    EvdevSource(EvdevSettings settings, KeyNames keys, Warn warn)
        : settings_(std::move(settings)), keys_(std::move(keys)), warn_(std::move(warn)), devices_(choiceOf(settings_, keys_), *this, warn_)
    {
        devices_.start();
    }

    std::string name() const override { return "evdev"; }
    std::vector<int> pollFds() const override { return devices_.pollFds(); }
    void handleReadable(int fd, double now, InputEvents& events) override { devices_.handleReadable(fd, now, events); }

private:
    bool suits(libevdev* dev) const override { return hasAnyKey(dev, keys_); }

    std::unique_ptr<EvdevReader> read(const EvdevDevice& device) override
    {
        std::string note;
        bool problem = false;  // read as configured is news for the journal (info), not a problem
        if (!hasAnyKey(device.dev, keys_)) note = "; it has none of the configured keys", problem = true;
        if (settings_.grab) {
            const int rc = libevdev_grab(device.dev, LIBEVDEV_GRAB);
            note += rc == 0 ? ", grabbed" : std::string("; cannot grab it (") + std::strerror(-rc) + "), so other readers see its keys too";
            problem = problem || rc != 0;
        }
        const std::string line = "evdev: reading " + device.label + note;
        if (problem || !settings_.news) {
            if (warn_) warn_(line);
        } else {
            settings_.news(line);
        }
        return std::make_unique<KeyReader>(keys_, device.dev);
    }

    EvdevSettings settings_;
    KeyNames keys_;
    Warn warn_;
    EvdevDevices devices_;
};

}  // namespace

std::unique_ptr<InputSource> openEvdevSource(const EvdevSettings& settings,
                                             const std::vector<std::string>& keyNames,
                                             const Warn& warn)
{
    KeyNames keys;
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
