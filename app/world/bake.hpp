// The default assets: procedural worlds rendered into true sphere maps (the picture a
// mirror ball shows of the world, seen from the stationary camera), rough ("blurred")
// layers made with the reflection lobe `spheremap convert` uses, and the roughness mask. `spheremap bake`
// writes them to assets/; the same code makes the small built-in fallback environment.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "image.hpp"

namespace spheremap {

// Radiance (linear RGB, 0..~1 before encoding) seen in eye-space direction d (unit).
using World = std::function<glm::vec3(glm::vec3 d)>;

World lightsWorld();    // three coloured lights (red, green, blue) over a dark studio
World matteWorld();     // soft, low-contrast studio: a "matte" look
World silverWorld();    // white strip lights over a grey gradient: polished silver
World mountainWorld();  // sky, sun, a mountain horizon and ground
World fallbackWorld();  // the built-in environment: a plain sky-over-ground gradient

// Renders `world` into a size x size sphere map (sRGB encoded, rows bottom-up).
// Texels outside the disc get the colour of the -z direction (the rim's direction).
Image bakeSphereMap(const World& world, int size, int supersample = 2);

// The rough layer: the world convolved, in linear light, with the normalised reflection
// lobe exp((cos a - 1) / sigma^2), sigma = `roughnessDegrees` (renderRoughMap in
// app/world/convert.hpp, the code `spheremap convert` uses), as a size x size sphere map.
// `threads` = 0 picks by the machine; the result is identical for every thread count.
Image bakeRoughMap(const World& world, float roughnessDegrees, int size, int threads = 0);

// The same lobe over a sphere map image itself (sRGB, decoded to linear light first): the
// rough layer of a map given without one.
Image roughFromSphereMap(const Image& sphereMap, float roughnessDegrees, int size, int threads = 0);

// The default assets' lobe widths, degrees: chosen so each rough layer keeps the look the
// earlier fixed blur gave it (matte very rough, silver mild).
struct DefaultRoughness {
    float lights, matte, silver, mountain;
};
inline constexpr DefaultRoughness kDefaultRoughness{10.0f, 14.0f, 8.0f, 9.0f};

// Solid angle (steradians) of the part of texel (x, y) of a size x size sphere map that lies
// inside the disc: the blur's weights. The map spends solid angle uniformly, 16 sr per
// unit of st area, so they sum to 4 pi over the disc.
float sphereMapTexelSolidAngle(int x, int y, int size);

// The abstract 2D roughness mask, tileable in u and v (white = rough, black = polished).
Image bakeMask(int size);
// The mask's value at (u, v), 0..1; periodic with period 1 in u and in v.
float maskPattern(glm::vec2 uv);

struct BakedAsset {
    std::string fileName;  // e.g. "lights.png"
    Image image;
};

// Every default asset with its file name, deterministically.
std::vector<BakedAsset> bakeDefaultAssets();

}  // namespace spheremap
