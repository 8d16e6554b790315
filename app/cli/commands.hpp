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
#include "service_manager.hpp"

namespace spheremap {

struct Settings;

// What only platform/ can do; main() fills it in, so app/ never sees a platform header.
struct Platform {
    OpenDisplay openDisplay;
    std::function<std::string(bool json)> probe;  // the displays found, for people or as JSON
    OpenInputs openInputs;
    CheckDisplay checkDisplay;  // check's look at the cards ([kms] against what is there)
    ServiceManager service;  // what run() tells systemd
    // The spheremap binary, re-executed for the decoder (decoder.hpp) and the bench's cases;
    // only main() knows it is that binary. Empty: images and models are decoded in this
    // process and `bench` refuses (a test that calls runCommandLine is not spheremap, and
    // re-executing it would run the tests again).
    std::filesystem::path self;
};

// Parses argv and runs the chosen command; returns the process exit status.
int runCommandLine(int argc, char** argv, const Platform& platform);

}  // namespace spheremap
