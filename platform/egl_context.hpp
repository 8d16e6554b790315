// One EGL context for the displays that use EGL (surfaceless, KMS): the display, a config
// where a window surface needs one, a GLES 2 context, made current. Every call is
// checked (one line naming the step and EGL's error code); whatever was acquired before
// a failing step is released, so a throw half-way leaks nothing. The entry points come
// from a table so that tests can make each step fail (tests/test_egl_context.cpp).
#pragma once

#include <string>

#include <EGL/egl.h>
#include <EGL/eglext.h>

namespace spheremap {

struct EglCalls {
    // eglGetPlatformDisplayEXT, looked up at run time: null where EGL lacks it.
    PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay = nullptr;
    decltype(&eglInitialize) initialize = nullptr;
    decltype(&eglTerminate) terminate = nullptr;
    decltype(&eglBindAPI) bindApi = nullptr;
    decltype(&eglChooseConfig) chooseConfig = nullptr;
    decltype(&eglGetConfigAttrib) getConfigAttrib = nullptr;
    decltype(&eglCreateContext) createContext = nullptr;
    decltype(&eglDestroyContext) destroyContext = nullptr;
    decltype(&eglMakeCurrent) makeCurrent = nullptr;
    decltype(&eglCreateWindowSurface) createWindowSurface = nullptr;
    decltype(&eglDestroySurface) destroySurface = nullptr;
    decltype(&eglSwapBuffers) swapBuffers = nullptr;
    decltype(&eglGetError) getError = nullptr;

    static EglCalls real();
};

struct EglConfigRequest {
    bool window = false;      // false: no config at all (EGL_KHR_no_config_context), FBO rendering only
    EGLint nativeVisual = 0;  // with a window: the config's native format (GBM's XRGB8888)
    int samples = 0;          // multisampling wanted; falls back to none
};

class EglContext {
public:
    // `what` names the platform in messages ("the surfaceless platform", "GBM").
    EglContext(const EglCalls& calls, EGLenum platform, void* native, const EglConfigRequest& request,
               const std::string& what);
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    EGLDisplay display() const { return display_.handle; }
    EGLConfig config() const { return config_; }
    EGLContext context() const { return context_.handle; }
    int samples() const { return samples_; }
    const EglCalls& calls() const { return calls_; }
    // Current on `surface` (EGL_NO_SURFACE: none, textures can load meanwhile); throws.
    void makeCurrent(EGLSurface surface) const;
    std::string errorText(const std::string& what) const;

private:
    struct Display {  // initialised, terminated on the way out
        const EglCalls& calls;
        EGLDisplay handle = EGL_NO_DISPLAY;
        ~Display();
    };
    struct Context {
        const EglCalls& calls;
        EGLDisplay display = EGL_NO_DISPLAY;
        EGLContext handle = EGL_NO_CONTEXT;
        ~Context();
    };

    EglCalls calls_;
    Display display_{calls_};
    EGLConfig config_ = nullptr;
    int samples_ = 0;
    Context context_{calls_};
};

// A window surface of an EglContext, destroyed with it (before the native window).
class EglWindowSurface {
public:
    EglWindowSurface(const EglContext& context, EGLNativeWindowType window);
    ~EglWindowSurface();
    EglWindowSurface(const EglWindowSurface&) = delete;
    EglWindowSurface& operator=(const EglWindowSurface&) = delete;
    EGLSurface handle() const { return surface_; }

private:
    const EglContext& context_;
    EGLSurface surface_ = EGL_NO_SURFACE;
};

}  // namespace spheremap
