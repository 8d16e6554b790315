// The machine the program runs on, as main() hands it to the command line: platform/'s
// displays, inputs and service notifier. spheremap-faulty (tests/) is the same program
// with test faults, so it takes it from here too.
#pragma once

#include "commands.hpp"
#include "displays.hpp"
#include "inputs.hpp"
#include "service_notify.hpp"

namespace spheremap {

inline Platform thisMachine(ServiceNotifier& notifier)
{
    // /proc/self/exe, not a path: it stays this binary's file even when a package upgrade
    // replaces /usr/bin/spheremap under a running show, so a decoder always speaks its protocol.
    return {.openDisplay = openDisplay,
            .probe = probeDisplays,
            .openInputs = openInputSources,
            .checkDisplay = checkKmsSettings,
            .service = notifier.manager(),
            .self = "/proc/self/exe"};
}

}  // namespace spheremap
