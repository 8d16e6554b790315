// Waiting for a DRM card (platform/kms_card_wait): the probe replays recorded resource
// lists (tests/data/kms) as a Pi boots: first nothing, then only the render-only v3d,
// then the vc4 display card. A pipe stands in for udev; systemd's notify socket is ours.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include <unistd.h>

#include "kms_card_wait.hpp"
#include "kms_recordings.hpp"
#include "notify_socket.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

// The Pi 4 as it comes up: no card, then v3d (render-only) alone, then both cards.
struct BootingPi {
    std::vector<KmsCard> full = loadCards("pi4-two-hdmi");
    int probes = 0, displayCardAt;
    explicit BootingPi(int displayCardAt) : displayCardAt(displayCardAt) {}
    std::vector<KmsCard> operator()(std::vector<std::string>&)
    {
        ++probes;
        if (probes == 1) return {};
        if (probes < displayCardAt) return {full.at(0)};  // card0: v3d, no connectors
        return full;
    }
};

struct Notify {
    NotifySocket socket{(std::filesystem::temp_directory_path() / ("spheremap-wait-" + std::to_string(getpid()))).string()};
    std::unique_ptr<ServiceNotifier> notifier;
    explicit Notify(const char* watchdogUsec)
    {
        setenv("NOTIFY_SOCKET", socket.path().c_str(), 1);
        setenv("WATCHDOG_USEC", watchdogUsec, 1);
        notifier = std::make_unique<ServiceNotifier>();
        unsetenv("NOTIFY_SOCKET");
        unsetenv("WATCHDOG_USEC");
    }
};

}  // namespace

TEST(KmsCardWait, RecordingsWithAndWithoutADisplayCard)
{
    ASSERT_FALSE(loadCards("pi4-two-hdmi").empty());
    EXPECT_TRUE(hasDisplayCard(loadCards("pi4-two-hdmi")));
    EXPECT_TRUE(hasDisplayCard(loadCards("nothing-plugged")));  // a connector, nothing on it: the display waits
    EXPECT_FALSE(hasDisplayCard({loadCards("pi4-two-hdmi").at(0)}));
    EXPECT_FALSE(hasDisplayCard({}));
}

TEST(KmsCardWait, ACardAlreadyThereIsNoWait)
{
    Notify notify("0");
    std::vector<std::string> said;
    BootingPi pi(1);
    pi.probes = 5;  // past the empty start
    EXPECT_EQ(waitForCard(std::ref(pi), {}, *notify.notifier, [&](const std::string& l) { said.push_back(l); }), 1);
    EXPECT_TRUE(said.empty());
    EXPECT_TRUE(notify.socket.drain().empty());
}

TEST(KmsCardWait, WithoutUdevItReprobesEverySecondTickAndFeedsTheWatchdog)
{
    Notify notify("40000");  // a ping every 20 ms while waiting
    std::vector<std::string> said;
    BootingPi pi(6);
    const auto began = std::chrono::steady_clock::now();
    const int probes = waitForCard(std::ref(pi), {-1, {}, std::chrono::milliseconds(50)}, *notify.notifier,
                                   [&](const std::string& l) { said.push_back(l); });
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    EXPECT_EQ(probes, 6);
    EXPECT_GE(waited, 0.25);  // five re-probes, 50 ms apart
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(said[0], "kms: no DRM card with a connector yet; waiting for one");
    const auto messages = notify.socket.drain();
    ASSERT_FALSE(messages.empty());
    EXPECT_EQ(messages[0], "READY=1\nSTATUS=waiting for a DRM card with a connector\nWATCHDOG_USEC=90000000\nWATCHDOG=1");
    long pings = std::count(messages.begin(), messages.end(), "WATCHDOG=1");
    EXPECT_GE(pings, 5);
}

TEST(KmsCardWait, UdevEventsWakeItAndNothingElseProbes)
{
    Notify notify("0");  // no watchdog: nothing but the events may wake it
    int pipeFds[2];
    ASSERT_EQ(pipe(pipeFds), 0);
    int received = 0;
    const CardEvents events{pipeFds[0],
                            [&] {
                                char byte;
                                received += read(pipeFds[0], &byte, 1) == 1;
                            },
                            std::chrono::milliseconds(1)};  // would probe constantly if used
    ASSERT_EQ(write(pipeFds[1], "ab", 2), 2);  // two drm events: v3d, then vc4
    std::vector<std::string> said;
    BootingPi pi(3);
    EXPECT_EQ(waitForCard(std::ref(pi), events, *notify.notifier, [&](const std::string& l) { said.push_back(l); }), 3);
    EXPECT_EQ(received, 2);
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(notify.socket.drain(), std::vector<std::string>{"READY=1\nSTATUS=waiting for a DRM card with a connector"});
    close(pipeFds[0]);
    close(pipeFds[1]);
}

TEST(KmsCardWait, WhatWasFoundIsInTheOneLine)
{
    Notify notify("0");
    std::vector<std::string> said;
    int probes = 0;
    const CardProbe probe = [&](std::vector<std::string>& problems) {
        const auto full = loadCards("pi4-two-hdmi");
        if (++probes == 1) {
            problems.push_back("/dev/dri/card1: Permission denied (add the user to the 'video' group)");
            return std::vector<KmsCard>{full.at(0)};
        }
        return full;
    };
    waitForCard(probe, {-1, {}, std::chrono::milliseconds(5)}, *notify.notifier, [&](const std::string& l) { said.push_back(l); });
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(said[0], "kms: no DRM card with a connector yet (found: /dev/dri/card0 (v3d, no connectors), /dev/dri/card1: "
                       "Permission denied (add the user to the 'video' group)); waiting for one");
}

// A card asked for by name (--card 7, [kms] card) is what it waits for, and what its line
// names: another card with a connector does not end the wait (it used to end it, and
// never said which card it wanted).
TEST(KmsCardWait, ACardAskedForIsTheOneWaitedForAndNamed)
{
    Notify notify("0");
    std::vector<std::string> said;
    int probes = 0;
    const CardProbe probe = [&](std::vector<std::string>&) {
        auto cards = loadCards("pi4-two-hdmi");  // card0 v3d, card1 vc4 with connectors
        if (++probes < 3) return cards;
        cards.push_back(cards.at(1));
        cards.back().path = "/dev/dri/card7";
        return cards;
    };
    EXPECT_EQ(waitForCard(probe, {-1, {}, std::chrono::milliseconds(5)}, *notify.notifier,
                          [&](const std::string& l) { said.push_back(l); }, "7"),
              3);
    ASSERT_EQ(said.size(), 1u);
    EXPECT_EQ(said[0], "kms: no card '7' with a connector yet (found: /dev/dri/card0 (v3d, no connectors), /dev/dri/card1 "
                       "(vc4)); waiting for it (spheremap probe lists the cards; --card or [kms] card names one)");
    EXPECT_EQ(notify.socket.drain(), std::vector<std::string>{"READY=1\nSTATUS=waiting for DRM card '7'"});
}

// A card another program holds: one line naming the holder (again only when it changes),
// READY=1 once with a STATUS, the watchdog fed through the waits, each wait twice the one
// before up to the longest, and one line once the card is free.
TEST(KmsCardWait, AHeldCardIsTriedAgainLessOftenAndTheHolderSaidWhenItChanges)
{
    Notify notify("40000");  // a ping every 20 ms while waiting
    const std::vector<std::string> holders = {"lightdm (pid 612, lightdm.service)", "lightdm (pid 612, lightdm.service)",
                                              "Xorg (pid 700, lightdm.service)", "Xorg (pid 700, lightdm.service)"};
    std::vector<std::chrono::steady_clock::time_point> tried;
    ::testing::internal::CaptureStderr();
    const int tries = retryWhileHeld(
        [&] {
            tried.push_back(std::chrono::steady_clock::now());
            if (tried.size() <= holders.size()) throw CardHeld("/dev/dri/card0", holders[tried.size() - 1]);
        },
        *notify.notifier, {std::chrono::milliseconds(30), std::chrono::milliseconds(100)});
    const std::string log = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(tries, 5);
    ASSERT_EQ(tried.size(), 5u);
    const std::vector<long> expected = {30, 60, 100, 100};  // doubling, up to the longest
    for (std::size_t i = 0; i < expected.size(); ++i) {
        const long waited = long(std::chrono::duration_cast<std::chrono::milliseconds>(tried[i + 1] - tried[i]).count());
        EXPECT_GE(waited, expected[i]) << "wait " << i;
    }
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 3) << log;  // lightdm, Xorg, free
    EXPECT_NE(log.find("kms: /dev/dri/card0 is in use by another program: lightdm (pid 612, lightdm.service); waiting for it "
                       "to let go, trying again in 0 s"),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("in use by another program: Xorg (pid 700"), std::string::npos) << log;
    EXPECT_NE(log.find("sudo spheremap-kiosk enable"), std::string::npos) << log;
    EXPECT_NE(log.find("kms: /dev/dri/card0 is free after "), std::string::npos) << log;
    const auto messages = notify.socket.drain();
    ASSERT_FALSE(messages.empty());
    const std::string ready = "READY=1\nSTATUS=waiting for /dev/dri/card0, in use by another program\nWATCHDOG_USEC=90000000\nWATCHDOG=1";
    EXPECT_EQ(messages[0], ready);
    EXPECT_EQ(std::count(messages.begin(), messages.end(), ready), 1);
    EXPECT_GE(std::count(messages.begin(), messages.end(), std::string("WATCHDOG=1")), 5);  // ~290 ms of waits, a ping each 20 ms
}

// Waits each shorter than half the watchdog's interval still feed it: the time since the
// last ping counts across them (the held-card start that systemd killed in a VM: waits of
// 2, 4 and 8 s under a 30 s watchdog pinged never).
TEST(KmsCardWait, ShortWaitsOneAfterAnotherStillFeedTheWatchdog)
{
    Notify notify("200000");  // a ping every 100 ms
    int tries = 0;
    ::testing::internal::CaptureStderr();
    retryWhileHeld(
        [&] {
            if (++tries <= 4) throw CardHeld("/dev/dri/card0", "none that this user may see");
        },
        *notify.notifier, {std::chrono::milliseconds(30), std::chrono::milliseconds(90)});  // 30, 60, 90, 90 ms
    ::testing::internal::GetCapturedStderr();
    const auto messages = notify.socket.drain();
    EXPECT_GE(std::count(messages.begin(), messages.end(), std::string("WATCHDOG=1")), 2)  // at ~100 and ~200 ms
        << messages.size() << " messages";
}

// A card that is free at once is no wait: nothing said, nothing told to systemd.
TEST(KmsCardWait, AFreeCardIsNoWait)
{
    Notify notify("0");
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(retryWhileHeld([] {}, *notify.notifier), 1);
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
    EXPECT_TRUE(notify.socket.drain().empty());
}
