// Choosing the card, connector and mode from what the kernel reports: pure functions over
// plain descriptions, so they are tested against recorded resource lists (tests/data/kms).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace spheremap {

struct KmsMode {
    int width = 0, height = 0;
    int refreshHz = 0;
    bool preferred = false;
};

enum class ConnectorStatus { Connected, Disconnected, Unknown };

struct KmsConnector {
    std::uint32_t id = 0;
    std::string name;  // "HDMI-A-1": the kernel's type name and index
    ConnectorStatus status = ConnectorStatus::Unknown;
    std::vector<KmsMode> modes;
};

struct KmsCard {
    std::string path;    // "/dev/dri/card1"
    std::string driver;  // "vc4", "v3d", "bochs-drm"
    std::vector<KmsConnector> connectors;  // none: a render-only device (the Pi's v3d)
};

struct KmsRequest {
    std::string card;       // path, "cardN", "N" or driver name; empty = any
    std::string connector;  // name; empty = the first connected (or "unknown") one
    std::string mode;       // "WxH" or "WxH@Hz"; empty = the preferred one
};

struct KmsChoice {
    int card = -1, connector = -1, mode = -1;  // indices; mode -1 = none yet (no modes)
    bool waiting = false;    // the connector is there but nothing is plugged in
    std::string notes;       // a fallback that was taken ("mode 800x600 not offered; ...")
};

struct ModeRequest {
    int width = 0, height = 0, refreshHz = 0;  // refreshHz 0 = any
};

// Whether `card` is the one `wanted` names: /dev/dri/cardN, cardN, N or its driver ("vc4");
// an empty `wanted` matches every card.
bool cardMatches(const KmsCard& card, const std::string& wanted);

// "1920x1080" or "1920x1080@60"; nullopt if malformed.
std::optional<ModeRequest> parseModeRequest(const std::string& text);

// Picks the output. Throws InputError (one line, listing what exists) when a card or
// connector that was asked for is not there; a mode that is not offered falls back to the
// preferred one with a note. With no connector connected, the first connector the request
// allows is chosen with waiting = true. Returns card = -1 when no card has connectors.
KmsChoice chooseOutput(const std::vector<KmsCard>& cards, const KmsRequest& request);

// The mode a connector should use for a request (index), with a note when it fell back.
int chooseMode(const KmsConnector& connector, const std::string& request, std::string& note);

std::string describe(ConnectorStatus status);  // "connected", "disconnected", "unknown"
std::string describe(const KmsMode& mode);     // "1920x1080@60"

}  // namespace spheremap
