// Inputs for the convert tests, generated here: images whose texels encode their own
// direction, laid out as the conversions expect, built with the tests' own layout tables.
#pragma once

#include <algorithm>
#include <array>
#include <functional>

#include "convert.hpp"

namespace spheremap::testing {

// Linear colour for a direction: (d + 1) / 2, and back.
inline glm::vec3 directionColour(glm::vec3 d) { return 0.5f * (d + 1.0f); }
inline glm::vec3 colourDirection(glm::vec3 c) { return glm::normalize(2.0f * c - 1.0f); }

inline FloatImage blankImage(int width, int height, bool hdr = true)
{
    FloatImage image;
    image.width = width, image.height = height, image.hdr = hdr;
    image.rgb.assign(std::size_t(width) * height * 3, 0.0f);
    return image;
}

inline void put(FloatImage& image, int x, int yDown, glm::vec3 c)
{
    float* p = &image.rgb[(std::size_t(image.height - 1 - yDown) * image.width + x) * 3];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
}

// Every sample of `image` set to `value` (NaN, infinity, 0: a map that carries nothing).
inline FloatImage filled(FloatImage image, float value)
{
    for (float& v : image.rgb) v = value;
    return image;
}

using Radiance = std::function<glm::vec3(glm::vec3 d)>;

inline FloatImage equirectOf(const Radiance& world, int width)
{
    FloatImage image = blankImage(width, width / 2);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < width; ++x)
            put(image, x, image.height - 1 - y,
                world(equirectDirection({(float(x) + 0.5f) / float(width), (float(y) + 0.5f) / float(image.height)})));
    return image;
}

// One face in its file's orientation (row 0 at the top).
inline FloatImage faceOf(const Radiance& world, int face, int side)
{
    FloatImage image = blankImage(side, side);
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x)
            put(image, x, y, world(cubeFaceDirection(face, {(float(x) + 0.5f) / float(side), (float(y) + 0.5f) / float(side)})));
    return image;
}

// Where each face (kFaceNames order) sits in a layout: cell column, row (from the top),
// and whether it is turned 180 degrees. The usual unfolded cube, seen from inside.
struct Cell {
    int col, row;
    bool turned;
};
inline std::array<Cell, 6> cellsOf(PanoramaLayout layout)
{
    switch (layout) {
    case PanoramaLayout::CrossHorizontal: return {{{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {3, 1, false}}};
    case PanoramaLayout::CrossVertical: return {{{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {1, 3, true}}};
    case PanoramaLayout::StripHorizontal: return {{{0, 0, false}, {1, 0, false}, {2, 0, false}, {3, 0, false}, {4, 0, false}, {5, 0, false}}};
    default: return {{{0, 0, false}, {0, 1, false}, {0, 2, false}, {0, 3, false}, {0, 4, false}, {0, 5, false}}};
    }
}

inline glm::ivec2 cellsAcross(PanoramaLayout layout)
{
    switch (layout) {
    case PanoramaLayout::CrossHorizontal: return {4, 3};
    case PanoramaLayout::CrossVertical: return {3, 4};
    case PanoramaLayout::StripHorizontal: return {6, 1};
    default: return {1, 6};
    }
}

inline FloatImage layoutOf(const Radiance& world, PanoramaLayout layout, int side)
{
    const glm::ivec2 cells = cellsAcross(layout);
    FloatImage image = blankImage(cells.x * side, cells.y * side);
    const auto table = cellsOf(layout);
    for (int f = 0; f < 6; ++f) {
        const Cell cell = table[std::size_t(f)];
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x) {
                const int fx = cell.turned ? side - 1 - x : x, fy = cell.turned ? side - 1 - y : y;
                put(image, cell.col * side + x, cell.row * side + y,
                    world(cubeFaceDirection(f, {(float(fx) + 0.5f) / float(side), (float(fy) + 0.5f) / float(side)})));
            }
    }
    return image;
}

// The same layout drawn at any width x height, a pixel or two off its shape as a resize
// rounds it: cells of a fractional side (width / across by height / down), each pixel the
// face its centre falls in, at its place in that face.
inline FloatImage layoutOfSize(const Radiance& world, PanoramaLayout layout, int width, int height)
{
    const glm::ivec2 cells = cellsAcross(layout);
    const glm::vec2 side(float(width) / float(cells.x), float(height) / float(cells.y));
    FloatImage image = blankImage(width, height);
    const auto table = cellsOf(layout);
    for (int yDown = 0; yDown < height; ++yDown)
        for (int x = 0; x < width; ++x) {
            const glm::vec2 at = (glm::vec2(float(x), float(yDown)) + 0.5f) / side;
            const glm::ivec2 cell(std::min(int(at.x), cells.x - 1), std::min(int(at.y), cells.y - 1));
            for (int f = 0; f < 6; ++f) {
                const Cell c = table[std::size_t(f)];
                if (c.col != cell.x || c.row != cell.y) continue;
                glm::vec2 st = at - glm::vec2(cell);
                if (c.turned) st = 1.0f - st;
                put(image, x, yDown, world(cubeFaceDirection(f, st)));
            }
        }
    return image;
}

}  // namespace spheremap::testing
