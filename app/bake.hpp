// The default assets: procedural worlds rendered into true sphere maps (the picture a
// mirror ball shows of the world, seen from the stationary camera), blurred layers made
// by a blur over directions on the sphere, and the roughness mask. `spheremap bake`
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

// Blur over directions: each output texel is the average of the input sphere map over a
// cone-like lobe (angular radius ~ `radiusRadians`) around its direction, weighted by
// solid angle. Works on any sphere map image, in linear light. `threads` = 0 picks 2..8
// by the machine; the result is identical for every thread count.
Image blurSphereMap(const Image& sphereMap, float radiusRadians, int outputSize, int threads = 0);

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
