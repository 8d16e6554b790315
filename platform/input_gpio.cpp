// Buttons wired straight to GPIO lines, read as both-edge events through libgpiod. Every
// way this goes wrong on a Raspberry Pi (the chip's name moved between kernels, a driver
// holds the line, no permission) ends in one line that says what to do. The libgpiod calls
// themselves are behind gpio_chip.hpp (one file per libgpiod API); all the rest is here.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <dirent.h>
#include <sys/stat.h>

#include "gpio_chip.hpp"
#include "inputs.hpp"

namespace spheremap {

namespace {

constexpr const char* kConsumer = "spheremap";  // what gpioinfo shows as the holder

bool isNumber(const std::string& text)
{
    return !text.empty() && text.size() <= 9 && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool isDenied(int error) { return error == EACCES || error == EPERM; }

std::string permissionHint(const std::string& what)
{
    return "no permission to open " + what + "; add the user to the 'gpio' group (or a udev rule giving access to /dev/gpiochip*), then log in again";
}

// --- finding the chip -------------------------------------------------------------------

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
        if (const auto chip = gpio::Chip::open("/dev/" + name)) {
            info.label = chip->label();
            info.lines = chip->lineCount();
        } else {
            info.denied = isDenied(errno);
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

// A chip by number (17: /dev/gpiochip17), path (anything with a '/'), name under /dev
// (gpiochip0) or label (pinctrl-bcm2711), the order libgpiod 1.x's gpiod_chip_open_lookup
// used, done here so both APIs find the same chip.
std::unique_ptr<gpio::Chip> openChip(const std::string& wanted)
{
    std::string path;
    struct stat node {};
    if (isNumber(wanted)) path = "/dev/gpiochip" + wanted;
    else if (wanted.find('/') != std::string::npos) path = wanted;
    else if (wanted.rfind("gpiochip", 0) == 0 && stat(("/dev/" + wanted).c_str(), &node) == 0) path = "/dev/" + wanted;
    else {
        for (const ChipInfo& chip : listChips())
            if (!chip.denied && chip.label == wanted) path = "/dev/" + chip.name;
        if (path.empty()) throw InputError(missingChip(wanted));
    }
    if (auto chip = gpio::Chip::open(path)) return chip;
    if (isDenied(errno)) throw InputError("GPIO chip '" + wanted + "': " + permissionHint("it"));
    throw InputError(missingChip(wanted));
}

std::string chipName(const gpio::Chip& chip) { return chip.name() + " [" + chip.label() + "]"; }

// The offset of a line given by offset or name.
unsigned findLine(const gpio::Chip& chip, const std::string& spec)
{
    const unsigned count = chip.lineCount();
    const std::string range = count ? " (offsets 0-" + std::to_string(count - 1) + ")" : "";
    if (isNumber(spec)) {
        const unsigned long offset = std::stoul(spec);
        if (offset >= count)
            throw InputError("GPIO line " + spec + " is not on " + chipName(chip) + ", which has " + std::to_string(count) + " lines" + range);
        return unsigned(offset);
    }
    const int offset = chip.lineOffset(spec);
    if (offset >= 0) return unsigned(offset);
    if (errno != ENOENT)
        throw InputError("GPIO line '" + spec + "' on " + chipName(chip) + ": cannot read line info (" + std::strerror(errno) + ")");
    throw InputError("GPIO line '" + spec + "' not found on " + chipName(chip) + ", which has " + std::to_string(count) +
                     " lines" + range + "; give an offset or a name as `gpioinfo " + chip.name() + "` shows it");
}

gpio::LineOptions lineOptions(const GpioSettings& settings)
{
    gpio::LineOptions options;
    options.activeLow = settings.activeLow;
    if (settings.bias == "pull-up") options.bias = gpio::Bias::PullUp;
    else if (settings.bias == "pull-down") options.bias = gpio::Bias::PullDown;
    else if (settings.bias == "none") options.bias = gpio::Bias::Disabled;
    else if (settings.bias == "as-is") options.bias = gpio::Bias::AsIs;
    else throw InputError("unknown GPIO bias '" + settings.bias + "' (use pull-up, pull-down, none or as-is)");
    return options;
}

// Both-edge events on the line, or the one-line reason why not.
std::unique_ptr<gpio::WatchedLine> watchLine(gpio::Chip& chip, unsigned offset, const std::string& what, const GpioSettings& settings)
{
    if (auto line = chip.watch(offset, lineOptions(settings), kConsumer)) return line;
    const int error = errno;
    switch (error) {
    case EBUSY: {
        const std::string holder = chip.consumer(offset);
        throw InputError(what + " is busy: held by " + (holder.empty() ? "an unnamed consumer" : "'" + holder + "'") +
                         " (a kernel driver such as gpio-keys from an overlay, or another program); free it or pick another line (`gpioinfo " +
                         chip.name() + "` shows the holders)");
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

long long monotonicNs()
{
    timespec clock{};
    clock_gettime(CLOCK_MONOTONIC, &clock);
    return clock.tv_sec * 1'000'000'000LL + clock.tv_nsec;
}

struct Line {
    std::string input;  // "gpio:17"
    unsigned offset = 0;
    std::unique_ptr<gpio::WatchedLine> watched;
    int fd = -1;        // -1 once it failed
    bool pressed = false;
    double lastEdge = -1e300;  // edges of a line never go back in time
    long long requestedNs = 0; // CLOCK_MONOTONIC when the line was requested: no edge is older
};

class GpioSource final : public InputSource {
public:
    GpioSource(std::unique_ptr<gpio::Chip> chip, Warn warn) : chip_(std::move(chip)), warn_(std::move(warn)) {}

    std::string name() const override { return "gpio " + chip_->name(); }

    std::vector<int> pollFds() const override
    {
        std::vector<int> fds;
        for (const Line& line : lines_)
            if (line.fd >= 0) fds.push_back(line.fd);
        return fds;
    }

    void handleReadable(int fd, double now, InputEvents& events) override
    {
        std::vector<ButtonEdge>& edges = events.edges;
        for (Line& line : lines_) {
            if (line.fd != fd || fd < 0) continue;
            std::vector<gpio::WatchedLine::Edge> read;
            if (!line.watched->readEdges(read)) {
                if (errno == EAGAIN || errno == EINTR) return;
                if (warn_) warn_("gpio: " + line.input + " cannot be read (" + std::strerror(errno) + "); ignoring it from now on");
                if (line.pressed) edges.push_back({line.input, false, now});  // do not leave it held
                line.fd = -1;
                return;
            }
            // Each edge at the kernel's time, not at our read: while the loop was busy (a
            // cold decode under a slow CPU takes tens of seconds) a press and its release
            // wait in the queue together, and read at one instant they would look like a
            // glitch the debounce drops. However long they waited: a cap on the age (it
            // was 10 s) lost every press made during a longer decode. A stamp that is not
            // between the request and now is not on CLOCK_MONOTONIC (Linux before 5.7
            // stamps CLOCK_REALTIME): then the time of the read.
            const long long readNs = monotonicNs();
            for (const auto& edge : read) {
                const bool stamped = edge.monotonicNs >= line.requestedNs && edge.monotonicNs <= readNs;
                const double at = std::max(line.lastEdge, stamped ? now - double(readNs - edge.monotonicNs) * 1e-9 : now);
                line.lastEdge = at;
                line.pressed = edge.rising;  // logical edges: with active-low, rising means pressed
                edges.push_back({line.input, line.pressed, at});
            }
            return;
        }
    }

    void add(const std::string& spec, const GpioSettings& settings)
    {
        const unsigned offset = findLine(*chip_, spec);
        const std::string number = std::to_string(offset);
        const std::string what = "GPIO line " + (number == spec ? spec : "'" + spec + "' (offset " + number + ")") + " on " + chipName(*chip_);
        for (const Line& other : lines_)
            if (other.offset == offset)
                throw InputError(what + " is listed twice (also as '" + InputName::parse(other.input)->id + "'); list each line once");
        const long long requestedNs = monotonicNs();
        auto watched = watchLine(*chip_, offset, what, settings);
        const int fd = watched->fd();
        const bool pressedNow = watched->value() == 1;
        lines_.push_back({InputName{InputName::Kind::Gpio, spec}.text(), offset, std::move(watched), fd, false, -1e300, requestedNs});
        // At rest a button reads released; reading pressed usually means active-low is
        // set the wrong way for the wiring.
        if (pressedNow && warn_) warn_("gpio: " + what + " reads pressed at start (held, or active-low set wrong for the wiring?)");
    }

private:
    std::unique_ptr<gpio::Chip> chip_;
    Warn warn_;
    std::vector<Line> lines_;  // after chip_: the lines are released before their chip closes
};

}  // namespace

std::unique_ptr<InputSource> openGpioSource(const GpioSettings& settings,
                                            const std::vector<std::string>& lines,
                                            const Warn& warn)
{
    if (lines.empty()) return nullptr;
    lineOptions(settings);  // a bad bias is a config error even before a chip is found
    auto source = std::make_unique<GpioSource>(openChip(settings.chip), warn);
    for (const std::string& spec : lines) source->add(spec, settings);
    return source;
}

}  // namespace spheremap
