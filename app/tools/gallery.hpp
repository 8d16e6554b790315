// Pictures of every state: each environment with roughness off and on, at one frame.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "session.hpp"

namespace spheremap {

// Writes <folder>/<environment>-<mirror|rough>.png at frame `frame`'s angle; returns the paths.
std::vector<std::string> renderGallery(Session& session, const std::filesystem::path& folder, long frame);

}  // namespace spheremap
