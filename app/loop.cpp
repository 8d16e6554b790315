#include "loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <stdexcept>

#include <poll.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include "log.hpp"

namespace spheremap {

namespace {

// SIGINT, SIGTERM and SIGHUP (reload) arrive as a readable fd, so shutdown and reload
// are poll events; the old mask comes back when the loop ends.
class SignalFd {
public:
    SignalFd()
    {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        sigaddset(&set, SIGHUP);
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

void holdReloadSignal()
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGHUP);
    sigprocmask(SIG_BLOCK, &set, nullptr);
}

Loop::Loop(Display& display, Stage& stage, Show& show, LoopOptions options, std::vector<ButtonConfig> buttons)
    : display_(display), stage_(stage), show_(show), options_(std::move(options)), buttons_(std::move(buttons)),
      attract_(options_.attractAfter, options_.attractInterval)
{
}

void Loop::apply(Action action, long frame)
{
    if (action == Action::Reload && onReload_) onReload_();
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

// Ready for a frame: don't block. Otherwise until the nearest timer: the loop's own
// (in its clock) or the display's (in steady time).
int Loop::timeoutMs(double now, double nextStats) const
{
    if (display_.readyForFrame()) return 0;
    int timeout = -1;
    auto within = [&](double seconds) {
        const int ms = int(std::ceil(std::clamp(seconds, 0.0, 86400.0) * 1000.0));
        timeout = timeout < 0 ? ms : std::min(timeout, ms);
    };
    auto until = [&](std::optional<double> deadline) {
        if (deadline) within(*deadline - now);
    };
    if (const auto deadline = display_.nextDeadline())
        within(std::chrono::duration<double>(*deadline - std::chrono::steady_clock::now()).count());
    until(buttons_.nextDeadline());
    until(attract_.nextDeadline());
    if (options_.statsInterval > 0) until(nextStats);
    return timeout;
}

long Loop::run()
{
    const SignalFd signals;
    const double start = steadySeconds();
    auto clock = [&](long frame) { return options_.fixedTimestep ? double(frame) / options_.fps : steadySeconds() - start; };
    long frame = 0;
    bool preloading = true;
    double nextStats = options_.statsInterval;
    std::vector<pollfd> fds;
    std::vector<InputSource*> owners;  // the source of each input fd
    while (options_.maxFrames < 0 || frame < options_.maxFrames) {
        // Waiting for a flip: fetch one environment not yet loaded (a few ms from the
        // texture cache), so a later switch shows at once.
        if (preloading && !display_.readyForFrame()) preloading = stage_.preloadOne();
        fds.assign(1, pollfd{signals.fd(), POLLIN, 0});
        for (const int fd : display_.pollFds()) fds.push_back({fd, POLLIN, 0});
        const std::size_t firstInput = fds.size();
        owners.clear();
        for (InputSource* source : sources_)
            for (const int fd : source->pollFds()) {
                fds.push_back({fd, POLLIN, 0});
                owners.push_back(source);
            }

        const int ready = poll(fds.data(), nfds_t(fds.size()), timeoutMs(clock(frame), nextStats));
        if (ready < 0 && errno != EINTR) throw std::runtime_error(std::string("poll failed: ") + std::strerror(errno));
        if (fds[0].revents & POLLIN) {
            // Take the signal off the fd: left pending, it would be delivered (and kill
            // us) the moment the old mask comes back, before the displays clean up.
            signalfd_siginfo info{};
            [[maybe_unused]] const auto bytes = read(signals.fd(), &info, sizeof info);
            if (info.ssi_signo == SIGHUP && onReload_) {
                apply(Action::Reload, frame);
            } else {
                stoppedBySignal_ = true;
                break;
            }
        }
        const double now = clock(frame);
        // The display is called for its own deadline only: a wake-up for attract mode
        // or stats says nothing about whether its flips are completing.
        if (const auto deadline = display_.nextDeadline(); deadline && std::chrono::steady_clock::now() >= *deadline)
            display_.handleDeadline();
        for (std::size_t i = 1; i < firstInput; ++i)
            if (fds[i].revents & POLLIN) display_.handleReadable(fds[i].fd);
        std::vector<ButtonEdge> edges;
        for (std::size_t i = firstInput; i < fds.size(); ++i)
            if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) owners[i - firstInput]->handleReadable(fds[i].fd, now, edges);
        for (const ButtonEdge& edge : edges) buttons_.edge(edge);
        for (const Action action : buttons_.advance(now)) apply(action, frame);
        for (int steps = attract_.advance(now, buttons_.lastPress().value_or(0.0)); steps > 0; --steps)
            apply(Action::NextEnvironment, frame);
        if (options_.statsInterval > 0 && now >= nextStats) {
            if (const auto line = display_.stats(); !line.empty()) logInfo(line);
            nextStats += options_.statsInterval;
        }

        if (display_.readyForFrame()) {
            drawFrame(frame, now);
            ++frame;
        }
    }
    return frame;
}

}  // namespace spheremap
