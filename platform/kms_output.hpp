// The output the kiosk shows on: the card (opened), the connector and a CRTC to drive
// it, and the modesetting to use (atomic where the driver takes it, else legacy).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "errors.hpp"
#include "kms_device.hpp"
#include "kms_handles.hpp"
#include "kms_modeset.hpp"

namespace spheremap {

struct KmsSettings;

class KmsOutput {
public:
    // Chooses from `cards`, read just now (a typo in the settings is noted, and the first
    // output that works is used), and shows on the chosen one's descriptor. Throws
    // NoKmsDisplay with no card that has a connector.
    KmsOutput(const KmsSettings& settings, const Warn& note, CardsRead cards);

    int fd() const { return fd_.get(); }
    const std::string& path() const { return path_; }
    const std::string& driver() const { return driver_; }
    const std::string& connectorName() const { return connectorName_; }
    std::uint32_t connectorId() const { return connectorId_; }
    std::uint32_t crtcId() const { return crtcId_; }
    // The mode to start with; none while nothing is plugged in.
    const std::optional<drmModeModeInfo>& initialMode() const { return initialMode_; }
    // Atomic's reason for not being used ("" if it is).
    const std::string& whyNotAtomic() const { return whyNotAtomic_; }
    Modesetter& modesetter() { return *modesetter_; }
    // After a failed atomic modeset: legacy from now on.
    void fallBackToLegacy() { modesetter_ = makeLegacyModesetter(fd(), crtcId_, connectorId_); }

    // The connector's state now: its mode if something is plugged in.
    std::optional<drmModeModeInfo> probe(const std::string& modeRequest, const Warn& note) const;

private:
    std::string path_, driver_, connectorName_;
    std::uint32_t connectorId_ = 0;
    std::optional<drmModeModeInfo> initialMode_;
    UniqueFd fd_;
    std::uint32_t crtcId_ = 0;
    std::string whyNotAtomic_;
    std::unique_ptr<Modesetter> modesetter_;
};

}  // namespace spheremap
