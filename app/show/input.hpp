// What the loop needs of an input source (evdev keys, GPIO lines, the terminal): file
// descriptors to poll, and the raw edges that arrive on them. Sources live in platform/.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "buttons.hpp"
#include "errors.hpp"

namespace spheremap {

class InputSource {
public:
    virtual ~InputSource() = default;
    virtual std::string name() const = 0;  // for logs: "evdev", "gpio gpiochip0", "terminal"
    // May change between calls (a keypad plugged in or pulled out).
    virtual std::vector<int> pollFds() const = 0;
    // `fd` is readable (or hung up); append what happened. `now` is the loop's clock.
    virtual void handleReadable(int fd, double now, std::vector<ButtonEdge>& edges) = 0;
};

struct Settings;
// Opens the input sources the keymap needs (evdev, GPIO, terminal); one that fails is
// reported through the Warn and the others still open. main() gives the app platform/'s.
using OpenInputs = std::function<std::vector<std::unique_ptr<InputSource>>(const Settings& settings, const Warn& warn)>;

}  // namespace spheremap
