// Telling systemd how we are (Type=notify, WatchdogSec=): READY=1 once the first frame
// is on screen (run() sends it, with STATUS=), WATCHDOG=1 while frames keep flipping. Without $NOTIFY_SOCKET it does
// nothing. No libsystemd: the protocol is one datagram (docs/platform-notes.md, systemd).
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "service_manager.hpp"

namespace spheremap {

class ServiceNotifier {
public:
    ServiceNotifier();
    ~ServiceNotifier();
    ServiceNotifier(const ServiceNotifier&) = delete;
    ServiceNotifier& operator=(const ServiceNotifier&) = delete;

    // READY=1 with a STATUS, and the unit's own watchdog timeout (WATCHDOG_USEC=), in case
    // a wait raised it.
    void ready(const std::string& status);
    // READY=1 while waiting (for a card), so `systemctl start` returns. The start that
    // follows the wait (the GL context, the first frame: tens of seconds on a slow board)
    // is then under the watchdog, so its timeout is raised to a start's, kStartSeconds,
    // until ready() at the first frame gives the unit's back.
    void readyWhileWaiting(const std::string& status);
    static constexpr int kStartSeconds = 90;  // systemd's default TimeoutStartSec=
    // What a person would want to know now (systemctl status shows it).
    void status(const std::string& status) { send("STATUS=" + status); }
    // Around a reload: RELOADING=1 with the time (systemd 253's Type=notify-reload wants
    // MONOTONIC_USEC=; older ones ignore it), then ready() once the new settings show.
    void reloading();
    void reloaded() { send("READY=1"); }
    void stopping() { send("STOPPING=1"); }
    // Any other message of the protocol.
    void send(const std::string& message) const;
    // What the app tells, through this notifier (Platform::service).
    ServiceManager manager()
    {
        return {[this](const std::string& s) { ready(s); }, [this](const std::string& s) { status(s); },
                [this] { reloading(); }, [this] { reloaded(); }, [this] { stopping(); }};
    }
    // Pings the watchdog if half its interval has passed since the last ping.
    void alive();
    // How often alive() must be called at the least (-1: no watchdog).
    int intervalMs() const { return watchdogMs_ > 0 ? watchdogMs_ / 2 : -1; }
    // When alive() next pings (none: no watchdog).
    std::optional<std::chrono::steady_clock::time_point> nextPing() const
    {
        if (watchdogMs_ <= 0) return std::nullopt;
        return lastPing_ + std::chrono::milliseconds(intervalMs());
    }

private:

    int fd_ = -1;
    std::string socket_;
    int watchdogMs_ = 0;
    long long watchdogUsec_ = 0;  // the unit's, from $WATCHDOG_USEC
    std::chrono::steady_clock::time_point lastPing_{};
};

}  // namespace spheremap
