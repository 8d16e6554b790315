// spheremap: a sphere-mapped object for kiosk displays. See README.md.
#include "commands.hpp"
#include "displays.hpp"
#include "inputs.hpp"
#include "service_notify.hpp"

int main(int argc, char** argv)
{
    spheremap::ServiceNotifier notifier;
    // /proc/self/exe, not a path: it stays this binary's file even when a package upgrade
    // replaces /usr/bin/spheremap under a running show, so a decoder always speaks its protocol.
    return spheremap::runCommandLine(
        argc, argv,
        {.openDisplay = spheremap::openDisplay,
         .probe = spheremap::probeDisplays,
         .openInputs = spheremap::openInputSources,
         .checkDisplay = spheremap::checkKmsSettings,
         .service = notifier.manager(),
         .self = "/proc/self/exe"});
}
