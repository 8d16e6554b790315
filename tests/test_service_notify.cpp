// The systemd notify datagrams, received on a socket of our own.
#include <cstdlib>
#include <filesystem>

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
    EXPECT_EQ(socket.receive(), "READY=1\nSTATUS=showing on HDMI-A-1");
    notifier.alive();
    EXPECT_EQ(socket.receive(), "WATCHDOG=1");
    notifier.alive();  // too soon: no second ping
    EXPECT_EQ(socket.receive(), "");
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
