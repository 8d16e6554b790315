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
    ~SurfacelessDisplay() override
    {
        if (previous_ != EGL_NO_SYNC) eglDestroySync(egl_.display(), previous_);
    }

    // llvmpipe draws on its own threads: with nothing waiting for them, queued frames pile
    // up (tens of KB each, without bound). Each present waits for the frame before it; one
    // frame of lag keeps the threads busy while the next is drawn.
    void present() override
    {
        const EGLSync fence = eglCreateSync(egl_.display(), EGL_SYNC_FENCE, nullptr);
        if (previous_ != EGL_NO_SYNC) {
            eglClientWaitSync(egl_.display(), previous_, EGL_SYNC_FLUSH_COMMANDS_BIT, EGL_FOREVER);
            eglDestroySync(egl_.display(), previous_);
        }
        previous_ = fence;  // EGL_NO_SYNC if fences fail: then nothing waits, as before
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
    EGLSync previous_ = EGL_NO_SYNC;  // the fence after the last frame presented
};

}  // namespace

std::unique_ptr<Display> openSurfacelessDisplay(glm::ivec2 size)
{
    return std::make_unique<SurfacelessDisplay>(size);
}

}  // namespace spheremap
