// Headless display: Mesa's EGL surfaceless platform, no window and no device; the app
// draws into its own framebuffer object. Works on llvmpipe with no GPU at all.
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "displays.hpp"
#include "egl_error.hpp"

namespace spheremap {

namespace {

class SurfacelessDisplay final : public Display {
public:
    explicit SurfacelessDisplay(glm::ivec2 size) : size_(size)
    {
        const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!clientExtensions || !std::strstr(clientExtensions, "EGL_MESA_platform_surfaceless"))
            throw std::runtime_error("EGL has no surfaceless platform (install Mesa: libegl-mesa0)");
        auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
            eglGetProcAddress("eglGetPlatformDisplayEXT"));
        display_ = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr))
            throw std::runtime_error(eglErrorText("eglInitialize on the surfaceless platform"));
        if (!eglBindAPI(EGL_OPENGL_ES_API)) throw std::runtime_error(eglErrorText("eglBindAPI"));
        const EGLint contextAttributes[] = {EGL_CONTEXT_CLIENT_VERSION, 2, EGL_NONE};
        // No config: EGL_KHR_no_config_context; we render into an FBO, not a surface.
        context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, contextAttributes);
        if (context_ == EGL_NO_CONTEXT) throw std::runtime_error(eglErrorText("eglCreateContext (GLES 2)"));
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
            throw std::runtime_error(eglErrorText("eglMakeCurrent without a surface"));
        finish_ = reinterpret_cast<void (*)()>(eglGetProcAddress("glFinish"));
        if (!finish_) throw std::runtime_error("EGL has no glFinish for GLES 2");
    }

    ~SurfacelessDisplay() override
    {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, context_);
#ifndef SPHEREMAP_SANITIZE
        // eglTerminate unloads the DRI driver, which LeakSanitizer then reports as a
        // leak it cannot symbolise (docs/platform-notes.md, Headless Mesa); the process exits right after anyway.
        eglTerminate(display_);
#endif
    }

    std::string name() const override { return "surfaceless"; }
    glm::ivec2 size() const override { return size_; }
    GetProcAddress procAddress() const override
    {
        return [](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); };
    }
    bool offscreen() const override { return true; }
    // Back-pressure: nothing else waits for llvmpipe, and without it a long run queues
    // frames faster than they are drawn (tens of KB a frame, measured by test_soak).
    void present() override { finish_(); }

private:
    glm::ivec2 size_;
    void (*finish_)() = nullptr;
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<Display> openSurfacelessDisplay(glm::ivec2 size)
{
    return std::make_unique<SurfacelessDisplay>(size);
}

}  // namespace spheremap
