// The fake's libdrm: resources, connector, encoder, CRTC, planes and their properties,
// client caps, framebuffers, property blobs, atomic and legacy modesetting, page flips.
// Objects are allocated as libdrm does (the struct and its arrays) and freed by the
// matching drmModeFree*.
#include "fake_kms.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <xf86drm.h>
#include <xf86drmMode.h>

using spheremap::fake::Kms;
using namespace spheremap::fake;

namespace {

// Each copied array is freed with its struct.
template <typename T>
T* copyArray(std::initializer_list<T> values)
{
    T* array = new T[values.size()];
    std::copy(values.begin(), values.end(), array);
    return array;
}

drmModeModeInfo makeMode(std::uint16_t width, std::uint16_t height, bool preferred)
{
    drmModeModeInfo mode{};
    mode.hdisplay = width;
    mode.vdisplay = height;
    mode.vrefresh = 60;
    mode.clock = width * height * 60 / 1000;
    mode.type = DRM_MODE_TYPE_DRIVER | (preferred ? DRM_MODE_TYPE_PREFERRED : 0);
    std::snprintf(mode.name, sizeof mode.name, "%ux%u", width, height);
    return mode;
}

// The atomic properties, by object type: what the code looks up by name.
struct Property {
    std::uint32_t id, objectType;
    const char* name;
};
constexpr Property kProperties[] = {
    {60, DRM_MODE_OBJECT_CONNECTOR, "CRTC_ID"}, {61, DRM_MODE_OBJECT_CRTC, "MODE_ID"},
    {62, DRM_MODE_OBJECT_CRTC, "ACTIVE"},       {70, DRM_MODE_OBJECT_PLANE, "type"},
    {71, DRM_MODE_OBJECT_PLANE, "FB_ID"},       {72, DRM_MODE_OBJECT_PLANE, "CRTC_ID"},
    {73, DRM_MODE_OBJECT_PLANE, "SRC_X"},       {74, DRM_MODE_OBJECT_PLANE, "SRC_Y"},
    {75, DRM_MODE_OBJECT_PLANE, "SRC_W"},       {76, DRM_MODE_OBJECT_PLANE, "SRC_H"},
    {77, DRM_MODE_OBJECT_PLANE, "CRTC_X"},      {78, DRM_MODE_OBJECT_PLANE, "CRTC_Y"},
    {79, DRM_MODE_OBJECT_PLANE, "CRTC_W"},      {80, DRM_MODE_OBJECT_PLANE, "CRTC_H"},
};

std::uint32_t objectType(std::uint32_t object)
{
    switch (object) {
    case kConnector: return DRM_MODE_OBJECT_CONNECTOR;
    case kCrtc: return DRM_MODE_OBJECT_CRTC;
    case kPrimaryPlane:
    case kOverlayPlane: return DRM_MODE_OBJECT_PLANE;
    default: return 0;
    }
}

const Property* findProperty(std::uint32_t id)
{
    for (const auto& property : kProperties)
        if (property.id == id) return &property;
    return nullptr;
}

// The card's calls: on a card descriptor; -1/null with errno where the call fails.
Kms& onCard(int fd, const char* call)
{
    Kms& kms = Kms::active();
    if (!kms.isCard(fd)) kms.misuse(std::string(call) + " on a descriptor that is no open card");
    return kms;
}

// A blocking modeset lets a queued flip complete first; its event stays to be read.
void completePendingFlip(Kms& kms)
{
    if (!kms.pendingFlip) return;
    kms.unreadFlips.push_back(kms.pendingFlip->data);
    kms.pendingFlip.reset();
}

// Ends `id`, one of `held`; destroying one that is not there is a misuse (-ENOENT, as the kernel).
int destroyHeld(Kms& kms, std::vector<std::uint32_t>& held, std::uint32_t id, const std::string& what)
{
    const auto found = std::find(held.begin(), held.end(), id);
    if (found == held.end()) {
        kms.misuse("destroyed " + what + " " + std::to_string(id) + " that does not exist");
        return -ENOENT;
    }
    held.erase(found);
    kms.event("destroy " + what);
    return 0;
}

bool framebufferUsable(Kms& kms, std::uint32_t fb, const char* call)
{
    if (kms.framebuffers.count(fb)) return true;
    kms.misuse(std::string(call) + " with framebuffer " + std::to_string(fb) + " that does not exist");
    return false;
}

struct AtomicRequest {
    struct Entry {
        std::uint32_t object, property;
        std::uint64_t value;
    };
    std::vector<Entry> entries;
};

}  // namespace

extern "C" {

drmVersionPtr __wrap_drmGetVersion(int fd)
{
    Kms& kms = onCard(fd, "drmGetVersion");
    if (kms.fails("drmGetVersion")) return errno = EINVAL, nullptr;
    auto* version = kms.acquire<drmVersion>("drmVersion");
    version->name = new char[8];
    std::memcpy(version->name, "fakedrm", 8);
    version->name_len = 7;
    return version;
}
void __wrap_drmFreeVersion(drmVersionPtr version)
{
    if (version) delete[] version->name;
    Kms::active().release(version, "drmVersion");
}

drmModeResPtr __wrap_drmModeGetResources(int fd)
{
    Kms& kms = onCard(fd, "drmModeGetResources");
    if (kms.fails("drmModeGetResources")) return errno = EINVAL, nullptr;
    auto* resources = kms.acquire<drmModeRes>("drmModeRes");
    resources->count_crtcs = 1;
    resources->crtcs = copyArray({kCrtc});
    resources->count_connectors = 1;
    resources->connectors = copyArray({kConnector});
    resources->count_encoders = 1;
    resources->encoders = copyArray({kEncoder});
    resources->max_width = resources->max_height = 4096;
    return resources;
}
void __wrap_drmModeFreeResources(drmModeResPtr resources)
{
    if (resources) delete[] resources->crtcs, delete[] resources->connectors, delete[] resources->encoders;
    Kms::active().release(resources, "drmModeRes");
}

drmModeConnectorPtr __wrap_drmModeGetConnector(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeGetConnector");
    if (kms.fails("drmModeGetConnector")) return errno = ENOMEM, nullptr;
    if (id != kConnector) return errno = ENOENT, nullptr;
    auto* connector = kms.acquire<drmModeConnector>("drmModeConnector");
    connector->connector_id = kConnector;
    connector->encoder_id = kEncoder;
    connector->connector_type = DRM_MODE_CONNECTOR_HDMIA;
    connector->connector_type_id = 1;
    connector->connection = kms.plugged ? DRM_MODE_CONNECTED : DRM_MODE_DISCONNECTED;
    connector->count_modes = 2;
    connector->modes = copyArray({makeMode(1920, 1080, true), makeMode(1280, 720, false)});
    connector->count_encoders = 1;
    connector->encoders = copyArray({kEncoder});
    return connector;
}
void __wrap_drmModeFreeConnector(drmModeConnectorPtr connector)
{
    if (connector) delete[] connector->modes, delete[] connector->encoders;
    Kms::active().release(connector, "drmModeConnector");
}

drmModeEncoderPtr __wrap_drmModeGetEncoder(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeGetEncoder");
    if (kms.fails("drmModeGetEncoder")) return errno = ENOMEM, nullptr;
    if (id != kEncoder) return errno = ENOENT, nullptr;
    auto* encoder = kms.acquire<drmModeEncoder>("drmModeEncoder");
    *encoder = {kEncoder, DRM_MODE_ENCODER_TMDS, kCrtc, 1u, 0u};
    return encoder;
}
void __wrap_drmModeFreeEncoder(drmModeEncoderPtr encoder) { Kms::active().release(encoder, "drmModeEncoder"); }

drmModeCrtcPtr __wrap_drmModeGetCrtc(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeGetCrtc");
    if (kms.fails("drmModeGetCrtc")) return errno = ENOMEM, nullptr;
    if (id != kCrtc) return errno = ENOENT, nullptr;
    auto* crtc = kms.acquire<drmModeCrtc>("drmModeCrtc");
    crtc->crtc_id = kCrtc;
    crtc->buffer_id = kms.screen;
    crtc->mode_valid = 1;
    crtc->mode = makeMode(1920, 1080, true);
    crtc->width = 1920;
    crtc->height = 1080;
    return crtc;
}
void __wrap_drmModeFreeCrtc(drmModeCrtcPtr crtc) { Kms::active().release(crtc, "drmModeCrtc"); }

int __wrap_drmSetClientCap(int fd, std::uint64_t capability, std::uint64_t value)
{
    Kms& kms = onCard(fd, "drmSetClientCap");
    const bool atomicCap = capability == DRM_CLIENT_CAP_ATOMIC;
    if (kms.fails(atomicCap ? "drmSetClientCap ATOMIC" : "drmSetClientCap UNIVERSAL_PLANES")) return -EINVAL;
    if (atomicCap && !kms.atomic) return -EOPNOTSUPP;
    if (value != 1) kms.misuse("drmSetClientCap with a value other than 1");
    return 0;
}

drmModePlaneResPtr __wrap_drmModeGetPlaneResources(int fd)
{
    Kms& kms = onCard(fd, "drmModeGetPlaneResources");
    if (kms.fails("drmModeGetPlaneResources")) return errno = ENOMEM, nullptr;
    auto* planes = kms.acquire<drmModePlaneRes>("drmModePlaneRes");
    planes->count_planes = 2;
    planes->planes = copyArray({kOverlayPlane, kPrimaryPlane});  // the primary one is not first
    return planes;
}
void __wrap_drmModeFreePlaneResources(drmModePlaneResPtr planes)
{
    if (planes) delete[] planes->planes;
    Kms::active().release(planes, "drmModePlaneRes");
}

drmModePlanePtr __wrap_drmModeGetPlane(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeGetPlane");
    if (kms.fails("drmModeGetPlane")) return errno = ENOMEM, nullptr;
    if (objectType(id) != DRM_MODE_OBJECT_PLANE) return errno = ENOENT, nullptr;
    auto* plane = kms.acquire<drmModePlane>("drmModePlane");
    plane->plane_id = id;
    plane->possible_crtcs = 1;
    return plane;
}
void __wrap_drmModeFreePlane(drmModePlanePtr plane) { Kms::active().release(plane, "drmModePlane"); }

drmModeObjectPropertiesPtr __wrap_drmModeObjectGetProperties(int fd, std::uint32_t object, std::uint32_t type)
{
    Kms& kms = onCard(fd, "drmModeObjectGetProperties");
    if (kms.fails("drmModeObjectGetProperties")) return errno = ENOMEM, nullptr;
    if (objectType(object) != type) return errno = ENOENT, nullptr;
    std::vector<std::uint32_t> ids;
    std::vector<std::uint64_t> values;
    for (const auto& property : kProperties)
        if (property.objectType == type) {
            ids.push_back(property.id);
            const bool isType = std::strcmp(property.name, "type") == 0;
            values.push_back(isType ? (object == kPrimaryPlane ? DRM_PLANE_TYPE_PRIMARY : DRM_PLANE_TYPE_OVERLAY) : 0);
        }
    auto* props = kms.acquire<drmModeObjectProperties>("drmModeObjectProperties");
    props->count_props = std::uint32_t(ids.size());
    props->props = new std::uint32_t[ids.size()];
    props->prop_values = new std::uint64_t[values.size()];
    std::copy(ids.begin(), ids.end(), props->props);
    std::copy(values.begin(), values.end(), props->prop_values);
    return props;
}
void __wrap_drmModeFreeObjectProperties(drmModeObjectPropertiesPtr props)
{
    if (props) delete[] props->props, delete[] props->prop_values;
    Kms::active().release(props, "drmModeObjectProperties");
}

drmModePropertyPtr __wrap_drmModeGetProperty(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeGetProperty");
    if (kms.fails("drmModeGetProperty")) return errno = ENOMEM, nullptr;
    const Property* found = findProperty(id);
    if (!found) return errno = ENOENT, nullptr;
    auto* property = kms.acquire<drmModePropertyRes>("drmModePropertyRes");
    property->prop_id = id;
    std::snprintf(property->name, sizeof property->name, "%s", found->name);
    return property;
}
void __wrap_drmModeFreeProperty(drmModePropertyPtr property) { Kms::active().release(property, "drmModePropertyRes"); }

int __wrap_drmModeCreatePropertyBlob(int fd, const void*, std::size_t size, std::uint32_t* id)
{
    Kms& kms = onCard(fd, "drmModeCreatePropertyBlob");
    if (kms.fails("drmModeCreatePropertyBlob")) return errno = ENOMEM, -ENOMEM;
    if (size != sizeof(drmModeModeInfo)) kms.misuse("a mode blob of the wrong size");
    *id = 500 + std::uint32_t(kms.events.size());
    kms.blobs.push_back(*id);
    kms.event("create blob");
    return 0;
}
int __wrap_drmModeDestroyPropertyBlob(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeDestroyPropertyBlob");
    return destroyHeld(kms, kms.blobs, id, "blob");
}

int __wrap_drmModeAddFB2(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t, const std::uint32_t handles[4],
                         const std::uint32_t pitches[4], const std::uint32_t[4], std::uint32_t* id, std::uint32_t)
{
    Kms& kms = onCard(fd, "drmModeAddFB2");
    if (kms.fails("drmModeAddFB2")) return errno = ENOSPC, -ENOSPC;
    if (!width || !height || pitches[0] < width * 4) kms.misuse("drmModeAddFB2 with a bad size or pitch");
    *id = 100 + std::uint32_t(kms.events.size());
    kms.framebuffers[*id] = handles[0];
    kms.event("add fb");
    return 0;
}
// A dumb buffer: display_kms.cpp's TEST_ONLY check of a scaling plane shows one.
int __wrap_drmModeCreateDumbBuffer(int fd, std::uint32_t width, std::uint32_t height, std::uint32_t bpp, std::uint32_t,
                                   std::uint32_t* handle, std::uint32_t* pitch, std::uint64_t* size)
{
    Kms& kms = onCard(fd, "drmModeCreateDumbBuffer");
    if (kms.fails("drmModeCreateDumbBuffer")) return errno = ENOMEM, -ENOMEM;
    *handle = kms.nextHandle++;
    *pitch = width * ((bpp + 7) / 8);
    *size = std::uint64_t(*pitch) * height;
    kms.dumbBuffers.push_back(*handle);
    kms.event("create dumb buffer");
    return 0;
}
int __wrap_drmModeDestroyDumbBuffer(int fd, std::uint32_t handle)
{
    Kms& kms = onCard(fd, "drmModeDestroyDumbBuffer");
    return destroyHeld(kms, kms.dumbBuffers, handle, "dumb buffer");
}
int __wrap_drmModeRmFB(int fd, std::uint32_t id)
{
    Kms& kms = onCard(fd, "drmModeRmFB");
    if (!kms.framebuffers.erase(id)) {
        kms.misuse("removed framebuffer " + std::to_string(id) + " that does not exist");
        return -ENOENT;
    }
    // The kernel turns the CRTC off when its framebuffer goes: a black screen, not fbcon.
    if (kms.screen == id) {
        kms.screen = 0;
        kms.event("screen blanked");
    }
    if (kms.pendingFlip && kms.pendingFlip->fb == id) kms.misuse("removed framebuffer that a flip is waiting to show");
    kms.event("remove fb");
    return 0;
}

int __wrap_drmModeSetCrtc(int fd, std::uint32_t crtc, std::uint32_t fb, std::uint32_t, std::uint32_t,
                          std::uint32_t* connectors, int count, drmModeModeInfoPtr mode)
{
    Kms& kms = onCard(fd, "drmModeSetCrtc");
    if (kms.fails("drmModeSetCrtc")) return errno = EINVAL, -1;
    if (!kms.masters.count(fd)) return errno = EACCES, -1;
    if (crtc != kCrtc || count != 1 || connectors[0] != kConnector || !mode) kms.misuse("drmModeSetCrtc on the wrong objects");
    const bool console = fb == kConsoleFramebuffer;
    if (!console && !framebufferUsable(kms, fb, "drmModeSetCrtc")) return errno = EINVAL, -1;
    completePendingFlip(kms);
    kms.screen = fb;
    kms.modeset = !console;
    kms.event(console ? "restore crtc" : "set crtc");
    return 0;
}

int __wrap_drmModePageFlip(int fd, std::uint32_t crtc, std::uint32_t fb, std::uint32_t flags, void* data)
{
    Kms& kms = onCard(fd, "drmModePageFlip");
    if (kms.fails("drmModePageFlip")) return errno = EINVAL, -1;
    if (crtc != kCrtc || !(flags & DRM_MODE_PAGE_FLIP_EVENT)) kms.misuse("drmModePageFlip on the wrong CRTC or without an event");
    if (!kms.modeset) return errno = EINVAL, -1;  // nothing of ours to flip from
    if (kms.pendingFlip) return errno = EBUSY, -1;
    if (!framebufferUsable(kms, fb, "drmModePageFlip")) return errno = EINVAL, -1;
    kms.pendingFlip = Kms::Flip{fb, data};
    return 0;
}

drmModeAtomicReqPtr __wrap_drmModeAtomicAlloc()
{
    Kms& kms = Kms::active();
    if (kms.fails("drmModeAtomicAlloc")) return errno = ENOMEM, nullptr;
    return reinterpret_cast<drmModeAtomicReqPtr>(kms.acquire<AtomicRequest>("drmModeAtomicReq"));
}
void __wrap_drmModeAtomicFree(drmModeAtomicReqPtr request)
{
    Kms::active().release(reinterpret_cast<AtomicRequest*>(request), "drmModeAtomicReq");
}
int __wrap_drmModeAtomicAddProperty(drmModeAtomicReqPtr request, std::uint32_t object, std::uint32_t property, std::uint64_t value)
{
    if (!request) return -EINVAL;  // as libdrm
    auto& entries = reinterpret_cast<AtomicRequest*>(request)->entries;
    entries.push_back({object, property, value});
    return int(entries.size());
}

int __wrap_drmModeAtomicCommit(int fd, drmModeAtomicReqPtr request, std::uint32_t flags, void* data)
{
    Kms& kms = onCard(fd, "drmModeAtomicCommit");
    if (!request) return errno = EINVAL, -EINVAL;  // as libdrm
    if (kms.fails("drmModeAtomicCommit")) return errno = EINVAL, -EINVAL;
    if (!kms.masters.count(fd)) return errno = EACCES, -EACCES;
    if (!kms.atomic) kms.misuse("an atomic commit on a card that refused atomic");
    std::optional<std::uint32_t> fb, modeBlob;
    Kms::PlaneSizes plane;
    for (const auto& entry : reinterpret_cast<AtomicRequest*>(request)->entries) {
        const Property* property = findProperty(entry.property);
        if (!property || property->objectType != objectType(entry.object)) {
            kms.misuse("an atomic property that the object lacks");
            return errno = EINVAL, -EINVAL;
        }
        if (std::strcmp(property->name, "FB_ID") == 0 && entry.object == kPrimaryPlane) fb = std::uint32_t(entry.value);
        if (std::strcmp(property->name, "MODE_ID") == 0) modeBlob = std::uint32_t(entry.value);
        if (entry.object == kPrimaryPlane) {
            const std::string name = property->name;
            if (name == "SRC_W") plane.sourceWidth = std::uint32_t(entry.value >> 16);  // 16.16 fixed point
            if (name == "SRC_H") plane.sourceHeight = std::uint32_t(entry.value >> 16);
            if (name == "CRTC_W") plane.crtcWidth = std::uint32_t(entry.value);
            if (name == "CRTC_H") plane.crtcHeight = std::uint32_t(entry.value);
        }
    }
    const bool full = flags & DRM_MODE_ATOMIC_ALLOW_MODESET;
    if (!fb || !framebufferUsable(kms, *fb, "drmModeAtomicCommit")) return errno = EINVAL, -EINVAL;
    if (full && (!modeBlob || std::find(kms.blobs.begin(), kms.blobs.end(), *modeBlob) == kms.blobs.end())) {
        kms.misuse("a modeset without a mode blob that exists");
        return errno = EINVAL, -EINVAL;
    }
    const bool scaled = plane.sourceWidth != plane.crtcWidth || plane.sourceHeight != plane.crtcHeight;
    if (scaled && !kms.planeScales) return errno = EINVAL, -EINVAL;  // this plane shows buffers 1:1 only
    if (flags & DRM_MODE_ATOMIC_TEST_ONLY) {  // asked, nothing changes
        ++kms.testCommits;
        return 0;
    }
    if (!full && !kms.modeset) return errno = EINVAL, -EINVAL;  // the first commit needs ALLOW_MODESET
    kms.primaryShown = plane;
    if (flags & DRM_MODE_PAGE_FLIP_EVENT) {
        if (kms.pendingFlip) return errno = EBUSY, -EBUSY;
        kms.pendingFlip = Kms::Flip{*fb, data};
        return 0;
    }
    completePendingFlip(kms);
    kms.screen = *fb;
    kms.modeset = true;
    kms.event("atomic modeset");
    return 0;
}

int __wrap_drmIsMaster(int fd)
{
    return onCard(fd, "drmIsMaster").masters.count(fd) ? 1 : 0;
}

int __wrap_drmSetMaster(int fd)
{
    return onCard(fd, "drmSetMaster").masters.count(fd) ? 0 : (errno = EBUSY, -1);
}

int __wrap_drmHandleEvent(int fd, drmEventContextPtr context)
{
    Kms& kms = onCard(fd, "drmHandleEvent");
    std::vector<void*> flips = std::move(kms.unreadFlips);
    kms.unreadFlips.clear();
    if (kms.pendingFlip) {
        kms.screen = kms.pendingFlip->fb;
        flips.push_back(kms.pendingFlip->data);
        kms.pendingFlip.reset();
    }
    for (void* data : flips) {
        ++kms.vblanks;
        if (context->page_flip_handler)
            context->page_flip_handler(fd, kms.vblanks, kms.vblanks / 60, (kms.vblanks % 60) * 16666, data);
    }
    return 0;
}

}  // extern "C"
