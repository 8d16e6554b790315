// Headless display: Mesa's EGL surfaceless platform, no window and no device; the app
// draws into its own framebuffer object. Works on llvmpipe with no GPU at all.
#include <cstring>
#include <stdexcept>
#include <string>

#include "displays.hpp"
#include "egl_context.hpp"

namespace spheremap {

namespace {

void requireSurfacelessPlatform()
{
    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!clientExtensions || !std::strstr(clientExtensions, "EGL_MESA_platform_surfaceless"))
        throw std::runtime_error("EGL has no surfaceless platform (install Mesa: libegl-mesa0)");
}

class SurfacelessDisplay final : public Display {
public:
    explicit SurfacelessDisplay(glm::ivec2 size)
        : size_(size), egl_((requireSurfacelessPlatform(), EglCalls::real()), EGL_PLATFORM_SURFACELESS_MESA,
                            EGL_DEFAULT_DISPLAY, {}, "the surfaceless platform")
    {
    }

    std::string name() const override { return "surfaceless"; }
    glm::ivec2 size() const override { return size_; }
    GetProcAddress procAddress() const override
    {
        return [](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); };
    }
    bool offscreen() const override { return true; }

private:
    glm::ivec2 size_;
    EglContext egl_;
};

}  // namespace

std::unique_ptr<Display> openSurfacelessDisplay(glm::ivec2 size)
{
    return std::make_unique<SurfacelessDisplay>(size);
}

}  // namespace spheremap
