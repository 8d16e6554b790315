// Worlds read from files and converted (world/convert.hpp): what `spheremap convert`
// and the settings' panoramas read.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "convert.hpp"
#include "image.hpp"

namespace spheremap {

// One world (one input, a {face} pattern or six faces) to both layers, 8-bit sRGB.
struct ConvertedLayers {
    Image sharp, rough;
    PanoramaLayout layout = PanoramaLayout::Auto;
    bool hdr = false;
    int width = 0, height = 0;  // of the input (of one face for faces)
    float exposureEV = 0.0f;    // the exposure used (HDR)
    long replacedPixels = 0;    // HDR pixels that were NaN, infinite or negative, set to 0
};
ConvertedLayers convertInputs(const std::vector<std::string>& inputs, PanoramaLayout layout,
                              const std::optional<BallCircle>& ball, const ConvertOptions& options);

// A panorama named in the settings: both layers from the texture cache, keyed by the file
// and the conversion settings, or converted (and then cached). `converted` says which.
struct PanoramaLayers {
    Image sharp, rough;
    bool converted = false;
    long replacedPixels = 0;
};
PanoramaLayers loadPanorama(const std::filesystem::path& file, const ConvertOptions& options);

}  // namespace spheremap
