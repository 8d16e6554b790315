// Choosing a display backend happens here, and only here.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "display.hpp"
#include "errors.hpp"
#include "settings.hpp"

namespace spheremap {

// The backend settings.display names. "auto" is the kiosk display (KMS) when a card
// with a connector can be opened, else the headless one, with a `note` that says what
// was found and how to choose. Throws std::runtime_error (one line) when the named
// backend cannot be opened.
std::unique_ptr<Display> openDisplay(const Settings& settings, const Warn& note);

// A headless display ("surfaceless" or "osmesa") of the given size.
std::unique_ptr<Display> openOffscreenDisplay(const std::string& backend, glm::ivec2 size);

// The cards, connectors and modes found, and which backend "auto" would pick and why.
std::string probeDisplays(bool json);

// check's CheckDisplay: settings.kms against the cards found, as openKmsDisplay would
// choose, through kms_select's chooseOutput.
void checkKmsSettings(const Settings& settings, const Warn& problem, const Warn& note);

// The backends, one file each.
std::unique_ptr<Display> openSurfacelessDisplay(glm::ivec2 size);
std::unique_ptr<Display> openOsmesaDisplay(glm::ivec2 size);
// waitForCard: with no card that has a connector yet, wait for one (the service's
// --display kms) instead of throwing NoKmsDisplay (auto, which falls back to headless).
std::unique_ptr<Display> openKmsDisplay(const KmsSettings& settings, const Warn& note, bool waitForCard);

// Thrown by openKmsDisplay when there is no card to show on at all (as opposed to one
// that failed): "auto" then falls back to headless.
struct NoKmsDisplay : std::runtime_error {
    using std::runtime_error::runtime_error;
};

}  // namespace spheremap
