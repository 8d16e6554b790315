// spheremap check: every problem in a settings file and in every file it names, one line
// each, for a person editing the file (or a script). An error is what the show would fall
// back from or leave out; a warning, what will work but wait or differ. Exit 1 on an
// error (or, with --strict, a warning), else 0.
#pragma once

#include <filesystem>
#include <ostream>

#include "display.hpp"
#include "input.hpp"

namespace spheremap {

// The settings kiosk's unit runs with (packaging/spheremap.service).
inline const std::filesystem::path kServiceSettingsFile = "/etc/spheremap.toml";

struct CheckOptions {
    bool strict = false;  // a warning fails too
    // The file is the service's (the default one, or --for-service): the screenshots folder
    // is checked against the unit's sandbox, else for the user who runs check.
    bool forService = false;
};

// What check looks at on this machine, through platform/ (either may be empty: not checked).
struct CheckMachine {
    OpenInputs openInputs;      // the kiosk's own input openers
    CheckDisplay checkDisplay;  // [kms] against the cards here
};

// Checks: the file's mistakes; each environment's maps and the mask decode (through the
// same confined decoder the kiosk uses); the mesh loads; the screenshots folder can be
// written; the keymap's evdev keys are on some input device here, and its GPIO chip and
// lines exist and can be claimed (terminal keys are not checked); [kms]'s card, connector
// and mode are on this machine's cards. Lines go to `out`. `configGiven`: named with
// --config (else the service's file, which may not be there).
int runCheck(const std::filesystem::path& config, bool configGiven, const CheckMachine& machine,
             const CheckOptions& options, std::ostream& out);

}  // namespace spheremap
