// A socket standing in for systemd's $NOTIFY_SOCKET: the datagrams a ServiceNotifier
// sends arrive here.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace spheremap::testing {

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
    // One datagram, or "" if none is waiting.
    std::string receive() const
    {
        char buffer[512];
        const auto n = recv(fd_, buffer, sizeof buffer, 0);
        return n > 0 ? std::string(buffer, std::size_t(n)) : std::string();
    }

    // Every datagram waiting, in order.
    std::vector<std::string> drain() const
    {
        std::vector<std::string> all;
        for (std::string m = receive(); !m.empty(); m = receive()) all.push_back(m);
        return all;
    }
    const std::string& path() const { return path_; }

private:
    std::string path_;
    int fd_ = -1;
};

}  // namespace spheremap::testing
