// gpio_chip.hpp on libgpiod 1.x (Debian 12: 1.6.3, on the kernel's GPIO uAPI v1, which has
// no debounce: buttons are debounced in app/show/buttons.cpp for both APIs).
#include <cerrno>

#include <fcntl.h>
#include <gpiod.h>

#include "gpio_chip.hpp"

namespace spheremap::gpio {

struct Chip::Handle {
    gpiod_chip* chip;
    ~Handle() { gpiod_chip_close(chip); }
};

struct WatchedLine::Handle {
    gpiod_line* line;
    ~Handle() { gpiod_line_release(line); }
};

WatchedLine::WatchedLine(std::unique_ptr<Handle> handle) : handle_(std::move(handle)) {}
WatchedLine::~WatchedLine() = default;

int WatchedLine::fd() const { return gpiod_line_event_get_fd(handle_->line); }

bool WatchedLine::readEdges(std::vector<Edge>& edges)
{
    gpiod_line_event events[16];
    const int n = gpiod_line_event_read_multiple(handle_->line, events, 16);
    if (n < 0) return false;
    // The uAPI v1 stamps events with CLOCK_MONOTONIC since Linux 5.7 (CLOCK_REALTIME
    // before: the caller then sees an implausible age and uses its own clock).
    for (int i = 0; i < n; ++i)
        edges.push_back({events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE,
                         events[i].ts.tv_sec * 1'000'000'000LL + events[i].ts.tv_nsec});
    return true;
}

int WatchedLine::value() const { return gpiod_line_get_value(handle_->line); }

Chip::Chip(std::unique_ptr<Handle> handle) : handle_(std::move(handle)) {}
Chip::~Chip() = default;

std::unique_ptr<Chip> Chip::open(const std::string& path)
{
    gpiod_chip* chip = gpiod_chip_open(path.c_str());
    if (!chip) return nullptr;
    return std::make_unique<Chip>(std::unique_ptr<Handle>(new Handle{chip}));
}

std::string Chip::name() const { return gpiod_chip_name(handle_->chip); }
std::string Chip::label() const { return gpiod_chip_label(handle_->chip); }
unsigned Chip::lineCount() const { return gpiod_chip_num_lines(handle_->chip); }

int Chip::lineOffset(const std::string& name) const
{
    gpiod_line* line = gpiod_chip_find_line(handle_->chip, name.c_str());
    return line ? int(gpiod_line_offset(line)) : -1;
}

std::string Chip::consumer(unsigned offset) const
{
    gpiod_line* line = gpiod_chip_get_line(handle_->chip, offset);
    if (!line || gpiod_line_update(line) != 0) return "";  // the holder as the kernel has it now
    const char* holder = gpiod_line_consumer(line);
    return holder ? holder : "";
}

std::unique_ptr<WatchedLine> Chip::watch(unsigned offset, const LineOptions& options, const char* consumer)
{
    gpiod_line* line = gpiod_chip_get_line(handle_->chip, offset);
    if (!line) return nullptr;
    int flags = options.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    switch (options.bias) {
    case Bias::PullUp: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP; break;
    case Bias::PullDown: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN; break;
    case Bias::Disabled: flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE; break;
    case Bias::AsIs: break;
    }
    if (gpiod_line_request_both_edges_events_flags(line, consumer, flags) != 0) return nullptr;
    // Non-blocking, so a read after a hang-up (the chip went away) cannot stall the loop.
    const int fd = gpiod_line_event_get_fd(line);
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    return std::make_unique<WatchedLine>(std::unique_ptr<WatchedLine::Handle>(new WatchedLine::Handle{line}));
}

}  // namespace spheremap::gpio
