// The evdev devices one input source reads (input_evdev.cpp's keys, input_touch.cpp's
// touch panels), found and followed: chosen by capability or as configured (names as
// evtest shows them, or paths), hotplugged through inotify on /dev/input, dropped when a
// read says ENODEV (docs/platform-notes.md, evdev). What a device's events mean is the
// source's business: it gives each device it takes a reader of its own.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <linux/input.h>

#include "errors.hpp"
#include "input.hpp"

struct libevdev;

namespace spheremap {

struct EvdevDevice {
    std::string node;   // /dev/input/eventN
    std::string label;  // "\"gpio-keys\" (/dev/input/event3)"
    int fd = -1;
    libevdev* dev = nullptr;
};

// What a source makes of one device's events.
class EvdevReader {
public:
    virtual ~EvdevReader() = default;
    // Each event, in order. `resync`: after SYN_DROPPED, libevdev's account of the state
    // now, as changes against what was read before; it ends with a SYN_REPORT.
    virtual void event(const input_event& ev, bool resync, double now, InputEvents& events) = 0;
    // The device is going (unplugged, or unreadable): let go of what it held down.
    virtual void ending(double now, InputEvents& events) = 0;
};

// The source's side of the choice.
class EvdevClient {
public:
    virtual ~EvdevClient() = default;
    // Whether a device is the source's kind; asked only when no devices are configured.
    virtual bool suits(libevdev* dev) const = 0;
    // A device chosen (by capability or as configured) and open: its reader, or nullptr to
    // pass it over (the client says why).
    virtual std::unique_ptr<EvdevReader> read(const EvdevDevice& device) = 0;
};

// How the source's lines name what it looks for.
struct EvdevChoice {
    std::string source;        // each line starts with it: "evdev", "touch"
    std::string lookingFor;    // "keypads": "cannot watch /dev/input for keypads"
    std::string kind;          // "input device": "no input device 'x' yet"
    std::string byCapability;  // "input device has KEY_E": "no input device has KEY_E yet"
    std::vector<std::string> devices;  // configured names or paths; empty: by capability
    Warn waiting = {};                 // the "waiting for one" line, when set (else warn)
};

class EvdevDevices {
public:
    // Throws InputError when /dev/input cannot be watched (no inotify).
    EvdevDevices(EvdevChoice choice, EvdevClient& client, Warn warn);
    ~EvdevDevices();
    EvdevDevices(const EvdevDevices&) = delete;
    EvdevDevices& operator=(const EvdevDevices&) = delete;

    // The first look, once the client can answer (the end of the source's constructor):
    // opens what is there, says what is not.
    void start();
    std::vector<int> pollFds() const;  // inotify's, then each device's
    void handleReadable(int fd, double now, InputEvents& events);

private:
    struct Open {
        EvdevDevice device;
        std::unique_ptr<EvdevReader> reader;
    };
    enum class Opened { yes, notWanted, denied, gone };

    void say(const std::string& line) const;
    void addWatches();
    std::vector<std::string> eventNodes() const;
    bool isOpen(const std::string& node) const;
    void scan();
    bool wanted(libevdev* dev, const std::string& node) const;
    Opened tryOpen(const std::string& node);
    int readDevice(Open& open, double now, InputEvents& events);
    void drop(size_t index, double now, InputEvents& events, const std::string& why);
    void readNotify(double now, InputEvents& events);
    void nodeChanged(const std::string& node, uint32_t mask, double now, InputEvents& events);

    EvdevChoice choice_;
    EvdevClient& client_;
    Warn warn_;
    int notify_ = -1;
    std::set<std::string> wantedDirs_;
    std::map<int, std::string> watches_;  // inotify watch -> folder
    std::set<std::string> notWanted_;     // nodes opened and passed over
    std::vector<Open> devices_;
};

// "a", "a or b", "a, b and c".
std::string joinNames(const std::vector<std::string>& names, const std::string& last);

}  // namespace spheremap
