// spheremap: a sphere-mapped object for kiosk displays. See README.md.
#include "this_machine.hpp"

int main(int argc, char** argv)
{
    spheremap::ServiceNotifier notifier;
    return spheremap::runCommandLine(argc, argv, spheremap::thisMachine(notifier));
}
