// spheremap: a sphere-mapped object for kiosk displays. See README.md.
#include "commands.hpp"
#include "displays.hpp"
#include "inputs.hpp"

int main(int argc, char** argv)
{
    return spheremap::runCommandLine(argc, argv, {spheremap::openDisplay, spheremap::probeDisplays, spheremap::openInputSources});
}
