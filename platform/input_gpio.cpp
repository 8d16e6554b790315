// Buttons wired straight to GPIO lines, read as both-edge events through libgpiod. Every
// way this goes wrong on a Raspberry Pi (FACTS.md §6: the chip's name moved between
// kernels, a driver holds the line, no permission) ends in one line that says what to do.
#include <algorithm>
#include <cerrno>
#include <cstring>

#include <dirent.h>
#include <fcntl.h>
#include <gpiod.h>
#include <unistd.h>

#include "inputs.hpp"

namespace spheremap {

namespace {

constexpr const char* kConsumer = "spheremap";  // what gpioinfo shows as the holder

bool isNumber(const std::string& text)
{
    return !text.empty() && text.size() <= 9 && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string permissionHint(const std::string& what)
{
    return "no permission to open " + what + "; add the user to the 'gpio' group (or a udev rule giving access to /dev/gpiochip*), then log in again";
}

// --- libgpiod 1.x -----------------------------------------------------------------------
// Everything below up to the source itself is the 1.x API (Debian 12: 1.6.3, kernel uAPI
// v1, no kernel debounce). A 2.x version (Debian 13: 2.2) would be a second copy of this
// block behind `#if` on a version macro set from pkg-config's GPIOD_VERSION in CMake:
// gpiod_chip_open(path) only (so resolve names, labels and numbers to a path with
// listChips()), gpiod_chip_get_line_offset_from_name, one gpiod_chip_request_lines with
// gpiod_line_settings (edge both, active-low, bias, debounce period), events read with
// gpiod_line_request_read_edge_events into a gpiod_edge_event_buffer, and the holder of a
// busy line from gpiod_chip_get_line_info + gpiod_line_info_get_consumer.

struct ChipInfo {
    std::string name;   // gpiochip0
    std::string label;  // pinctrl-bcm2711, or why it could not be opened
    unsigned lines = 0;
    bool denied = false;
};

std::vector<ChipInfo> listChips()
{
    std::vector<std::string> names;
    if (DIR* dir = opendir("/dev")) {
        while (const dirent* entry = readdir(dir))
            if (std::strncmp(entry->d_name, "gpiochip", 8) == 0) names.push_back(entry->d_name);
        closedir(dir);
    }
    std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
        return a.size() != b.size() ? a.size() < b.size() : a < b;  // gpiochip2 before gpiochip10
    });
    std::vector<ChipInfo> chips;
    for (const std::string& name : names) {
        ChipInfo info{name, "", 0, false};
        if (gpiod_chip* chip = gpiod_chip_open(("/dev/" + name).c_str())) {
            info.label = gpiod_chip_label(chip);
            info.lines = gpiod_chip_num_lines(chip);
            gpiod_chip_close(chip);
        } else {
            info.denied = errno == EACCES || errno == EPERM;
            info.label = info.denied ? "no permission" : std::strerror(errno);
        }
        chips.push_back(info);
    }
    return chips;
}

std::string missingChip(const std::string& wanted)
{
    const std::vector<ChipInfo> chips = listChips();
    if (chips.empty())
        return "GPIO chip '" + wanted + "' not found: there are no GPIO chips under /dev (not the board you meant, or its GPIO driver is not loaded)";
    std::string list, deniedList;
    bool denied = false, allDenied = true;
    for (const ChipInfo& chip : chips) {
        list += (list.empty() ? "" : ", ") + chip.name + " [" + chip.label + (chip.lines ? ", " + std::to_string(chip.lines) + " lines" : "") + "]";
        if (chip.denied) deniedList += (deniedList.empty() ? "" : ", ") + chip.name;
        denied = denied || chip.denied;
        allDenied = allDenied && chip.denied;
    }
    // Every chip refused us: the chip asked for may well be one of them (a label cannot
    // be read without opening), so lead with what to do about permission.
    if (allDenied) return "GPIO chip '" + wanted + "': " + permissionHint(deniedList);
    std::string message = "GPIO chip '" + wanted + "' not found; chips here: " + list + "; name one by name, label, path or number";
    if (denied) message += " (some could not be opened: add the user to the 'gpio' group)";
    return message;
}

struct ChipDeleter {
    void operator()(gpiod_chip* chip) const { gpiod_chip_close(chip); }  // releases its lines
};
using Chip = std::unique_ptr<gpiod_chip, ChipDeleter>;

Chip openChip(const std::string& wanted)
{
    // _lookup tries a number, then a label, then a name under /dev, then a path.
    gpiod_chip* chip = gpiod_chip_open_lookup(wanted.c_str());
    if (chip) return Chip(chip);
    if (errno == EACCES || errno == EPERM) throw InputError("GPIO chip '" + wanted + "': " + permissionHint("it"));
    throw InputError(missingChip(wanted));
}

std::string chipName(gpiod_chip* chip)
{
    return std::string(gpiod_chip_name(chip)) + " [" + gpiod_chip_label(chip) + "]";
}

gpiod_line* findLine(gpiod_chip* chip, const std::string& spec)
{
    const unsigned count = gpiod_chip_num_lines(chip);
    const std::string range = count ? " (offsets 0-" + std::to_string(count - 1) + ")" : "";
    if (isNumber(spec)) {
        const unsigned long offset = std::stoul(spec);
        if (offset >= count)
            throw InputError("GPIO line " + spec + " is not on " + chipName(chip) + ", which has " + std::to_string(count) + " lines" + range);
        if (gpiod_line* line = gpiod_chip_get_line(chip, unsigned(offset))) return line;
        throw InputError("GPIO line " + spec + " on " + chipName(chip) + ": cannot read its info (" + std::strerror(errno) + ")");
    }
    if (gpiod_line* line = gpiod_chip_find_line(chip, spec.c_str())) return line;
    if (errno != ENOENT)
        throw InputError("GPIO line '" + spec + "' on " + chipName(chip) + ": cannot read line info (" + std::strerror(errno) + ")");
    throw InputError("GPIO line '" + spec + "' not found on " + chipName(chip) + ", which has " + std::to_string(count) +
                     " lines" + range + "; give an offset or a name as `gpioinfo " + gpiod_chip_name(chip) + "` shows it");
}

int requestFlags(const GpioSettings& settings)
{
    int flags = settings.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    if (settings.bias == "pull-up") return flags | GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP;
    if (settings.bias == "pull-down") return flags | GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
    if (settings.bias == "none") return flags | GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE;
    if (settings.bias == "as-is") return flags;
    throw InputError("unknown GPIO bias '" + settings.bias + "' (use pull-up, pull-down, none or as-is)");
}

// Both-edge events; returns the event fd, made non-blocking so a read after a hang-up
// (the chip went away) cannot stall the loop.
int requestEdges(gpiod_line* line, const std::string& what, const GpioSettings& settings)
{
    if (gpiod_line_request_both_edges_events_flags(line, kConsumer, requestFlags(settings)) == 0) {
        const int fd = gpiod_line_event_get_fd(line);
        fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
        return fd;
    }
    const int error = errno;
    switch (error) {
    case EBUSY: {
        gpiod_line_update(line);  // the holder as the kernel has it now
        const char* holder = gpiod_line_consumer(line);
        throw InputError(what + " is busy: held by " + (holder ? "'" + std::string(holder) + "'" : "an unnamed consumer") +
                         " (a kernel driver such as gpio-keys from an overlay, or another program); free it or pick another line (`gpioinfo " +
                         gpiod_chip_name(gpiod_line_get_chip(line)) + "` shows the holders)");
    }
    case EACCES:
    case EPERM:
        throw InputError(what + ": " + permissionHint("it"));
    case ENODEV:
    case ENXIO:
        throw InputError(what + " cannot report edges (the chip gives it no interrupt); pick another line");
    case EINVAL:
        if (settings.bias != "as-is")
            throw InputError(what + ": the kernel refused the request (" + std::strerror(error) + "); bias needs Linux 5.5 or later: try bias = \"as-is\"");
        [[fallthrough]];
    default:
        throw InputError(what + ": cannot watch it for edges (" + std::strerror(error) + ")");
    }
}

// --- the source -------------------------------------------------------------------------

struct Line {
    std::string input;  // "gpio:17"
    gpiod_line* line = nullptr;
    int fd = -1;        // -1 once it failed
    bool pressed = false;
};

class GpioSource final : public InputSource {
public:
    GpioSource(Chip chip, Warn warn) : chip_(std::move(chip)), warn_(std::move(warn)) {}

    std::string name() const override { return std::string("gpio ") + gpiod_chip_name(chip_.get()); }

    std::vector<int> pollFds() const override
    {
        std::vector<int> fds;
        for (const Line& line : lines_)
            if (line.fd >= 0) fds.push_back(line.fd);
        return fds;
    }

    void handleReadable(int fd, double now, std::vector<ButtonEdge>& edges) override
    {
        for (Line& line : lines_) {
            if (line.fd != fd || fd < 0) continue;
            gpiod_line_event events[16];
            const int n = gpiod_line_event_read_multiple(line.line, events, 16);
            if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
            if (n < 0) {
                if (warn_) warn_("gpio: " + line.input + " cannot be read (" + std::strerror(errno) + "); ignoring it from now on");
                if (line.pressed) edges.push_back({line.input, false, now});  // do not leave it held
                line.fd = -1;
                return;
            }
            // With active-low the kernel reports logical edges: rising means pressed.
            for (int i = 0; i < n; ++i) {
                line.pressed = events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
                edges.push_back({line.input, line.pressed, now});
            }
            return;
        }
    }

    void add(const std::string& spec, const GpioSettings& settings)
    {
        gpiod_line* line = findLine(chip_.get(), spec);
        const std::string offset = std::to_string(gpiod_line_offset(line));
        const std::string what = "GPIO line " + (offset == spec ? spec : "'" + spec + "' (offset " + offset + ")") + " on " + chipName(chip_.get());
        for (const Line& other : lines_)
            if (other.line == line)
                throw InputError(what + " is listed twice (also as '" + other.input.substr(5) + "'); list each line once");
        Line added{"gpio:" + spec, line, requestEdges(line, what, settings), false};
        lines_.push_back(added);
        // At rest a button reads released; reading pressed usually means active-low is
        // set the wrong way for the wiring.
        if (gpiod_line_get_value(line) == 1 && warn_)
            warn_("gpio: " + what + " reads pressed at start (held, or active-low set wrong for the wiring?)");
    }

private:
    Chip chip_;
    Warn warn_;
    std::vector<Line> lines_;
};

}  // namespace

std::unique_ptr<InputSource> openGpioSource(const GpioSettings& settings,
                                            const std::vector<std::string>& lines,
                                            const Warn& warn)
{
    if (lines.empty()) return nullptr;
    requestFlags(settings);  // a bad bias is a config error even before a chip is found
    auto source = std::make_unique<GpioSource>(openChip(settings.chip), warn);
    for (const std::string& spec : lines) source->add(spec, settings);
    return source;
}

}  // namespace spheremap
