// The GPIO button path of spheremap on its own, for the arm64 VM test (gpio_test.py):
// platform/input_gpio.cpp reads edges of one line, app/show/buttons.cpp debounces them into
// actions, on the reactor spheremap's loop runs on (app/core/reactor.hpp: the source's
// fds watched, the buttons' deadline a timer). Built static for arm64, so the guest needs
// no libraries.
//
//     gpio-button [CHIP [LINE]]      (defaults: gpiochip0, line 3)
//
// Prints "gpio-button: ready" once the line is requested, one "gpio-button: action NAME"
// line per action, and the InputError message if the line cannot be had. After the second
// release it stops reading for kBusySeconds ("gpio-button: busy"), as spheremap's loop does
// during a cold decode under a slow CPU: a press made then must still count, once.
#include <grp.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "buttons.hpp"
#include "inputs.hpp"
#include "reactor.hpp"

using namespace spheremap;

namespace {

constexpr unsigned kBusySeconds = 15;  // longer than the 10 s an edge's age was once capped at

double now()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

}  // namespace

int main(int argc, char** argv)
{
    setvbuf(stdout, nullptr, _IOLBF, 0);  // line by line to the console: the host waits for lines
    // GPIO_BUTTON_UID: run as that user with no groups (the permission case; busybox's
    // setpriv here cannot change uids).
    if (const char* uid = std::getenv("GPIO_BUTTON_UID")) {
        const auto id = static_cast<uid_t>(std::atoi(uid));
        if (setgroups(0, nullptr) != 0 || setresgid(id, id, id) != 0 || setresuid(id, id, id) != 0) {
            std::printf("gpio-button: cannot drop to uid %s: %s\n", uid, std::strerror(errno));
            return 2;
        }
    }
    GpioSettings settings;
    settings.chip = argc > 1 ? argv[1] : "gpiochip0";
    const std::string line = argc > 2 ? argv[2] : "3";
    settings.activeLow = false;  // QEMU drives the line high while "pressed"
    settings.bias = "as-is";     // pl061 has no bias control
    const Warn warn = [](const std::string& text) { std::printf("gpio-button: warning: %s\n", text.c_str()); };
    try {
        const auto source = openGpioSource(settings, {line}, warn);
        ButtonConfig config;
        config.input = "gpio:" + line;
        config.press = Action::NextEnvironment;
        config.debounce = 0.020;
        Buttons buttons({config});
        std::printf("gpio-button: ready (%s, line %s)\n", source->name().c_str(), line.c_str());

        Reactor reactor;
        InputEvents events;
        std::vector<ButtonEdge>& edges = events.edges;
        reactor.watch(
            [&] {
                std::vector<pollfd> fds;
                for (const int fd : source->pollFds()) fds.push_back({fd, POLLIN, 0});
                return fds;
            },
            [&](const pollfd& ready) { source->handleReadable(ready.fd, now(), events); });
        reactor.timer([&]() -> Reactor::Deadline {  // the buttons' clock is CLOCK_MONOTONIC, as steady_clock is
            const auto deadline = buttons.nextDeadline();
            if (!deadline) return std::nullopt;
            return Reactor::Clock::now() + std::chrono::duration_cast<Reactor::Clock::duration>(
                                               std::chrono::duration<double>(std::max(0.0, *deadline - now())));
        });

        double pressedAt = 0.0;
        int releases = 0;
        bool wasBusy = false;
        for (;;) {
            if (source->pollFds().empty()) {
                std::printf("gpio-button: the line cannot be read any more\n");
                return 1;
            }
            reactor.turn(true);
            const double t = now();
            for (const ButtonEdge& edge : edges) {
                std::printf("gpio-button: edge %s at %.3f\n", edge.pressed ? "pressed" : "released", edge.time);
                if (edge.pressed) pressedAt = edge.time;
                buttons.edge(edge);
            }
            for (const Action action : buttons.advance(t)) {
                std::printf("gpio-button: action %s\n", std::string(actionName(action)).c_str());
                std::printf("gpio-button: %.1f ms from the press edge to the action\n", (t - pressedAt) * 1000.0);
            }
            releases += int(std::count_if(edges.begin(), edges.end(), [](const ButtonEdge& e) { return !e.pressed; }));
            edges.clear();
            if (releases >= 2 && !wasBusy) {
                wasBusy = true;
                std::printf("gpio-button: busy for %u s, not reading the line\n", kBusySeconds);
                sleep(kBusySeconds);
            }
        }
    } catch (const std::exception& e) {  // InputError: the line cannot be had
        std::printf("gpio-button: %s\n", e.what());
        return 1;
    }
}
