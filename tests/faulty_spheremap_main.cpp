// spheremap-faulty: app/main.cpp's program with the test faults registered
// (decoder_misbehaviour.hpp), so $SPHEREMAP_DECODER_TEST makes its decoder children, which are
// this binary re-executed, misbehave. Built with the tests only; never installed.
#include "commands.hpp"
#include "decoder_misbehaviour.hpp"
#include "displays.hpp"
#include "inputs.hpp"
#include "service_notify.hpp"

int main(int argc, char** argv)
{
    spheremap::testing::useTestDecoderFaults();  // the one line app/main.cpp lacks
    spheremap::ServiceNotifier notifier;
    // /proc/self/exe, as app/main.cpp: the children are this binary, with its faults.
    return spheremap::runCommandLine(
        argc, argv,
        {.openDisplay = spheremap::openDisplay,
         .probe = spheremap::probeDisplays,
         .openInputs = spheremap::openInputSources,
         .checkDisplay = spheremap::checkKmsSettings,
         .service = notifier.manager(),
         .self = "/proc/self/exe"});
}
