// Which input sources to open, from the keymap and [touch]: in one place, like the display
// choice.
#include "inputs.hpp"
#include "log.hpp"
#include "settings.hpp"

namespace spheremap {

std::vector<std::unique_ptr<InputSource>> openInputSources(const Settings& settings, const InputReports& reports)
{
    const Warn& warn = reports.problem;
    std::vector<std::string> keys, lines;
    std::vector<char> terminalKeys;
    for (const ButtonConfig& button : settings.input.buttons) {
        const auto input = InputName::parse(button.input);
        if (!input) {  // the settings reader leaves such a button out; a keymap made in code may not
            warn("input '" + button.input + "': expected KEY_... (evdev), gpio:LINE or tty:KEY; that button is off");
            continue;
        }
        switch (input->kind) {
        case InputName::Kind::Gpio: lines.push_back(input->id); break;
        case InputName::Kind::Terminal: terminalKeys.push_back(input->id[0]); break;
        case InputName::Kind::Evdev: keys.push_back(input->id); break;
        }
    }
    std::vector<std::unique_ptr<InputSource>> sources;
    // A source that cannot open is reported and skipped: the show goes on with the rest.
    auto add = [&](const std::string& off, auto&& open) {
        try {
            if (auto source = open()) sources.push_back(std::move(source));
        } catch (const InputError& e) {
            warn(std::string(e.what()) + "; " + off + ", the others still work");
        }
    };
    // A device read as configured is news for the journal (info), not a problem.
    const Warn news = [](const std::string& line) { logInfo(line); };
    add("evdev buttons are off", [&] {
        return openEvdevSource({settings.input.evdevDevices, settings.input.evdevGrab, reports.waiting, news}, keys, warn);
    });
    add("GPIO buttons are off", [&] {
        return openGpioSource({settings.input.gpioChip, settings.input.gpioActiveLow, settings.input.gpioBias}, lines, warn);
    });
    add("terminal buttons are off", [&] { return openTerminalSource(terminalKeys, warn); });
    if (settings.touch.enabled) {
        const TouchSettings& touch = settings.touch;
        // Looked for by capability (the default, on every machine), no panel is no problem:
        // one notice at the start, and nothing for `check` to warn of. Panels named in
        // [touch] devices are waited for as named keypads are.
        const Warn quiet = [](const std::string&) {};
        const Warn& waiting = !touch.devices.empty() ? reports.waiting : reports.notice ? reports.notice : quiet;
        add("touch is off", [&] {
            return openTouchSource({touch.devices, touch.swapAxes, touch.invertX, touch.invertY, waiting, news}, warn);
        });
    }
    return sources;
}

}  // namespace spheremap
