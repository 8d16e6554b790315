#include "egl_context.hpp"

#include <cstdio>
#include <stdexcept>

namespace spheremap {

EglCalls EglCalls::real()
{
    EglCalls calls;
    calls.getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    calls.initialize = eglInitialize;
#ifdef SPHEREMAP_SANITIZE
    // eglTerminate unloads the DRI driver, which LeakSanitizer then reports as a leak it
    // cannot symbolise; the process exits right after anyway.
    calls.terminate = [](EGLDisplay) -> EGLBoolean { return EGL_TRUE; };
#else
    calls.terminate = eglTerminate;
#endif
    calls.bindApi = eglBindAPI;
    calls.chooseConfig = eglChooseConfig;
    calls.getConfigAttrib = eglGetConfigAttrib;
    calls.createContext = eglCreateContext;
    calls.destroyContext = eglDestroyContext;
    calls.makeCurrent = eglMakeCurrent;
    calls.createWindowSurface = eglCreateWindowSurface;
    calls.destroySurface = eglDestroySurface;
    calls.swapBuffers = eglSwapBuffers;
    calls.getError = eglGetError;
    return calls;
}

EglContext::Display::~Display()
{
    if (handle == EGL_NO_DISPLAY) return;
    calls.makeCurrent(handle, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    calls.terminate(handle);
}

EglContext::Context::~Context()
{
    if (handle != EGL_NO_CONTEXT) calls.destroyContext(display, handle);
}

std::string EglContext::errorText(const std::string& what) const
{
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", unsigned(calls_.getError()));
    return what + " failed (EGL error " + code + ")";
}

EglContext::EglContext(const EglCalls& calls, EGLenum platform, void* native, const EglConfigRequest& request,
                       const std::string& what)
    : calls_(calls)
{
    if (!calls_.getPlatformDisplay)
        throw std::runtime_error("EGL has no eglGetPlatformDisplayEXT (install Mesa's EGL: libegl-mesa0)");
    const EGLDisplay display = calls_.getPlatformDisplay(platform, native, nullptr);
    if (display == EGL_NO_DISPLAY) throw std::runtime_error(errorText("eglGetPlatformDisplayEXT on " + what));
    if (!calls_.initialize(display, nullptr, nullptr)) throw std::runtime_error(errorText("eglInitialize on " + what));
    display_.handle = display;
    if (!calls_.bindApi(EGL_OPENGL_ES_API)) throw std::runtime_error(errorText("eglBindAPI (OpenGL ES)"));

    // With a window: a config whose native format is the scanout format, multisampled if
    // offered. Without: EGL_KHR_no_config_context, we render into an FBO.
    config_ = request.window ? nullptr : EGL_NO_CONFIG_KHR;
    for (const int wanted : {request.samples, 0}) {
        if (!request.window) break;
        const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_WINDOW_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_ES2_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_DEPTH_SIZE, 16,
                                     EGL_SAMPLE_BUFFERS, wanted > 0 ? 1 : 0, EGL_SAMPLES, wanted, EGL_NONE};
        EGLConfig configs[64];
        EGLint count = 0;
        if (!calls_.chooseConfig(display, attributes, configs, 64, &count)) throw std::runtime_error(errorText("eglChooseConfig"));
        for (EGLint i = 0; i < count && !config_; ++i) {
            EGLint visual = 0;
            if (calls_.getConfigAttrib(display, configs[i], EGL_NATIVE_VISUAL_ID, &visual) && visual == request.nativeVisual)
                config_ = configs[i], samples_ = wanted;
        }
        if (config_ || wanted == 0) break;
    }
    if (request.window && !config_) throw std::runtime_error("no EGL config on " + what + " for XRGB8888 with GLES 2");

    const EGLint contextAttributes[] = {EGL_CONTEXT_CLIENT_VERSION, 2, EGL_NONE};
    const EGLContext context = calls_.createContext(display, config_, EGL_NO_CONTEXT, contextAttributes);
    if (context == EGL_NO_CONTEXT) throw std::runtime_error(errorText("eglCreateContext (GLES 2)"));
    context_.display = display;
    context_.handle = context;
    makeCurrent(EGL_NO_SURFACE);
}

EglContext::~EglContext() = default;  // the context goes first, then the display (member order)

void EglContext::makeCurrent(EGLSurface surface) const
{
    if (!calls_.makeCurrent(display_.handle, surface, surface, context_.handle))
        throw std::runtime_error(errorText(surface == EGL_NO_SURFACE ? "eglMakeCurrent without a surface" : "eglMakeCurrent"));
}

EglWindowSurface::EglWindowSurface(const EglContext& context, EGLNativeWindowType window) : context_(context)
{
    surface_ = context.calls().createWindowSurface(context.display(), context.config(), window, nullptr);
    if (surface_ == EGL_NO_SURFACE) throw std::runtime_error(context.errorText("eglCreateWindowSurface"));
}

EglWindowSurface::~EglWindowSurface()
{
    // Not current any more before it goes; the context stays current without a surface.
    context_.calls().makeCurrent(context_.display(), EGL_NO_SURFACE, EGL_NO_SURFACE, context_.context());
    context_.calls().destroySurface(context_.display(), surface_);
}

}  // namespace spheremap
