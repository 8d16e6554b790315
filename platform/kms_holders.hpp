// Who else has a DRM card open: named in the line that says why the show cannot take the
// screen (a display manager, a compositor, another kiosk), with the unit that runs it.
#pragma once

#include <filesystem>
#include <string>

#include <sys/types.h>

namespace spheremap {

// "lightdm (pid 612, lightdm.service), Xorg (pid 700, lightdm.service)": every process
// but `self` with `card` open, found through `proc`'s fd links; "" when none is found
// (another user's processes are not readable without privileges).
std::string cardHolders(const std::string& card, const std::filesystem::path& proc = "/proc", pid_t self = -1);

// cardHolders(), or when it finds none (the unit's ProtectProc=invisible hides other
// users' processes) what may be known instead: the display manager enabled, if any
// (`displayManager`, the link systemctl enable makes), and the command that lists them.
std::string describeHolders(const std::string& card, const std::filesystem::path& proc = "/proc",
                            const std::filesystem::path& displayManager = "/etc/systemd/system/display-manager.service");

}  // namespace spheremap
