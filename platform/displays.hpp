// Choosing a display backend happens here, and only here.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "display.hpp"

namespace spheremap {

// The backends this build has, in the order "auto" tries them.
std::vector<std::string> availableDisplays();

// Opens the named backend ("auto", "surfaceless", "osmesa"); size is the offscreen size.
// Throws std::runtime_error with one line that says what was tried and what to do.
std::unique_ptr<Display> openDisplay(const std::string& backend, glm::ivec2 size);

// The backends, one file each.
std::unique_ptr<Display> openSurfacelessDisplay(glm::ivec2 size);
std::unique_ptr<Display> openOsmesaDisplay(glm::ivec2 size);

}  // namespace spheremap
