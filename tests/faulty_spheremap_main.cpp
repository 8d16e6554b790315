// spheremap-faulty: app/main.cpp's program with the test faults registered
// (decoder_misbehaviour.hpp), so $SPHEREMAP_DECODER_TEST makes its decoder children, which are
// this binary re-executed (/proc/self/exe), misbehave. Built with the tests only; never installed.
#include "decoder_misbehaviour.hpp"
#include "this_machine.hpp"

int main(int argc, char** argv)
{
    spheremap::testing::useTestDecoderFaults();  // the one line app/main.cpp lacks
    spheremap::ServiceNotifier notifier;
    return spheremap::runCommandLine(argc, argv, spheremap::thisMachine(notifier));
}
