// A script of timed actions for headless runs: "10:NextEnvironment" fires at frame 10,
// "1.5s:ToggleRoughness" at 1.5 seconds, so a render exercises switching as buttons will.
#pragma once

#include <string>
#include <vector>

#include "show.hpp"

namespace spheremap {

struct ScriptedAction {
    long frame = 0;
    Action action{};
};

// Parses entries like "10:NextEnvironment" or "0.5s:toggle-roughness" (comma separated
// or one per element); seconds are turned into frames at `fps`. Sorted by frame, stable.
// Throws InputError naming the bad entry.
std::vector<ScriptedAction> parseScript(const std::vector<std::string>& entries, double fps);

}  // namespace spheremap
