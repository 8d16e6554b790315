// gpio_chip.hpp on libgpiod 2.x (Debian 13: 2.2). Each watched line is its own request, so a
// busy or failing line is told apart from the others and gets its own fd, as with 1.x.
// Debounce: the v2 uAPI can debounce in the kernel (gpiod_line_settings_set_debounce_period_us),
// but 1.x cannot, so it is not used: buttons are debounced in app/show/buttons.cpp (stabilisation,
// per button) on both APIs, and a second filter in the kernel would only add its delay.
#include <cerrno>
#include <memory>

#include <fcntl.h>
#include <gpiod.h>

#include "gpio_chip.hpp"

namespace spheremap::gpio {

namespace {

// libgpiod 2's objects, each freed by its own function.
template <typename T, void (*Free)(T*)>
struct Freer {
    void operator()(T* object) const { Free(object); }
};
template <typename T, void (*Free)(T*)>
using Owned = std::unique_ptr<T, Freer<T, Free>>;

using ChipInfo = Owned<gpiod_chip_info, gpiod_chip_info_free>;
using LineInfo = Owned<gpiod_line_info, gpiod_line_info_free>;
using LineSettings = Owned<gpiod_line_settings, gpiod_line_settings_free>;
using LineConfig = Owned<gpiod_line_config, gpiod_line_config_free>;
using RequestConfig = Owned<gpiod_request_config, gpiod_request_config_free>;
using EventBuffer = Owned<gpiod_edge_event_buffer, gpiod_edge_event_buffer_free>;

constexpr size_t kEventsPerRead = 16;

gpiod_line_bias bias(Bias bias)
{
    switch (bias) {
    case Bias::PullUp: return GPIOD_LINE_BIAS_PULL_UP;
    case Bias::PullDown: return GPIOD_LINE_BIAS_PULL_DOWN;
    case Bias::Disabled: return GPIOD_LINE_BIAS_DISABLED;
    case Bias::AsIs: break;
    }
    return GPIOD_LINE_BIAS_AS_IS;
}

}  // namespace

struct Chip::Handle {
    gpiod_chip* chip;
    std::string name, label;
    unsigned lines = 0;
    ~Handle() { gpiod_chip_close(chip); }
};

struct WatchedLine::Handle {
    gpiod_line_request* request;
    unsigned offset;
    EventBuffer events;
    ~Handle() { gpiod_line_request_release(request); }
};

WatchedLine::WatchedLine(std::unique_ptr<Handle> handle) : handle_(std::move(handle)) {}
WatchedLine::~WatchedLine() = default;

int WatchedLine::fd() const { return gpiod_line_request_get_fd(handle_->request); }

bool WatchedLine::readEdges(std::vector<Edge>& edges)
{
    const int n = gpiod_line_request_read_edge_events(handle_->request, handle_->events.get(), kEventsPerRead);
    if (n < 0) return false;
    for (int i = 0; i < n; ++i) {  // the request's event clock is CLOCK_MONOTONIC (the default)
        gpiod_edge_event* event = gpiod_edge_event_buffer_get_event(handle_->events.get(), unsigned(i));
        edges.push_back({gpiod_edge_event_get_event_type(event) == GPIOD_EDGE_EVENT_RISING_EDGE,
                         static_cast<long long>(gpiod_edge_event_get_timestamp_ns(event))});
    }
    return true;
}

int WatchedLine::value() const { return gpiod_line_request_get_value(handle_->request, handle_->offset); }

Chip::Chip(std::unique_ptr<Handle> handle) : handle_(std::move(handle)) {}
Chip::~Chip() = default;

std::unique_ptr<Chip> Chip::open(const std::string& path)
{
    gpiod_chip* chip = gpiod_chip_open(path.c_str());
    if (!chip) return nullptr;
    auto handle = std::unique_ptr<Handle>(new Handle{chip, "", "", 0});
    const ChipInfo info(gpiod_chip_get_info(chip));
    if (!info) {
        const int error = errno;
        handle.reset();  // closes the chip
        errno = error;
        return nullptr;
    }
    handle->name = gpiod_chip_info_get_name(info.get());
    handle->label = gpiod_chip_info_get_label(info.get());
    handle->lines = unsigned(gpiod_chip_info_get_num_lines(info.get()));
    return std::make_unique<Chip>(std::move(handle));
}

std::string Chip::name() const { return handle_->name; }
std::string Chip::label() const { return handle_->label; }
unsigned Chip::lineCount() const { return handle_->lines; }

int Chip::lineOffset(const std::string& name) const
{
    return gpiod_chip_get_line_offset_from_name(handle_->chip, name.c_str());
}

std::string Chip::consumer(unsigned offset) const
{
    const LineInfo info(gpiod_chip_get_line_info(handle_->chip, offset));
    const char* holder = info ? gpiod_line_info_get_consumer(info.get()) : nullptr;
    return holder ? holder : "";
}

std::unique_ptr<WatchedLine> Chip::watch(unsigned offset, const LineOptions& options, const char* consumer)
{
    const LineSettings settings(gpiod_line_settings_new());
    const LineConfig lineConfig(gpiod_line_config_new());
    const RequestConfig requestConfig(gpiod_request_config_new());
    EventBuffer events(gpiod_edge_event_buffer_new(kEventsPerRead));
    if (!settings || !lineConfig || !requestConfig || !events) return nullptr;  // ENOMEM
    if (gpiod_line_settings_set_direction(settings.get(), GPIOD_LINE_DIRECTION_INPUT) != 0 ||
        gpiod_line_settings_set_edge_detection(settings.get(), GPIOD_LINE_EDGE_BOTH) != 0 ||
        gpiod_line_settings_set_bias(settings.get(), bias(options.bias)) != 0)
        return nullptr;
    gpiod_line_settings_set_active_low(settings.get(), options.activeLow);
    if (gpiod_line_config_add_line_settings(lineConfig.get(), &offset, 1, settings.get()) != 0) return nullptr;
    gpiod_request_config_set_consumer(requestConfig.get(), consumer);

    gpiod_line_request* request = gpiod_chip_request_lines(handle_->chip, requestConfig.get(), lineConfig.get());
    if (!request) return nullptr;
    auto line = std::make_unique<WatchedLine>(std::unique_ptr<WatchedLine::Handle>(new WatchedLine::Handle{request, offset, std::move(events)}));
    // Non-blocking, so a read after a hang-up (the chip went away) cannot stall the loop.
    const int fd = line->fd();
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    return line;
}

}  // namespace spheremap::gpio
