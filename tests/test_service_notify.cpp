// The systemd notify datagrams, received on a socket of our own.
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "notify_socket.hpp"
#include "service_notify.hpp"

using spheremap::ServiceNotifier;
using spheremap::testing::NotifySocket;

TEST(ServiceNotifier, SendsReadyAndWatchdogPingsAtHalfTheInterval)
{
    const std::string path = (std::filesystem::temp_directory_path() / "spheremap-notify.sock").string();
    const NotifySocket socket(path);
    setenv("NOTIFY_SOCKET", path.c_str(), 1);
    setenv("WATCHDOG_USEC", "10000000", 1);  // 10 s
    ServiceNotifier notifier;
    EXPECT_EQ(notifier.intervalMs(), 5000);
    notifier.ready("showing on HDMI-A-1");
    EXPECT_EQ(socket.receive(), "READY=1\nSTATUS=showing on HDMI-A-1\nWATCHDOG_USEC=10000000");  // the unit's own
    notifier.alive();
    EXPECT_EQ(socket.receive(), "WATCHDOG=1");
    notifier.alive();  // too soon: no second ping
    EXPECT_EQ(socket.receive(), "");
    // Ready while waiting (for a card): the start that follows has a start's time, 90 s.
    notifier.readyWhileWaiting("waiting for a DRM card with a connector");
    EXPECT_EQ(socket.receive(), "READY=1\nSTATUS=waiting for a DRM card with a connector\nWATCHDOG_USEC=90000000\nWATCHDOG=1");
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
}

TEST(ServiceNotifier, WithoutSystemdDoesNothing)
{
    unsetenv("NOTIFY_SOCKET");
    ServiceNotifier notifier;
    EXPECT_EQ(notifier.intervalMs(), -1);
    notifier.ready("x");  // must not crash or block
    notifier.alive();
}

// A reload is RELOADING=1 with the time (systemd 253's Type=notify-reload refuses one
// without MONOTONIC_USEC=), then READY=1; STATUS= goes on its own as things change.
TEST(ServiceNotifier, ReloadingCarriesTheMonotonicTimeAndStatusGoesAlone)
{
    const std::string path = (std::filesystem::temp_directory_path() / "spheremap-notify-reload.sock").string();
    const NotifySocket socket(path);
    setenv("NOTIFY_SOCKET", path.c_str(), 1);
    ServiceNotifier notifier;
    unsetenv("NOTIFY_SOCKET");
    timespec before{}, after{};
    clock_gettime(CLOCK_MONOTONIC, &before);
    notifier.reloading();
    clock_gettime(CLOCK_MONOTONIC, &after);
    const std::string message = socket.receive();
    const std::string prefix = "RELOADING=1\nMONOTONIC_USEC=";
    ASSERT_EQ(message.rfind(prefix, 0), 0u) << message;
    const long long usec = std::stoll(message.substr(prefix.size()));
    EXPECT_GE(usec, (long long)before.tv_sec * 1000000LL + before.tv_nsec / 1000);
    EXPECT_LE(usec, (long long)after.tv_sec * 1000000LL + after.tv_nsec / 1000);
    notifier.send("READY=1");
    EXPECT_EQ(socket.receive(), "READY=1");
    notifier.status("waiting for a display on HDMI-A-1");
    EXPECT_EQ(socket.receive(), "STATUS=waiting for a display on HDMI-A-1");
}
