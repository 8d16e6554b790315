// The fake's GBM (a device on the card, surfaces of three scanout buffers) and EGL (one
// display on the GBM device, two configs of which one has the scanout format, contexts,
// window surfaces on GBM surfaces, swaps that hand GBM a front buffer).
#include "fake_kms.hpp"

#include <cerrno>
#include <cstring>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <gbm.h>

using spheremap::fake::Kms;

struct gbm_device {
    int fd;
    int surfaces = 0;
};
struct gbm_surface;
struct gbm_bo {
    gbm_surface* surface;
    std::uint32_t handle, width, height;
    bool locked = false;
    void* userData = nullptr;
    void (*destroyUserData)(gbm_bo*, void*) = nullptr;
};
struct gbm_surface {
    gbm_device* device;
    std::uint32_t width = 0, height = 0;
    gbm_bo* buffers[3] = {};
    bool frontReady = false;  // swapped, not yet locked
    int eglSurfaces = 0;
};

namespace {

struct EglSurface {
    gbm_surface* window;
};

const EGLConfig kArgbConfig = reinterpret_cast<EGLConfig>(std::uintptr_t(1));
const EGLConfig kXrgbConfig = reinterpret_cast<EGLConfig>(std::uintptr_t(2));

EGLBoolean eglFailed(EGLint error)
{
    Kms::active().eglError = error;
    return EGL_FALSE;
}

bool isDisplay(EGLDisplay display) { return display == static_cast<EGLDisplay>(&Kms::active().eglDisplay); }

EGLDisplay fakeGetPlatformDisplay(EGLenum platform, void* native, const EGLint*)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglGetPlatformDisplayEXT")) return kms.eglError = EGL_BAD_PARAMETER, EGL_NO_DISPLAY;
    if (platform != EGL_PLATFORM_GBM_KHR || !kms.live.count(native)) kms.misuse("eglGetPlatformDisplayEXT without a GBM device");
    return &kms.eglDisplay;
}

}  // namespace

extern "C" {

// --- GBM ---

gbm_device* __wrap_gbm_create_device(int fd)
{
    Kms& kms = Kms::active();
    if (kms.fails("gbm_create_device")) return errno = ENOMEM, nullptr;
    if (!kms.isCard(fd)) kms.misuse("gbm_create_device on a descriptor that is no open card");
    auto* device = kms.acquire<gbm_device>("gbm_device");
    device->fd = fd;
    kms.event("gbm_create_device");
    return device;
}
void __wrap_gbm_device_destroy(gbm_device* device)
{
    Kms& kms = Kms::active();
    if (device && device->surfaces) kms.misuse("gbm_device_destroy with surfaces left");
    kms.event("gbm_device_destroy");
    kms.release(device, "gbm_device");
}
int __wrap_gbm_device_get_fd(gbm_device* device) { return device->fd; }

gbm_surface* __wrap_gbm_surface_create(gbm_device* device, std::uint32_t width, std::uint32_t height, std::uint32_t format,
                                       std::uint32_t flags)
{
    Kms& kms = Kms::active();
    if (kms.fails("gbm_surface_create")) return errno = ENOMEM, nullptr;
    if (!kms.live.count(device)) kms.misuse("gbm_surface_create on a device that is not there");
    if (format != GBM_FORMAT_XRGB8888 || !(flags & GBM_BO_USE_SCANOUT)) kms.misuse("a surface that cannot be scanned out");
    auto* surface = kms.acquire<gbm_surface>("gbm_surface");
    *surface = {device, width, height, {}, false, 0};
    for (auto*& buffer : surface->buffers) buffer = new gbm_bo{surface, kms.nextHandle++, width, height};
    ++device->surfaces;
    kms.surfaceWidth = width, kms.surfaceHeight = height;
    kms.event("gbm_surface_create");
    return surface;
}
void __wrap_gbm_surface_destroy(gbm_surface* surface)
{
    Kms& kms = Kms::active();
    if (!surface) return;
    if (surface->eglSurfaces) kms.misuse("gbm_surface_destroy under a live EGL surface");
    for (gbm_bo* buffer : surface->buffers) {
        if (buffer->locked) kms.misuse("gbm_surface_destroy with a buffer still locked");
        if (buffer->destroyUserData) buffer->destroyUserData(buffer, buffer->userData);  // as Mesa does
        delete buffer;
    }
    --surface->device->surfaces;
    kms.event("gbm_surface_destroy");
    kms.release(surface, "gbm_surface");
}

gbm_bo* __wrap_gbm_surface_lock_front_buffer(gbm_surface* surface)
{
    Kms& kms = Kms::active();
    if (kms.fails("gbm_surface_lock_front_buffer")) return nullptr;
    if (!surface->frontReady) {
        kms.misuse("gbm_surface_lock_front_buffer without a swap");
        return nullptr;
    }
    for (gbm_bo* buffer : surface->buffers)
        if (!buffer->locked) {
            buffer->locked = true;
            surface->frontReady = false;
            return buffer;
        }
    kms.misuse("every buffer of the surface locked");
    return nullptr;
}
void __wrap_gbm_surface_release_buffer(gbm_surface* surface, gbm_bo* buffer)
{
    if (buffer->surface != surface || !buffer->locked) Kms::active().misuse("released a buffer that was not locked");
    buffer->locked = false;
}

union gbm_bo_handle __wrap_gbm_bo_get_handle(gbm_bo* buffer)
{
    gbm_bo_handle handle{};
    handle.u32 = buffer->handle;
    return handle;
}
std::uint32_t __wrap_gbm_bo_get_stride(gbm_bo* buffer) { return buffer->width * 4; }
std::uint32_t __wrap_gbm_bo_get_width(gbm_bo* buffer) { return buffer->width; }
std::uint32_t __wrap_gbm_bo_get_height(gbm_bo* buffer) { return buffer->height; }
gbm_device* __wrap_gbm_bo_get_device(gbm_bo* buffer) { return buffer->surface->device; }
void* __wrap_gbm_bo_get_user_data(gbm_bo* buffer) { return buffer->userData; }
void __wrap_gbm_bo_set_user_data(gbm_bo* buffer, void* data, void (*destroy)(gbm_bo*, void*))
{
    buffer->userData = data;
    buffer->destroyUserData = destroy;
}

// --- EGL ---

__eglMustCastToProperFunctionPointerType __wrap_eglGetProcAddress(const char* name)
{
    Kms& kms = Kms::active();
    if (std::strcmp(name, "eglGetPlatformDisplayEXT") != 0) return nullptr;
    if (kms.fails("eglGetProcAddress eglGetPlatformDisplayEXT")) return nullptr;
    return reinterpret_cast<__eglMustCastToProperFunctionPointerType>(fakeGetPlatformDisplay);
}

EGLBoolean __wrap_eglInitialize(EGLDisplay display, EGLint*, EGLint*)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglInitialize")) return eglFailed(EGL_NOT_INITIALIZED);
    if (!isDisplay(display)) return eglFailed(EGL_BAD_DISPLAY);
    ++kms.eglInitialized;
    kms.event("eglInitialize");
    return EGL_TRUE;
}
EGLBoolean __wrap_eglTerminate(EGLDisplay display)
{
    Kms& kms = Kms::active();
    if (!isDisplay(display) || kms.eglInitialized <= 0) return eglFailed(EGL_BAD_DISPLAY);
    --kms.eglInitialized;
    kms.event("eglTerminate");
    return EGL_TRUE;
}
EGLBoolean __wrap_eglBindAPI(EGLenum api)
{
    if (Kms::active().fails("eglBindAPI")) return eglFailed(EGL_BAD_PARAMETER);
    return api == EGL_OPENGL_ES_API ? EGL_TRUE : eglFailed(EGL_BAD_PARAMETER);
}
EGLBoolean __wrap_eglChooseConfig(EGLDisplay display, const EGLint*, EGLConfig* configs, EGLint size, EGLint* count)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglChooseConfig")) return eglFailed(EGL_BAD_ATTRIBUTE);
    if (!isDisplay(display) || kms.eglInitialized <= 0) return eglFailed(EGL_NOT_INITIALIZED);
    *count = std::min<EGLint>(size, 2);
    if (*count > 0) configs[0] = kArgbConfig;  // the scanout format is not the first offered
    if (*count > 1) configs[1] = kXrgbConfig;
    return EGL_TRUE;
}
EGLBoolean __wrap_eglGetConfigAttrib(EGLDisplay, EGLConfig config, EGLint attribute, EGLint* value)
{
    if (Kms::active().fails("eglGetConfigAttrib")) return eglFailed(EGL_BAD_CONFIG);
    if (attribute != EGL_NATIVE_VISUAL_ID) return eglFailed(EGL_BAD_ATTRIBUTE);
    *value = config == kXrgbConfig ? GBM_FORMAT_XRGB8888 : GBM_FORMAT_ARGB8888;
    return EGL_TRUE;
}
EGLContext __wrap_eglCreateContext(EGLDisplay display, EGLConfig config, EGLContext, const EGLint*)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglCreateContext")) return eglFailed(EGL_BAD_ALLOC), EGL_NO_CONTEXT;
    if (!isDisplay(display) || config != kXrgbConfig) kms.misuse("eglCreateContext with a display or config not chosen");
    kms.event("eglCreateContext");
    return kms.acquire<char>("EGLContext");
}
EGLBoolean __wrap_eglDestroyContext(EGLDisplay, EGLContext context)
{
    Kms& kms = Kms::active();
    kms.event("eglDestroyContext");
    return kms.release(static_cast<char*>(context), "EGLContext") ? EGL_TRUE : eglFailed(EGL_BAD_CONTEXT);
}
EGLBoolean __wrap_eglMakeCurrent(EGLDisplay display, EGLSurface draw, EGLSurface read, EGLContext context)
{
    Kms& kms = Kms::active();
    if (context != EGL_NO_CONTEXT && kms.fails(draw == EGL_NO_SURFACE ? "eglMakeCurrent without a surface" : "eglMakeCurrent"))
        return eglFailed(EGL_BAD_ACCESS);
    if (!isDisplay(display) || draw != read) return eglFailed(EGL_BAD_MATCH);
    if (context != EGL_NO_CONTEXT && !kms.live.count(context)) return eglFailed(EGL_BAD_CONTEXT);
    if (draw != EGL_NO_SURFACE && !kms.live.count(draw)) return eglFailed(EGL_BAD_SURFACE);
    kms.currentContext = context;
    kms.currentSurface = context == EGL_NO_CONTEXT ? EGL_NO_SURFACE : draw;
    return EGL_TRUE;
}
EGLSurface __wrap_eglCreateWindowSurface(EGLDisplay, EGLConfig config, EGLNativeWindowType window, const EGLint*)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglCreateWindowSurface")) return eglFailed(EGL_BAD_ALLOC), EGL_NO_SURFACE;
    auto* native = reinterpret_cast<gbm_surface*>(window);
    if (config != kXrgbConfig || !kms.live.count(native)) {
        kms.misuse("eglCreateWindowSurface on something that is no GBM surface, or with another config");
        return eglFailed(EGL_BAD_NATIVE_WINDOW), EGL_NO_SURFACE;
    }
    ++native->eglSurfaces;
    kms.event("eglCreateWindowSurface");
    auto* surface = kms.acquire<EglSurface>("EGLSurface");
    surface->window = native;
    return surface;
}
EGLBoolean __wrap_eglDestroySurface(EGLDisplay, EGLSurface surface)
{
    Kms& kms = Kms::active();
    if (kms.currentSurface == surface) kms.misuse("eglDestroySurface on the current surface");
    auto* fakeSurface = static_cast<EglSurface*>(surface);
    if (!kms.live.count(surface)) return eglFailed(EGL_BAD_SURFACE);
    --fakeSurface->window->eglSurfaces;
    kms.event("eglDestroySurface");
    kms.release(fakeSurface, "EGLSurface");
    return EGL_TRUE;
}
EGLBoolean __wrap_eglSwapBuffers(EGLDisplay, EGLSurface surface)
{
    Kms& kms = Kms::active();
    if (kms.fails("eglSwapBuffers")) return eglFailed(EGL_BAD_ALLOC);
    if (surface == EGL_NO_SURFACE || kms.currentSurface != surface) {
        kms.misuse("eglSwapBuffers on a surface that is not current");
        return eglFailed(EGL_BAD_SURFACE);
    }
    static_cast<EglSurface*>(surface)->window->frontReady = true;
    return EGL_TRUE;
}
EGLint __wrap_eglGetError()
{
    Kms& kms = Kms::active();
    const EGLint error = kms.eglError;
    kms.eglError = EGL_SUCCESS;
    return error;
}

}  // extern "C"
