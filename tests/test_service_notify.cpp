// The systemd notify datagrams, received on a socket of our own.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "service_notify.hpp"

using spheremap::ServiceNotifier;

namespace {

class NotifySocket {
public:
    explicit NotifySocket(const std::string& path) : path_(path)
    {
        std::filesystem::remove(path_);
        fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        path_.copy(address.sun_path, sizeof address.sun_path - 1);
        bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address);
    }
    ~NotifySocket()
    {
        close(fd_);
        std::filesystem::remove(path_);
    }
    std::string receive() const
    {
        char buffer[512];
        const auto n = recv(fd_, buffer, sizeof buffer, 0);
        return n > 0 ? std::string(buffer, std::size_t(n)) : std::string();
    }

private:
    std::string path_;
    int fd_ = -1;
};

}  // namespace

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
