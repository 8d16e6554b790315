// What the loop needs of an input source (evdev keys, GPIO lines, the terminal): file
// descriptors to poll, and the raw edges that arrive on them. Sources live in platform/.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "buttons.hpp"
#include "errors.hpp"
#include "touch.hpp"

namespace spheremap {

// What the sources read in one turn of the loop (kept between turns: clear() keeps the
// capacity, so reading allocates nothing once warm).
struct InputEvents {
    std::vector<ButtonEdge> edges;
    std::vector<TouchFrame> touches;  // touch panels' reports, in order
    void clear()
    {
        edges.clear();
        touches.clear();
    }
};

class InputSource {
public:
    virtual ~InputSource() = default;
    virtual std::string name() const = 0;  // for logs: "evdev", "gpio gpiochip0", "terminal"
    // May change between calls (a keypad plugged in or pulled out).
    virtual std::vector<int> pollFds() const = 0;
    // `fd` is readable (or hung up); append what happened. `now` is the loop's clock.
    virtual void handleReadable(int fd, double now, InputEvents& events) = 0;
};

struct Settings;
// What opening the inputs has to say, now and later (hotplug): a problem (a button left
// out, or one that cannot work: the show warns, `check` calls it an error), or a wait (it
// will work once something is plugged in: a notice, and `check`'s warning).
struct InputReports {
    Warn problem;
    Warn waiting;
    // News with nothing to act on ("no touch panel yet"): the kiosk's journal says it,
    // `check` leaves it out. Empty: not said.
    Warn notice = {};
};
// Opens the input sources the keymap needs (evdev, GPIO, terminal); one that fails is
// reported and the others still open. main() gives the app platform/'s.
using OpenInputs = std::function<std::vector<std::unique_ptr<InputSource>>(const Settings& settings,
                                                                          const InputReports& reports)>;

}  // namespace spheremap
