// DRM cards as the kernel reports them, read through libdrm into kms_select's plain
// descriptions.
#pragma once

#include <string>
#include <vector>

#include <xf86drmMode.h>

#include "kms_handles.hpp"
#include "kms_select.hpp"

namespace spheremap {

// /dev/dri/card0, card1, ... in numeric order.
std::vector<std::string> listCardPaths();

// What an open card offers. `modes` holds the kernel's mode structs in the same order as
// each KmsConnector's modes (for modesetting).
struct CardResources {
    KmsCard card;
    std::vector<std::vector<drmModeModeInfo>> modes;  // per connector
    // The descriptor it was read through (readAllCards), for the display to show on. It
    // is not closed and opened again: the open made while nobody was master is master,
    // and a child spawned meanwhile (a worker's decoder, until its exec) holds a copy of it,
    // which would keep master from the second open.
    UniqueFd fd;
};
CardResources readCard(int fd, const std::string& path);

// Every card that can be opened, each still open (errors, e.g. permissions, in `problems`).
struct CardsRead {
    std::vector<CardResources> cards;
    std::vector<std::string> problems;
    std::vector<KmsCard> plain() const;  // the cards' descriptions, for kms_select
};
CardsRead readAllCards();

// The rotations the card's planes support, e.g. "plane 31 (primary): rotate-0 rotate-180".
std::vector<std::string> planeRotations(int fd);

// Finds a CRTC the connector can drive (its current one if any). 0 if none.
std::uint32_t findCrtc(int fd, std::uint32_t connectorId);

}  // namespace spheremap
