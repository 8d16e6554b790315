#include "kms_window.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spheremap {

GbmWindow::GbmWindow(gbm_device* gbm, const EglContext& egl, std::uint32_t width, std::uint32_t height)
    : egl_(egl), gbmSurface_(gbm_surface_create(gbm, width, height, GBM_FORMAT_XRGB8888,
                                                GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING))
{
    if (!gbmSurface_) throw std::runtime_error("gbm_surface_create failed");
    eglSurface_.emplace(egl, reinterpret_cast<EGLNativeWindowType>(gbmSurface_.get()));
    egl.makeCurrent(eglSurface_->handle());
}

GbmWindow::~GbmWindow()
{
    eglSurface_.reset();
    if (pending_) gbm_surface_release_buffer(gbmSurface_.get(), pending_);
    if (shown_) gbm_surface_release_buffer(gbmSurface_.get(), shown_);
}

gbm_bo* GbmWindow::swap()
{
    if (!egl_.calls().swapBuffers(egl_.display(), eglSurface_->handle())) throw std::runtime_error(egl_.errorText("eglSwapBuffers"));
    gbm_bo* bo = gbm_surface_lock_front_buffer(gbmSurface_.get());
    if (!bo) throw std::runtime_error("gbm_surface_lock_front_buffer failed");
    return bo;
}

void GbmWindow::shown(gbm_bo* bo)
{
    if (shown_) gbm_surface_release_buffer(gbmSurface_.get(), shown_);
    shown_ = bo;
}

void GbmWindow::flipped()
{
    if (!pending_) return;
    shown(pending_);
    pending_ = nullptr;
}

void GbmWindow::refused(gbm_bo* bo) { gbm_surface_release_buffer(gbmSurface_.get(), bo); }

std::uint32_t GbmWindow::framebufferFor(int fd, gbm_bo* bo)
{
    if (void* cached = gbm_bo_get_user_data(bo)) return std::uint32_t(reinterpret_cast<std::uintptr_t>(cached));
    const std::uint32_t handles[4] = {gbm_bo_get_handle(bo).u32}, pitches[4] = {gbm_bo_get_stride(bo)}, offsets[4] = {};
    std::uint32_t fb = 0;
    if (drmModeAddFB2(fd, gbm_bo_get_width(bo), gbm_bo_get_height(bo), GBM_FORMAT_XRGB8888, handles, pitches, offsets, &fb, 0) != 0)
        throw std::runtime_error(std::string("drmModeAddFB2 failed: ") + std::strerror(errno));
    gbm_bo_set_user_data(bo, reinterpret_cast<void*>(std::uintptr_t(fb)), [](gbm_bo* b, void* data) {
        drmModeRmFB(gbm_device_get_fd(gbm_bo_get_device(b)), std::uint32_t(reinterpret_cast<std::uintptr_t>(data)));
    });
    return fb;
}

}  // namespace spheremap
