// Test support: a headless GL context with an offscreen target, image comparison.
#pragma once

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "displays.hpp"
#include "gl_objects.hpp"
#include "image.hpp"
#include "skip.hpp"

namespace spheremap::testing {

struct Headless {
    std::unique_ptr<Display> display;
    std::unique_ptr<GlApi> gl;
    std::unique_ptr<Framebuffer> target;
    std::string error;  // why it could not be opened

    Headless(const std::string& backend, glm::ivec2 size)
    {
        try {
            display = openOffscreenDisplay(backend, size);
            gl = std::make_unique<GlApi>(display->procAddress());
            target = std::make_unique<Framebuffer>(*gl, size);
            target->bind();
        } catch (const std::exception& e) {
            error = e.what();
        }
    }
    bool ok() const { return error.empty(); }
    Image read() const { return readPixels(*gl, display->size()); }
};

// Skips (with the reason) where this machine has no headless GL of that kind.
#define SPHEREMAP_REQUIRE(headless)                                                     \
    if (!(headless).ok()) SPHEREMAP_SKIP("no headless GL here: " << (headless).error)

struct ImageDiff {
    int maxChannel = 0;      // largest per-channel difference
    long over = 0;           // pixels with some channel differing by more than `tolerance`
    long compared = 0;
    double overFraction() const { return compared ? double(over) / double(compared) : 0.0; }
};

// Compares RGB of two same-size images; `include(x, y)` picks the pixels compared.
template <typename Include>
ImageDiff compareImages(const Image& a, const Image& b, int tolerance, Include include)
{
    ImageDiff diff;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            if (!include(x, y)) continue;
            int worst = 0;
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(a.pixel(x, y)[c]) - int(b.pixel(x, y)[c])));
            diff.maxChannel = std::max(diff.maxChannel, worst);
            diff.over += worst > tolerance;
            ++diff.compared;
        }
    return diff;
}

inline ImageDiff compareImages(const Image& a, const Image& b, int tolerance)
{
    return compareImages(a, b, tolerance, [](int, int) { return true; });
}

// The share of a frame well above the dark background: the object's pixels.
inline double litShare(const Image& picture)
{
    long lit = 0;
    for (int y = 0; y < picture.height; ++y)
        for (int x = 0; x < picture.width; ++x)
            lit += picture.pixel(x, y)[0] + picture.pixel(x, y)[1] + picture.pixel(x, y)[2] > 120;
    return double(lit) / (picture.width * picture.height);
}

}  // namespace spheremap::testing
