// Which input sources to open, from the keymap: in one place, like the display choice.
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
    auto add = [&](const char* what, auto&& open) {
        try {
            if (auto source = open()) sources.push_back(std::move(source));
        } catch (const InputError& e) {
            warn(std::string(e.what()) + "; " + what + " buttons are off, the others still work");
        }
    };
    add("evdev", [&] {
        // A device read as configured is news for the journal (info), not a problem.
        const Warn news = [](const std::string& line) { logInfo(line); };
        return openEvdevSource({settings.input.evdevDevices, settings.input.evdevGrab, reports.waiting, news}, keys, warn);
    });
    add("GPIO", [&] {
        return openGpioSource({settings.input.gpioChip, settings.input.gpioActiveLow, settings.input.gpioBias}, lines, warn);
    });
    add("terminal", [&] { return openTerminalSource(terminalKeys, warn); });
    return sources;
}

}  // namespace spheremap
