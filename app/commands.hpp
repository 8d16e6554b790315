// The commands (run, render, bake, bench) and the command line that picks one.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "display.hpp"
#include "errors.hpp"
#include "input.hpp"

namespace spheremap {

struct Settings;

// Opens the display the settings name ("auto": the kiosk display if there is one, else
// headless, saying so through the Warn).
using OpenDisplay = std::function<std::unique_ptr<Display>(const Settings& settings, const Warn& note)>;

// What only platform/ can do; main() fills it in, so app/ never sees a platform header.
// Opens the input sources the keymap needs (evdev, GPIO, terminal); one that fails is
// reported through the Warn and the others still open.
using OpenInputs = std::function<std::vector<std::unique_ptr<InputSource>>(const Settings& settings, const Warn& warn)>;

struct Platform {
    OpenDisplay openDisplay;
    std::function<std::string(bool json)> probe;  // the displays found, for people or as JSON
    OpenInputs openInputs;
    // One sd_notify message to systemd ("STATUS=...", "RELOADING=1", "READY=1"); may be empty.
    std::function<void(const std::string& message)> notify;
    // The spheremap binary, re-executed for the decoder (decoder.hpp) and the bench's cases;
    // only main() knows it is that binary. Empty: images and models are decoded in this
    // process and `bench` refuses (a test that calls runCommandLine is not spheremap, and
    // re-executing it would run the tests again).
    std::filesystem::path self;
};

// Parses argv and runs the chosen command; returns the process exit status.
int runCommandLine(int argc, char** argv, const Platform& platform);

}  // namespace spheremap
