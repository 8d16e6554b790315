#include "kms_modeset.hpp"

#include <cerrno>
#include <cstring>
#include <map>

#include <drm_fourcc.h>
#include <xf86drm.h>

#include "kms_handles.hpp"

namespace spheremap {

namespace {

std::string errnoText(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

class LegacyModesetter final : public Modesetter {
public:
    LegacyModesetter(int fd, std::uint32_t crtc, std::uint32_t connector) : fd_(fd), crtc_(crtc), connector_(connector) {}
    const char* name() const override { return "legacy"; }
    bool modeset(std::uint32_t fb, const drmModeModeInfo& mode, std::string& error) override
    {
        drmModeModeInfo copy = mode;
        if (drmModeSetCrtc(fd_, crtc_, fb, 0, 0, &connector_, 1, &copy) == 0) return true;
        error = errnoText("drmModeSetCrtc");
        return false;
    }
    bool flip(std::uint32_t fb, void* data, std::string& error) override
    {
        if (drmModePageFlip(fd_, crtc_, fb, DRM_MODE_PAGE_FLIP_EVENT, data) == 0) return true;
        error = errnoText("drmModePageFlip");
        return false;
    }

private:
    int fd_;
    std::uint32_t crtc_, connector_;
};

// Property ids by name, for one object.
std::map<std::string, std::uint32_t> propertyIds(int fd, std::uint32_t object, std::uint32_t type)
{
    std::map<std::string, std::uint32_t> ids;
    drmModeObjectPropertiesPtr props = drmModeObjectGetProperties(fd, object, type);
    if (!props) return ids;
    for (std::uint32_t i = 0; i < props->count_props; ++i)
        if (drmModePropertyPtr prop = drmModeGetProperty(fd, props->props[i])) {
            ids[prop->name] = prop->prop_id;
            drmModeFreeProperty(prop);
        }
    drmModeFreeObjectProperties(props);
    return ids;
}

// The primary plane that can scan out on this CRTC.
std::uint32_t primaryPlane(int fd, std::uint32_t crtc)
{
    int crtcIndex = -1;
    if (const DrmPtr<drmModeRes, drmModeFreeResources> resources{drmModeGetResources(fd)})
        for (int i = 0; i < resources->count_crtcs; ++i)
            if (resources->crtcs[i] == crtc) crtcIndex = i;
    const DrmPtr<drmModePlaneRes, drmModeFreePlaneResources> planes{drmModeGetPlaneResources(fd)};
    if (!planes || crtcIndex < 0) return 0;
    for (std::uint32_t i = 0; i < planes->count_planes; ++i) {
        const DrmPtr<drmModePlane, drmModeFreePlane> plane{drmModeGetPlane(fd, planes->planes[i])};
        if (!plane || !(plane->possible_crtcs & (1u << crtcIndex))) continue;
        const DrmPtr<drmModeObjectProperties, drmModeFreeObjectProperties> props{
            drmModeObjectGetProperties(fd, plane->plane_id, DRM_MODE_OBJECT_PLANE)};
        for (std::uint32_t p = 0; props && p < props->count_props; ++p) {
            const DrmPtr<drmModePropertyRes, drmModeFreeProperty> prop{drmModeGetProperty(fd, props->props[p])};
            if (prop && std::strcmp(prop->name, "type") == 0 && props->prop_values[p] == DRM_PLANE_TYPE_PRIMARY)
                return plane->plane_id;
        }
    }
    return 0;
}

class AtomicModesetter final : public Modesetter {
public:
    AtomicModesetter(int fd, std::uint32_t crtc, std::uint32_t connector, std::uint32_t plane)
        : fd_(fd), crtc_(crtc), connector_(connector), plane_(plane),
          connectorProps_(propertyIds(fd, connector, DRM_MODE_OBJECT_CONNECTOR)),
          crtcProps_(propertyIds(fd, crtc, DRM_MODE_OBJECT_CRTC)),
          planeProps_(propertyIds(fd, plane, DRM_MODE_OBJECT_PLANE))
    {
    }
    ~AtomicModesetter() override
    {
        if (modeBlob_) drmModeDestroyPropertyBlob(fd_, modeBlob_);
    }
    const char* name() const override { return "atomic"; }

    bool modeset(std::uint32_t fb, const drmModeModeInfo& mode, std::string& error) override
    {
        if (modeBlob_) drmModeDestroyPropertyBlob(fd_, modeBlob_);
        modeBlob_ = 0;
        if (drmModeCreatePropertyBlob(fd_, &mode, sizeof mode, &modeBlob_) != 0) {
            error = errnoText("drmModeCreatePropertyBlob");
            return false;
        }
        width_ = mode.hdisplay;
        height_ = mode.vdisplay;
        return commit(fb, true, DRM_MODE_ATOMIC_ALLOW_MODESET, nullptr, error);
    }
    bool flip(std::uint32_t fb, void* data, std::string& error) override
    {
        return commit(fb, false, DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT, data, error);
    }

    bool canScale(std::uint32_t width, std::uint32_t height, const drmModeModeInfo& mode, std::string& why) override
    {
        // A dumb buffer of the scaled size stands in for the GBM buffers not made yet.
        std::uint32_t handle = 0, pitch = 0, fb = 0, blob = 0;
        std::uint64_t bytes = 0;
        if (drmModeCreateDumbBuffer(fd_, width, height, 32, 0, &handle, &pitch, &bytes) != 0) {
            why = errnoText("a test buffer (drmModeCreateDumbBuffer)");
            return false;
        }
        const std::uint32_t handles[4] = {handle}, pitches[4] = {pitch}, offsets[4] = {};
        bool ok = false;
        if (drmModeAddFB2(fd_, width, height, DRM_FORMAT_XRGB8888, handles, pitches, offsets, &fb, 0) != 0) {
            why = errnoText("drmModeAddFB2");
        } else if (drmModeCreatePropertyBlob(fd_, &mode, sizeof mode, &blob) != 0) {
            why = errnoText("drmModeCreatePropertyBlob");
        } else {
            ok = commit(fb, blob, {width, height}, {mode.hdisplay, mode.vdisplay}, true,
                        DRM_MODE_ATOMIC_TEST_ONLY | DRM_MODE_ATOMIC_ALLOW_MODESET, nullptr, why);
            if (!ok) why = "the driver refused a scaling primary plane in a TEST_ONLY commit (" + why + ")";
        }
        if (blob) drmModeDestroyPropertyBlob(fd_, blob);
        if (fb) drmModeRmFB(fd_, fb);
        drmModeDestroyDumbBuffer(fd_, handle);
        return ok;
    }
    void setSourceSize(std::uint32_t width, std::uint32_t height) override { source_ = {width, height}; }

private:
    struct Size {
        std::uint32_t width, height;
    };
    bool commit(std::uint32_t fb, bool full, std::uint32_t flags, void* data, std::string& error)
    {
        const Size shown{width_, height_};
        return commit(fb, modeBlob_, source_.width ? source_ : shown, shown, full, flags, data, error);
    }
    bool commit(std::uint32_t fb, std::uint32_t modeBlob, Size source, Size shown, bool full, std::uint32_t flags,
                void* data, std::string& error)
    {
        drmModeAtomicReqPtr request = drmModeAtomicAlloc();
        auto set = [&](std::uint32_t object, const std::map<std::string, std::uint32_t>& props, const char* name,
                       std::uint64_t value) { drmModeAtomicAddProperty(request, object, props.at(name), value); };
        try {
            if (full) {
                set(connector_, connectorProps_, "CRTC_ID", crtc_);
                set(crtc_, crtcProps_, "MODE_ID", modeBlob);
                set(crtc_, crtcProps_, "ACTIVE", 1);
            }
            set(plane_, planeProps_, "FB_ID", fb);
            set(plane_, planeProps_, "CRTC_ID", crtc_);
            set(plane_, planeProps_, "SRC_X", 0);
            set(plane_, planeProps_, "SRC_Y", 0);
            set(plane_, planeProps_, "SRC_W", std::uint64_t(source.width) << 16);  // 16.16 fixed point
            set(plane_, planeProps_, "SRC_H", std::uint64_t(source.height) << 16);
            set(plane_, planeProps_, "CRTC_X", 0);
            set(plane_, planeProps_, "CRTC_Y", 0);
            set(plane_, planeProps_, "CRTC_W", shown.width);
            set(plane_, planeProps_, "CRTC_H", shown.height);
        } catch (const std::out_of_range&) {
            drmModeAtomicFree(request);
            error = "the driver lacks a standard atomic property";
            return false;
        }
        const int result = drmModeAtomicCommit(fd_, request, flags, data);
        drmModeAtomicFree(request);
        if (result == 0) return true;
        error = errnoText("drmModeAtomicCommit");
        return false;
    }

    int fd_;
    std::uint32_t crtc_, connector_, plane_;
    std::map<std::string, std::uint32_t> connectorProps_, crtcProps_, planeProps_;
    std::uint32_t modeBlob_ = 0;
    std::uint32_t width_ = 0, height_ = 0;
    Size source_{0, 0};  // 0 x 0: the mode's size
};

}  // namespace

std::unique_ptr<Modesetter> makeLegacyModesetter(int fd, std::uint32_t crtc, std::uint32_t connector)
{
    return std::make_unique<LegacyModesetter>(fd, crtc, connector);
}

std::unique_ptr<Modesetter> makeAtomicModesetter(int fd, std::uint32_t crtc, std::uint32_t connector, std::string& whyNot)
{
    if (drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1) != 0 || drmSetClientCap(fd, DRM_CLIENT_CAP_ATOMIC, 1) != 0) {
        whyNot = "the driver has no atomic modesetting";
        return nullptr;
    }
    const std::uint32_t plane = primaryPlane(fd, crtc);
    if (!plane) {
        whyNot = "no primary plane found for the CRTC";
        return nullptr;
    }
    return std::make_unique<AtomicModesetter>(fd, crtc, connector, plane);
}

}  // namespace spheremap
