#include "reactor.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spheremap {

void Reactor::watch(std::function<std::vector<pollfd>()> fds, std::function<void(const pollfd&)> ready)
{
    entries_.push_back({std::move(fds), std::move(ready), {}, {}});
}

void Reactor::watchReadable(std::function<int()> fd, std::function<void(int)> ready)
{
    watch(
        [fd = std::move(fd)]() -> std::vector<pollfd> {
            if (const int now = fd(); now >= 0) return {pollfd{now, POLLIN, 0}};
            return {};
        },
        [ready = std::move(ready)](const pollfd& p) { ready(p.fd); });
}

void Reactor::timer(std::function<Deadline()> deadline, std::function<void()> due)
{
    entries_.push_back({{}, {}, std::move(deadline), std::move(due)});
}

int Reactor::timeoutMs(Clock::time_point now) const
{
    int timeout = -1;
    for (const Entry& entry : entries_) {
        if (!entry.deadline) continue;
        const Deadline deadline = entry.deadline();
        if (!deadline) continue;
        const double seconds = std::chrono::duration<double>(*deadline - now).count();
        const int ms = int(std::ceil(std::clamp(seconds, 0.0, 86400.0) * 1000.0));
        timeout = timeout < 0 ? ms : std::min(timeout, ms);
    }
    return timeout;
}

void Reactor::turn(bool wait)
{
    polled_.clear();
    watchers_.clear();
    for (std::size_t i = 0; i < entries_.size(); ++i) {
        if (!entries_[i].fds) continue;
        for (const pollfd& fd : entries_[i].fds()) {
            polled_.push_back({fd.fd, fd.events, 0});
            watchers_.push_back(i);
        }
    }
    const int timeout = wait ? timeoutMs(Clock::now()) : 0;
    if (poll(polled_.data(), nfds_t(polled_.size()), timeout) < 0) {
        if (errno == EINTR) return;
        throw std::runtime_error(std::string("poll failed: ") + std::strerror(errno));
    }
    // In registration order: a user's descriptors, then its timer, as it registered them.
    std::size_t next = 0;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
        for (; next < polled_.size() && watchers_[next] == i; ++next)
            if (polled_[next].revents) entries_[i].ready(polled_[next]);
        if (entries_[i].deadline && entries_[i].due)
            if (const Deadline deadline = entries_[i].deadline(); deadline && Clock::now() >= *deadline) entries_[i].due();
    }
}

}  // namespace spheremap
