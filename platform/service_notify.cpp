#include "service_notify.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace spheremap {

ServiceNotifier::ServiceNotifier()
{
    const char* socket = std::getenv("NOTIFY_SOCKET");
    if (!socket || !*socket) return;
    socket_ = socket;
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (const char* usec = std::getenv("WATCHDOG_USEC")) watchdogUsec_ = std::max(0LL, std::strtoll(usec, nullptr, 10));
    watchdogMs_ = int(watchdogUsec_ / 1000);
}

ServiceNotifier::~ServiceNotifier()
{
    if (fd_ >= 0) close(fd_);
}

void ServiceNotifier::send(const std::string& message) const
{
    if (fd_ < 0 || socket_.size() >= sizeof(sockaddr_un::sun_path)) return;
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, socket_.data(), socket_.size());
    if (address.sun_path[0] == '@') address.sun_path[0] = '\0';  // abstract namespace
    const auto length = socklen_t(offsetof(sockaddr_un, sun_path) + socket_.size());
    // Never blocks: with systemd's queue full a ping is dropped, the kiosk goes on.
    sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&address), length);
}

void ServiceNotifier::ready(const std::string& status)
{
    send("READY=1\nSTATUS=" + status + (watchdogUsec_ > 0 ? "\nWATCHDOG_USEC=" + std::to_string(watchdogUsec_) : ""));
}

void ServiceNotifier::readyWhileWaiting(const std::string& status)
{
    const long long start = std::max(watchdogUsec_, kStartSeconds * 1000000LL);
    send("READY=1\nSTATUS=" + status + (watchdogUsec_ > 0 ? "\nWATCHDOG_USEC=" + std::to_string(start) + "\nWATCHDOG=1" : ""));
    lastPing_ = std::chrono::steady_clock::now();
}

void ServiceNotifier::reloading()
{
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const long long usec = (long long)now.tv_sec * 1000000LL + now.tv_nsec / 1000;
    send("RELOADING=1\nMONOTONIC_USEC=" + std::to_string(usec));
}

void ServiceNotifier::alive()
{
    if (watchdogMs_ <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - lastPing_ < std::chrono::milliseconds(intervalMs())) return;
    lastPing_ = now;
    send("WATCHDOG=1");
}

}  // namespace spheremap
