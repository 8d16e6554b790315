#include "kms_device.hpp"
#include "kms_handles.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>
#include <xf86drm.h>

namespace spheremap {

namespace {

using Resources = DrmPtr<drmModeRes, drmModeFreeResources>;
using Connector = DrmPtr<drmModeConnector, drmModeFreeConnector>;
using Encoder = DrmPtr<drmModeEncoder, drmModeFreeEncoder>;

std::string connectorName(const drmModeConnector& connector)
{
    const char* type = drmModeGetConnectorTypeName(connector.connector_type);
    return std::string(type ? type : "Unknown") + "-" + std::to_string(connector.connector_type_id);
}

ConnectorStatus status(drmModeConnection connection)
{
    switch (connection) {
    case DRM_MODE_CONNECTED: return ConnectorStatus::Connected;
    case DRM_MODE_DISCONNECTED: return ConnectorStatus::Disconnected;
    default: return ConnectorStatus::Unknown;
    }
}

}  // namespace

std::vector<std::string> listCardPaths()
{
    // POSIX calls rather than std::filesystem: tests/test_kms_faults.cpp replaces them at
    // link time to list its fake card, which a call inside libstdc++ would not allow.
    std::vector<std::pair<int, std::string>> cards;
    const std::unique_ptr<DIR, int (*)(DIR*)> dir(opendir("/dev/dri"), closedir);
    while (const dirent* entry = dir ? readdir(dir.get()) : nullptr) {
        const std::string name = entry->d_name;
        if (name.rfind("card", 0) == 0 && name.size() > 4) cards.emplace_back(std::atoi(name.c_str() + 4), "/dev/dri/" + name);
    }
    std::sort(cards.begin(), cards.end());
    std::vector<std::string> paths;
    for (auto& [number, path] : cards) paths.push_back(path);
    return paths;
}

CardResources readCard(int fd, const std::string& path)
{
    CardResources out;
    out.card.path = path;
    if (drmVersionPtr version = drmGetVersion(fd)) {
        out.card.driver = version->name;
        drmFreeVersion(version);
    }
    const Resources resources(drmModeGetResources(fd));
    if (!resources) return out;  // a render-only device has no modesetting resources
    for (int i = 0; i < resources->count_connectors; ++i) {
        const Connector connector(drmModeGetConnector(fd, resources->connectors[i]));
        if (!connector) continue;
        KmsConnector info{connector->connector_id, connectorName(*connector), status(connector->connection), {}};
        std::vector<drmModeModeInfo> modes;
        for (int m = 0; m < connector->count_modes; ++m) {
            const drmModeModeInfo& mode = connector->modes[m];
            info.modes.push_back({mode.hdisplay, mode.vdisplay, int(mode.vrefresh),
                                  (mode.type & DRM_MODE_TYPE_PREFERRED) != 0});
            modes.push_back(mode);
        }
        out.card.connectors.push_back(info);
        out.modes.push_back(modes);
    }
    return out;
}

std::vector<KmsCard> CardsRead::plain() const
{
    std::vector<KmsCard> out;
    for (const auto& c : cards) out.push_back(c.card);
    return out;
}

CardsRead readAllCards()
{
    CardsRead read;
    for (const auto& path : listCardPaths()) {
        UniqueFd fd(open(path.c_str(), O_RDWR | O_CLOEXEC));
        if (fd.get() < 0) {
            read.problems.push_back(path + ": " + std::strerror(errno) +
                                    (errno == EACCES ? " (add the user to the 'video' group)" : ""));
            continue;
        }
        read.cards.push_back(readCard(fd.get(), path));
        read.cards.back().fd = std::move(fd);
    }
    return read;
}

std::vector<std::string> planeRotations(int fd)
{
    std::vector<std::string> lines;
    drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1);
    drmModePlaneResPtr planes = drmModeGetPlaneResources(fd);
    if (!planes) return lines;
    for (std::uint32_t i = 0; i < planes->count_planes; ++i) {
        drmModeObjectPropertiesPtr props = drmModeObjectGetProperties(fd, planes->planes[i], DRM_MODE_OBJECT_PLANE);
        if (!props) continue;
        std::string type = "overlay", rotations = "none";
        for (std::uint32_t p = 0; p < props->count_props; ++p) {
            drmModePropertyPtr prop = drmModeGetProperty(fd, props->props[p]);
            if (!prop) continue;
            if (std::strcmp(prop->name, "type") == 0) {
                const auto value = props->prop_values[p];
                type = value == DRM_PLANE_TYPE_PRIMARY ? "primary" : value == DRM_PLANE_TYPE_CURSOR ? "cursor" : "overlay";
            } else if (std::strcmp(prop->name, "rotation") == 0) {
                rotations.clear();
                for (int e = 0; e < prop->count_enums; ++e) rotations += (e ? " " : "") + std::string(prop->enums[e].name);
            }
            drmModeFreeProperty(prop);
        }
        lines.push_back("plane " + std::to_string(planes->planes[i]) + " (" + type + "): " + rotations);
        drmModeFreeObjectProperties(props);
    }
    drmModeFreePlaneResources(planes);
    return lines;
}

std::uint32_t findCrtc(int fd, std::uint32_t connectorId)
{
    const Resources resources(drmModeGetResources(fd));
    const Connector connector(drmModeGetConnector(fd, connectorId));
    if (!resources || !connector) return 0;
    if (connector->encoder_id) {
        const Encoder encoder(drmModeGetEncoder(fd, connector->encoder_id));
        if (encoder && encoder->crtc_id) return encoder->crtc_id;
    }
    for (int e = 0; e < connector->count_encoders; ++e) {
        const Encoder encoder(drmModeGetEncoder(fd, connector->encoders[e]));
        if (!encoder) continue;
        for (int c = 0; c < resources->count_crtcs; ++c)
            if (encoder->possible_crtcs & (1u << c)) return resources->crtcs[c];
    }
    return 0;
}

}  // namespace spheremap
