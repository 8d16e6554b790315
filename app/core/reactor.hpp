// The event loop's engine: one poll() over the descriptors its users watch, with timers
// on the steady clock. Each user registers once; before every wait the reactor asks each
// for its descriptors and its deadline as they are now (they change: a keypad plugged in,
// a flip pending), and after it calls, in the order they registered, the handler of each
// descriptor that is ready and of each timer that is due. Nothing else in the program
// sleeps or polls.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <vector>

#include <poll.h>

namespace spheremap {

class Reactor {
public:
    using Clock = std::chrono::steady_clock;
    using Deadline = std::optional<Clock::time_point>;

    // Descriptors to poll, with the events wanted, and what to do with one whose revents
    // came back set.
    void watch(std::function<std::vector<pollfd>()> fds, std::function<void(const pollfd& ready)> ready);
    // One descriptor to read (-1: none now).
    void watchReadable(std::function<int()> fd, std::function<void(int fd)> ready);
    // When to be called (none: not now), and what to do once that time has passed. With
    // no `due` the deadline only bounds the wait: the caller's turn does the work.
    void timer(std::function<Deadline()> deadline, std::function<void()> due = {});

    // One turn: waits until a descriptor is ready or the nearest deadline comes (not at
    // all when `wait` is false), then dispatches. A wait a signal interrupts dispatches
    // nothing. Throws std::runtime_error when poll() fails otherwise.
    void turn(bool wait);

    // Milliseconds from `now` to the nearest deadline for poll(): -1 for none, at most a day.
    int timeoutMs(Clock::time_point now) const;

private:
    struct Entry {
        std::function<std::vector<pollfd>()> fds;
        std::function<void(const pollfd&)> ready;
        std::function<Deadline()> deadline;
        std::function<void()> due;
    };
    std::vector<Entry> entries_;
    std::vector<pollfd> polled_;         // this turn's descriptors
    std::vector<std::size_t> watchers_;  // the entry each of them came from
};

}  // namespace spheremap
