// The little of libgpiod that input_gpio.cpp needs, so that everything else (finding the
// chip, the messages, turning edges into ButtonEdge) is written once. One implementation
// is built, picked by CMake from libgpiod's version: gpio_chip_v1.cpp (1.x, Debian 12) or
// gpio_chip_v2.cpp (2.x, Debian 13). Failures return nullptr / -1 / false with errno set,
// and the caller words the message.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace spheremap::gpio {

enum class Bias { AsIs, PullUp, PullDown, Disabled };

struct LineOptions {
    bool activeLow = true;
    Bias bias = Bias::AsIs;
};

// One line requested for both-edge events (logical edges: with active-low, rising means
// the line went low). Released when destroyed; destroy it before its chip.
class WatchedLine {
public:
    ~WatchedLine();
    WatchedLine(const WatchedLine&) = delete;
    WatchedLine& operator=(const WatchedLine&) = delete;

    int fd() const;  // non-blocking: poll it, then readEdges()
    struct Edge {
        bool rising;
        long long monotonicNs;  // when the kernel saw it, on CLOCK_MONOTONIC
    };
    // Appends the pending edges; false with errno when nothing could be read (EAGAIN:
    // nothing pending).
    bool readEdges(std::vector<Edge>& edges);
    int value() const;  // the logical level now: 1, 0, or -1 with errno

    struct Handle;
    explicit WatchedLine(std::unique_ptr<Handle> handle);

private:
    std::unique_ptr<Handle> handle_;
};

class Chip {
public:
    // The chip at a /dev path; nullptr with errno when it cannot be opened.
    static std::unique_ptr<Chip> open(const std::string& path);
    ~Chip();
    Chip(const Chip&) = delete;
    Chip& operator=(const Chip&) = delete;

    std::string name() const;   // gpiochip0
    std::string label() const;  // pinctrl-bcm2711
    unsigned lineCount() const;
    // The offset of the line with this name; -1 with errno (ENOENT: no such line).
    int lineOffset(const std::string& name) const;
    // The holder of a line as the kernel has it now; empty when unnamed or unknown.
    std::string consumer(unsigned offset) const;
    // Requests the line as an input with both-edge events for `consumer`; nullptr with errno.
    std::unique_ptr<WatchedLine> watch(unsigned offset, const LineOptions& options, const char* consumer);

    struct Handle;
    explicit Chip(std::unique_ptr<Handle> handle);

private:
    std::unique_ptr<Handle> handle_;
};

}  // namespace spheremap::gpio
