#include "loop.hpp"

#include <chrono>
#include <algorithm>
#include <csignal>
#include <iostream>
#include <stdexcept>

#include <poll.h>
#include <sys/signalfd.h>
#include <unistd.h>

namespace spheremap {

namespace {

// SIGINT and SIGTERM arrive as a readable fd, so shutdown is one more poll event; the
// old mask comes back when the loop ends.
class SignalFd {
public:
    SignalFd()
    {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        if (sigprocmask(SIG_BLOCK, &set, &previous_) != 0) throw std::runtime_error("sigprocmask failed");
        fd_ = signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
        if (fd_ < 0) throw std::runtime_error("signalfd failed");
    }
    ~SignalFd()
    {
        close(fd_);
        sigprocmask(SIG_SETMASK, &previous_, nullptr);
    }
    int fd() const { return fd_; }

private:
    int fd_ = -1;
    sigset_t previous_{};
};

double steadySeconds()
{
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

Loop::Loop(Display& display, Stage& stage, Show& show, LoopOptions options)
    : display_(display), stage_(stage), show_(show), options_(std::move(options))
{
}

void Loop::apply(Action action, long frame)
{
    show_.apply(action);
    if (onAction_) onAction_(action, frame);
}

void Loop::drawFrame(long frame, double now)
{
    for (; nextScripted_ < options_.script.size() && options_.script[nextScripted_].frame <= frame; ++nextScripted_)
        apply(options_.script[nextScripted_].action, frame);
    if (frame > 0) show_.advance(now - lastTime_);
    lastTime_ = now;
    stage_.draw(show_.state(), display_.size());
    if (frameDone_) frameDone_(frame, show_.state());
    display_.present();
}

long Loop::run()
{
    const SignalFd signals;
    const double start = steadySeconds();
    long frame = 0;
    bool preloading = true;
    double nextStats = start + options_.statsInterval;
    std::vector<pollfd> fds;
    while (options_.maxFrames < 0 || frame < options_.maxFrames) {
        fds.assign(1, pollfd{signals.fd(), POLLIN, 0});
        for (const int fd : display_.pollFds()) fds.push_back({fd, POLLIN, 0});
        const std::size_t firstSource = fds.size();
        for (const ActionSource* source : sources_) fds.push_back({source->fd(), POLLIN, 0});

        // Ready for a frame: don't block. Otherwise wait for a flip, a key, a signal, or
        // the display's or the stats line's timer.
        int timeout = display_.readyForFrame() ? 0 : display_.pollTimeoutMs();
        if (options_.statsInterval > 0) {
            const int untilStats = int(std::max(0.0, nextStats - steadySeconds()) * 1000.0) + 1;
            timeout = timeout < 0 ? untilStats : std::min(timeout, untilStats);
        }
        const int ready = poll(fds.data(), nfds_t(fds.size()), timeout);
        if (ready < 0 && errno != EINTR) throw std::runtime_error("poll failed");
        if (ready == 0 && !display_.readyForFrame()) display_.handleTimeout();
        if (options_.statsInterval > 0 && steadySeconds() >= nextStats) {
            if (const auto line = display_.stats(); !line.empty()) std::cout << "spheremap: " << line << std::endl;
            nextStats += options_.statsInterval;
        }
        if (fds[0].revents & POLLIN) {
            stoppedBySignal_ = true;
            break;
        }
        const double now = options_.fixedTimestep ? double(frame) / options_.fps : steadySeconds() - start;
        for (std::size_t i = 1; i < firstSource; ++i)
            if (fds[i].revents & POLLIN) display_.handleReadable(fds[i].fd);
        std::vector<Action> actions;
        for (std::size_t i = firstSource; i < fds.size(); ++i)
            if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) sources_[i - firstSource]->read(now, actions);
        for (const Action action : actions) apply(action, frame);

        if (display_.readyForFrame()) {
            drawFrame(frame, now);
            ++frame;
        } else if (preloading) {
            preloading = stage_.preloadOne();  // idle until the flip: fetch a map
        }
    }
    return frame;
}

}  // namespace spheremap
