// The watchdog means it: driven through the real loop, a display whose page flip never
// completes stops feeding systemd's watchdog, even while attract mode and the stats
// timer keep waking the loop. With flips completing, or while the display waits for a
// cable on its own timer, the pings go on (so the test can tell the cases apart).
#include <csignal>
#include <cstdlib>
#include <filesystem>

#include <pthread.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "headless.hpp"
#include "loop.hpp"
#include "notify_socket.hpp"
#include "stage.hpp"
#include "service_notify.hpp"
#include "waiting_timer.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

// A KMS-like display on top of a headless context. present() queues a "flip"; it
// completes (an event on its fd, as the DRM fd gives) unless the flip hangs. The
// watchdog is fed as KmsDisplay feeds it: by completed flips, and by the waiting timer
// while there is no cable.
class FakeKiosk final : public Display {
public:
    enum class Flips { Complete, Hang, NoCable };

    FakeKiosk(const Headless& headless, Flips flips)
        : headless_(headless), flips_(flips), events_(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)), waiting_(notifier_, true)
    {
        if (flips_ == Flips::NoCable) waiting_.start(std::chrono::steady_clock::now());
    }
    ~FakeKiosk() override { close(events_); }

    std::string name() const override { return "fake-kiosk"; }
    glm::ivec2 size() const override { return headless_.display->size(); }
    GetProcAddress procAddress() const override { return headless_.display->procAddress(); }
    bool offscreen() const override { return false; }
    void present() override
    {
        pending_ = true;
        if (flips_ == Flips::Complete) eventfd_write(events_, 1);
    }
    bool readyForFrame() const override { return flips_ != Flips::NoCable && !pending_; }
    void attach(Reactor& reactor) override
    {
        reactor.watchReadable([this] { return events_; }, [this](int) {
            eventfd_t count = 0;
            eventfd_read(events_, &count);
            pending_ = false;
            notifier_.alive();  // a flip completed
        });
        reactor.timer([this] { return waiting_.next(); }, [this] {
            ++deadlines;
            waiting_.tick(std::chrono::steady_clock::now());
        });
    }
    std::string stats() const override
    {
        ++statsAsked;
        return "fake pacing";
    }

    int deadlines = 0;
    mutable int statsAsked = 0;

private:
    const Headless& headless_;
    Flips flips_;
    int events_;
    bool pending_ = false;
    ServiceNotifier notifier_;
    WaitingTimer waiting_;
};

struct Outcome {
    int pings = 0, attractSteps = 0, frames = 0, deadlines = 0, statsAsked = 0;
};

// About 0.4 s of kiosk time: attract mode switches every 40 ms, stats every 30 ms, the
// watchdog wants a ping every 20 ms (WATCHDOG_USEC 40 ms). Ends by SIGTERM, as systemd
// stops it, after ten attract steps.
Outcome runKiosk(FakeKiosk::Flips flips)
{
    Outcome outcome;
    Headless headless("surfaceless", {64, 48});
    if (!headless.ok()) {
        ADD_FAILURE() << "no headless GL: " << headless.error;
        return outcome;
    }
    const NotifySocket socket((std::filesystem::temp_directory_path() / ("spheremap-loop-" + std::to_string(getpid()))).string());
    setenv("NOTIFY_SOCKET", socket.path().c_str(), 1);
    setenv("WATCHDOG_USEC", "40000", 1);
    FakeKiosk display(headless, flips);
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");

    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    Stage stage(*headless.gl, settings, [](const std::string& w) { ADD_FAILURE() << w; });
    // Every environment in memory and the shaders compiled first: loading must not
    // stretch the timeline.
    while (stage.preloadOne()) {
    }
    stage.draw(ShowState{}, display.size());
    Show show(stage.environmentCount(), settings.rotationSpeed, ShowState{});
    LoopOptions options;
    options.fixedTimestep = false;
    options.attractAfter = 0.04;
    options.attractInterval = 0.04;
    options.statsInterval = 0.03;
    Loop loop(display, stage, show, options);
    const auto began = std::chrono::steady_clock::now();
    auto stop = [&] { pthread_kill(pthread_self(), SIGTERM); };  // pending until the loop reads it
    loop.onAction([&](Action action, long) {
        if (action == Action::NextEnvironment && ++outcome.attractSteps == 10) stop();
    });
    loop.onFrameDone([&](long, const ShowState&) {  // a loop that never stops fails, it does not hang
        if (std::chrono::steady_clock::now() - began > std::chrono::seconds(20)) stop();
    });
    outcome.frames = int(loop.run());
    EXPECT_TRUE(loop.stoppedBySignal());
    for (const auto& message : socket.drain()) outcome.pings += message == "WATCHDOG=1";
    outcome.deadlines = display.deadlines;
    outcome.statsAsked = display.statsAsked;
    return outcome;
}

}  // namespace

TEST(LoopWatchdog, AHungFlipStarvesTheWatchdogThoughAttractAndStatsWakeTheLoop)
{
    const Outcome hung = runKiosk(FakeKiosk::Flips::Hang);
    EXPECT_EQ(hung.frames, 1);  // the one frame whose flip never came back
    EXPECT_GE(hung.attractSteps, 10);
    EXPECT_GE(hung.statsAsked, 3);  // the loop did wake, many times
    EXPECT_EQ(hung.deadlines, 0);   // and never called the display for it
    EXPECT_EQ(hung.pings, 0);
}

TEST(LoopWatchdog, CompletedFlipsFeedIt)
{
    const Outcome flowing = runKiosk(FakeKiosk::Flips::Complete);
    EXPECT_GT(flowing.frames, 10);
    EXPECT_GE(flowing.pings, 5);
}

TEST(LoopWatchdog, WaitingForACableFeedsItOnTheDisplaysOwnTimer)
{
    const Outcome waiting = runKiosk(FakeKiosk::Flips::NoCable);
    EXPECT_EQ(waiting.frames, 0);
    EXPECT_GE(waiting.deadlines, 5);
    EXPECT_GE(waiting.pings, 5);
}
