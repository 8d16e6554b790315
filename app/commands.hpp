// The commands (run, render, bake, bench) and the command line that picks one.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "display.hpp"

namespace spheremap {

// Opens a display backend by name; main() passes platform/'s openDisplay, so app/ never
// sees a platform header.
using OpenDisplay = std::function<std::unique_ptr<Display>(const std::string& backend, glm::ivec2 size)>;

// Parses argv and runs the chosen command; returns the process exit status.
int runCommandLine(int argc, char** argv, const OpenDisplay& openDisplay);

}  // namespace spheremap
