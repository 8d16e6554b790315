#include "kms_power.hpp"

#include <cerrno>
#include <cstring>

#include <xf86drm.h>
#include <xf86drmMode.h>

#include "kms_handles.hpp"

namespace spheremap {

namespace {

// The id of the property `name` on an object; 0 if it has none.
std::uint32_t propertyId(int fd, std::uint32_t object, std::uint32_t type, const char* name)
{
    const DrmPtr<drmModeObjectProperties, drmModeFreeObjectProperties> props{drmModeObjectGetProperties(fd, object, type)};
    for (std::uint32_t i = 0; props && i < props->count_props; ++i) {
        const DrmPtr<drmModePropertyRes, drmModeFreeProperty> prop{drmModeGetProperty(fd, props->props[i])};
        if (prop && std::strcmp(prop->name, name) == 0) return prop->prop_id;
    }
    return 0;
}

}  // namespace

bool setOutputActive(int fd, std::uint32_t crtc, std::uint32_t connector, bool atomic, bool active, std::string& error)
{
    if (atomic) {
        const std::uint32_t property = propertyId(fd, crtc, DRM_MODE_OBJECT_CRTC, "ACTIVE");
        if (!property) {
            error = "the CRTC has no ACTIVE property";
            return false;
        }
        drmModeAtomicReqPtr request = drmModeAtomicAlloc();
        drmModeAtomicAddProperty(request, crtc, property, active ? 1 : 0);
        const int result = drmModeAtomicCommit(fd, request, DRM_MODE_ATOMIC_ALLOW_MODESET, nullptr);
        drmModeAtomicFree(request);
        if (result == 0) return true;
        error = std::string("drmModeAtomicCommit(ACTIVE=") + (active ? "1" : "0") + "): " + std::strerror(errno);
        return false;
    }
    const std::uint32_t property = propertyId(fd, connector, DRM_MODE_OBJECT_CONNECTOR, "DPMS");
    if (!property) {
        error = "the connector has no DPMS property";
        return false;
    }
    if (drmModeConnectorSetProperty(fd, connector, property, active ? DRM_MODE_DPMS_ON : DRM_MODE_DPMS_OFF) == 0) return true;
    error = std::string("setting DPMS: ") + std::strerror(errno);
    return false;
}

}  // namespace spheremap
