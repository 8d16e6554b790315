// Display power on KMS (DPMS off/on). Atomic: ACTIVE on the CRTC, its mode and planes
// kept, so coming back is the next full modeset with the current buffer. Legacy: the
// connector's DPMS property.
#pragma once

#include <cstdint>
#include <string>

namespace spheremap {

// False with `error` set when the driver refuses.
bool setOutputActive(int fd, std::uint32_t crtc, std::uint32_t connector, bool atomic, bool active, std::string& error);

}  // namespace spheremap
