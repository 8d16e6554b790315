// spheremap check: every problem in a settings file and in every file it names, one line
// each, for a person editing the file (or a script): exit 0 when there is none, else 1.
#pragma once

#include <filesystem>
#include <ostream>

#include "input.hpp"

namespace spheremap {

// The settings kiosk's unit runs with (packaging/spheremap.service).
inline const std::filesystem::path kServiceSettingsFile = "/etc/spheremap.toml";

// Checks: the file's mistakes; each environment's maps and the mask decode (through the
// same confined decoder the kiosk uses); the mesh loads; the keymap's evdev keys are on
// some input device here, and its GPIO chip and lines exist and can be claimed (through
// `openInputs`, the kiosk's own openers; terminal keys are not checked). Lines go to `out`.
// `configGiven`: named with --config (else the service's file, which may not be there).
int runCheck(const std::filesystem::path& config, bool configGiven, const OpenInputs& openInputs, std::ostream& out);

}  // namespace spheremap
