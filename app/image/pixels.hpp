// Pictures in memory: what the image module decodes into and what textures are made from.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace spheremap {

// 8-bit RGBA, rows bottom-up (row 0 is t = 0, the first row given to GL).
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;  // width * height * 4

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * h * 4, 0) {}
    bool empty() const { return width <= 0 || height <= 0; }
    std::uint8_t* pixel(int x, int y) { return &rgba[(std::size_t(y) * width + x) * 4]; }
    const std::uint8_t* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
    // Bilinear sample at texture coordinate st with clamp-to-edge, as GL_LINEAR does; 0..1.
    glm::vec4 sample(glm::vec2 st) const;
};

// Linear-light or encoded float RGB as read for conversion (app/world/convert.hpp): `hdr` is true
// when the file stores floats (EXR, HDR, float TIFF: linear light); otherwise the values
// are the file's own 0..1 (sRGB-encoded) samples. Rows bottom-up, like Image.
struct FloatImage {
    int width = 0;
    int height = 0;
    bool hdr = false;
    std::vector<float> rgb;  // width * height * 3
    bool empty() const { return width <= 0 || height <= 0; }
    glm::vec3 at(int x, int y) const
    {
        const float* p = &rgb[(std::size_t(y) * width + x) * 3];
        return {p[0], p[1], p[2]};
    }
};

}  // namespace spheremap
