// Reload (SIGHUP, `ctl reload`): the settings file and every file it names read again
// and applied to the running show, on the same display, without a black frame.
#pragma once

#include <string>
#include <vector>

#include "stage.hpp"
#include "session.hpp"
#include "show.hpp"

namespace spheremap {

// The parts of `next` that differ from `running` and only a restart applies, named as in
// the settings file: the display (display, [kms]: a new modeset) and the inputs
// ([[buttons]], [evdev], [gpio], attract mode: the loop opened them).
std::vector<std::string> changesNeedingRestart(const Settings& running, const Settings& next);

// Reads the settings again (flags still win) and applies them to `stage` and `show`. A
// file with mistakes changes nothing: every mistake is logged, one line each, and the
// running settings stay. Sections that need a restart are logged and keep their running
// values. The environment shown stays if one of that name is still there. Returns true
// when the new settings were applied.
bool reloadShow(const Overrides& overrides, Settings& running, Stage& stage, Show& show);

}  // namespace spheremap
