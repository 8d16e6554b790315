// What the kiosk draws into for one mode: a GBM surface of scanout buffers with an EGL
// window surface on it, and the buffers on screen and queued. The buffers go back, the
// EGL surface goes, then the GBM surface, whenever it goes.
#pragma once

#include <cstdint>
#include <optional>

#include "egl_context.hpp"
#include "kms_handles.hpp"

namespace spheremap {

class GbmWindow {
public:
    // Buffers of width x height (the mode's size, or smaller where the plane scales them);
    // makes `egl` current on the new surface.
    GbmWindow(gbm_device* gbm, const EglContext& egl, std::uint32_t width, std::uint32_t height);
    ~GbmWindow();
    GbmWindow(const GbmWindow&) = delete;
    GbmWindow& operator=(const GbmWindow&) = delete;

    // Swaps and locks the new front buffer (throws on failure).
    gbm_bo* swap();
    void shown(gbm_bo* bo);    // on screen now (a blocking modeset)
    void queued(gbm_bo* bo) { pending_ = bo; }
    void flipped();            // the queued buffer is on screen now
    void refused(gbm_bo* bo);  // not shown after all
    bool pending() const { return pending_ != nullptr; }

    // The framebuffer for a buffer, made once and kept with it: no AddFB per frame.
    static std::uint32_t framebufferFor(int fd, gbm_bo* bo);

private:
    const EglContext& egl_;
    GbmSurface gbmSurface_;
    std::optional<EglWindowSurface> eglSurface_;
    gbm_bo* shown_ = nullptr;
    gbm_bo* pending_ = nullptr;
};

}  // namespace spheremap
