// DRM cards as the kernel reports them, read through libdrm into kms_select's plain
// descriptions.
#pragma once

#include <string>
#include <vector>

#include <xf86drmMode.h>

#include "kms_select.hpp"

namespace spheremap {

// /dev/dri/card0, card1, ... in numeric order.
std::vector<std::string> listCardPaths();

// What an open card offers. `modes` holds the kernel's mode structs in the same order as
// each KmsConnector's modes (for modesetting).
struct CardResources {
    KmsCard card;
    std::vector<std::vector<drmModeModeInfo>> modes;  // per connector
};
CardResources readCard(int fd, const std::string& path);

// Every card that can be opened (errors, e.g. permissions, are collected in `problems`).
std::vector<CardResources> readAllCards(std::vector<std::string>& problems);

// The rotations the card's planes support, e.g. "plane 31 (primary): rotate-0 rotate-180".
std::vector<std::string> planeRotations(int fd);

// Finds a CRTC the connector can drive (its current one if any). 0 if none.
std::uint32_t findCrtc(int fd, std::uint32_t connectorId);

}  // namespace spheremap
