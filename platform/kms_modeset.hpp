// The two ways to put a framebuffer on screen: atomic commits where the driver takes
// them, legacy SetCrtc + PageFlip otherwise (as kmscube does, one small struct each).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <xf86drmMode.h>

namespace spheremap {

class Modesetter {
public:
    virtual ~Modesetter() = default;
    virtual const char* name() const = 0;  // "atomic" or "legacy"
    // A full modeset showing fb; blocking. False with `error` set on failure.
    virtual bool modeset(std::uint32_t fb, const drmModeModeInfo& mode, std::string& error) = 0;
    // Queues fb for the next vblank; a page-flip event carrying `data` follows.
    virtual bool flip(std::uint32_t fb, void* data, std::string& error) = 0;
    // Whether the primary plane shows a width x height buffer scaled to the mode (checked
    // with a TEST_ONLY commit, SRC_* != CRTC_*); false with `why` where it does not.
    virtual bool canScale(std::uint32_t /*width*/, std::uint32_t /*height*/, const drmModeModeInfo& /*mode*/,
                          std::string& why)
    {
        why = std::string(name()) + " modesetting cannot scale a plane";
        return false;
    }
    // The size of the buffers later commits show, scaled to the mode; 0 x 0 = the mode's.
    virtual void setSourceSize(std::uint32_t /*width*/, std::uint32_t /*height*/) {}
};

// nullptr, with `whyNot`, where the driver has no atomic support for this output.
std::unique_ptr<Modesetter> makeAtomicModesetter(int fd, std::uint32_t crtc, std::uint32_t connector, std::string& whyNot);
std::unique_ptr<Modesetter> makeLegacyModesetter(int fd, std::uint32_t crtc, std::uint32_t connector);

}  // namespace spheremap
