// A script for headless runs: timed actions ("10:NextEnvironment" fires at frame 10,
// "1.5s:ToggleRoughness" at 1.5 seconds) and timed touches ("1s:drag 0.3 0.5 0.7 0.5 0.4"),
// so a render exercises switching as buttons will and shows what a visitor's gesture does,
// frame for frame. Touches go through the same gesture rules as a real panel's.
#pragma once

#include <string>
#include <vector>

#include "show.hpp"
#include "touch.hpp"

namespace spheremap {

struct ScriptedAction {
    long frame = 0;
    Action action{};
};

// What the panel reports at a frame (time: the frame's, frame / fps).
struct ScriptedTouch {
    long frame = 0;
    TouchFrame report;
};

struct Script {
    std::vector<ScriptedAction> actions;  // sorted by frame, stable
    std::vector<ScriptedTouch> touches;   // sorted by frame; gestures may not overlap
    bool empty() const { return actions.empty() && touches.empty(); }
};

// Entries are WHEN:WHAT, comma separated or one per element. WHEN is a frame number or
// seconds ("1.5s", turned into frames at `fps`). WHAT is an action's name, or a touch with
// the screen's fractions (0 0: top left, 1 1: bottom right) and seconds:
//   tap X Y | double-tap X Y | long-press X Y | drag X1 Y1 X2 Y2 SECONDS (comes to rest,
//   then lifts) | flick X1 Y1 X2 Y2 SECONDS (lifts moving) | pinch X Y FROM TO SECONDS
//   (two fingers FROM apart spread to TO apart) | swipe left|right|up|down (from the edge)
// Throws InputError naming the bad entry.
Script parseScript(const std::vector<std::string>& entries, double fps);

}  // namespace spheremap
