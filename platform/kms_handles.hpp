// Owning types for the DRM and GBM handles: each is released exactly once, in reverse
// order of acquisition, also when a constructor throws half-way.
#pragma once

#include <cstdint>
#include <memory>

#include <gbm.h>
#include <unistd.h>
#include <xf86drmMode.h>

namespace spheremap {

// unique_ptr for a libdrm object with its free function: DrmPtr<drmModeRes, drmModeFreeResources>.
template <typename T, void (*Free)(T*)>
struct DrmFree {
    void operator()(T* p) const { Free(p); }
};
template <typename T, void (*Free)(T*)>
using DrmPtr = std::unique_ptr<T, DrmFree<T, Free>>;

using GbmDevice = DrmPtr<gbm_device, gbm_device_destroy>;
using GbmSurface = DrmPtr<gbm_surface, gbm_surface_destroy>;

// An open file descriptor (a DRM card).
class UniqueFd {
public:
    explicit UniqueFd(int fd = -1) : fd_(fd) {}
    ~UniqueFd()
    {
        if (fd_ >= 0) close(fd_);
    }
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    UniqueFd(UniqueFd&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    UniqueFd& operator=(UniqueFd&& other) noexcept
    {
        if (this != &other) reset(other.release());
        return *this;
    }
    int get() const { return fd_; }
    int release()
    {
        const int fd = fd_;
        fd_ = -1;
        return fd;
    }
    void reset(int fd)
    {
        if (fd_ >= 0) close(fd_);
        fd_ = fd;
    }

private:
    int fd_;
};

// The CRTC as we found it (fbcon's framebuffer, usually), put back on the way out.
class SavedCrtc {
public:
    SavedCrtc(int fd, std::uint32_t crtc, std::uint32_t connector)
        : fd_(fd), connector_(connector), crtc_(drmModeGetCrtc(fd, crtc))
    {
    }
    ~SavedCrtc()
    {
        if (crtc_ && crtc_->mode_valid)
            drmModeSetCrtc(fd_, crtc_->crtc_id, crtc_->buffer_id, crtc_->x, crtc_->y, &connector_, 1, &crtc_->mode);
    }
    SavedCrtc(const SavedCrtc&) = delete;
    SavedCrtc& operator=(const SavedCrtc&) = delete;

private:
    int fd_;
    std::uint32_t connector_;
    DrmPtr<drmModeCrtc, drmModeFreeCrtc> crtc_;
};

}  // namespace spheremap
