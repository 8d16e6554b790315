// What the show tells the service manager that started it (systemd, Type=notify): typed
// here, put into systemd's notify protocol by platform/service_notify.hpp. An empty member
// is not told. The watchdog is not here: the display feeds it while frames flip.
#pragma once

#include <functional>
#include <string>

namespace spheremap {

struct ServiceManager {
    std::function<void(const std::string& status)> ready;   // the first picture is up (READY=1, STATUS=)
    std::function<void(const std::string& status)> status;  // what a person would want to know now
    std::function<void()> reloading;                         // re-reading the settings
    std::function<void()> reloaded;                          // the new settings show (READY=1)
    std::function<void()> stopping;                          // the display and the socket close next
};

}  // namespace spheremap
