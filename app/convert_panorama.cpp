// Panoramas named in the settings: converted on load like `spheremap convert` does, both
// layers kept in the texture cache so a restart shows them without converting again.
#include <cstdio>

#include "convert.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace {

// What the conversion depends on besides the file: change "convert-v2" when the code's
// output changes (v2: values near the float's largest made black maps under v1, and
// such entries must not be shown again).
std::string conversionVariant(const ConvertOptions& o, const char* layer)
{
    char text[160];
    char exposure[32] = "auto";
    if (o.exposureEV) std::snprintf(exposure, sizeof exposure, "%.3f", double(*o.exposureEV));
    std::snprintf(text, sizeof text, "convert-v2 %s size=%d exposure=%s yaw=%.3f pitch=%.3f roughness=%.3f", layer, o.size,
                  exposure, double(o.yawDegrees), double(o.pitchDegrees), double(o.roughnessDegrees));
    return text;
}

}  // namespace

PanoramaLayers loadPanorama(const std::filesystem::path& file, const ConvertOptions& options)
{
    const std::filesystem::path folder = textureCacheFolder();
    const std::string sharpKey = folder.empty() ? std::string{} : textureCacheKey(file, conversionVariant(options, "sharp"));
    const std::string roughKey = folder.empty() ? std::string{} : textureCacheKey(file, conversionVariant(options, "rough"));
    auto sharp = readCachedTexture(folder, sharpKey);
    auto rough = readCachedTexture(folder, roughKey);
    if (sharp && rough) return {std::move(*sharp), std::move(*rough), false, 0};
    ConvertedLayers layers = convertInputs({file.string()}, PanoramaLayout::Auto, std::nullopt, options);
    writeCachedTexture(folder, sharpKey, layers.sharp);
    writeCachedTexture(folder, roughKey, layers.rough);
    return {std::move(layers.sharp), std::move(layers.rough), true, layers.replacedPixels};
}

}  // namespace spheremap
