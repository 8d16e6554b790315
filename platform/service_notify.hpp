// Telling systemd how we are (Type=notify, WatchdogSec=): READY=1 once the first frame
// is on screen, WATCHDOG=1 while frames keep flipping. Without $NOTIFY_SOCKET it does
// nothing. No libsystemd: the protocol is one datagram (docs/platform-notes.md, systemd).
#pragma once

#include <chrono>
#include <string>

namespace spheremap {

class ServiceNotifier {
public:
    ServiceNotifier();
    ~ServiceNotifier();
    ServiceNotifier(const ServiceNotifier&) = delete;
    ServiceNotifier& operator=(const ServiceNotifier&) = delete;

    void ready(const std::string& status);
    // Pings the watchdog if half its interval has passed since the last ping.
    void alive();
    // How often alive() must be called at the least (-1: no watchdog).
    int intervalMs() const { return watchdogMs_ > 0 ? watchdogMs_ / 2 : -1; }

private:
    void send(const std::string& message) const;

    int fd_ = -1;
    std::string socket_;
    int watchdogMs_ = 0;
    std::chrono::steady_clock::time_point lastPing_{};
};

}  // namespace spheremap
