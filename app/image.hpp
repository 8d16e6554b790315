// Images in memory and through OpenImageIO. Every image read or written goes through here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "errors.hpp"
#include "whole_file.hpp"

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

// Linear-light or encoded float RGB as read for conversion (app/convert.hpp): `hdr` is true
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

// Reads an image as float RGB through the module, in this process, with no cache and the
// same header checks and size reduction as loadImage; values are not clamped. Throws
// InputError naming the file on failure.
FloatImage loadFloatImage(const std::filesystem::path& path);
// Writes float RGB (an .hdr or .exr, by the name) through the module; rows flipped back.
void writeFloatImage(const std::filesystem::path& path, const FloatImage& image);

// Reads any image OpenImageIO knows (PNG, JPEG, EXR, HDR, TIFF, ...): gray is spread to
// RGB, a missing alpha becomes opaque, float (linear) images are clamped and encoded to
// sRGB, rows are flipped to bottom-up. Sizes are checked from the header before decoding
// (image_oiio.cpp), and larger images are reduced to kMaxDecodedSide while they are read.
// Throws InputError naming the file on failure.
Image loadImage(const std::filesystem::path& path);

// Decodes in this process through the module, with no cache (loadImage's cache-miss path).
Image decodeImageFile(const std::filesystem::path& path);

// Resizes by area averaging (no module needed); used for power-of-two masks and oversized maps.
Image resizeImage(const Image& image, int width, int height);

// Writes a PNG through the module, or a binary PPM (no module needed) when the path ends
// in .ppm; rows are flipped back to top-down. The file is whole or not written
// (whole_file.hpp); throws InputError naming the file on failure (a full disk too).
void writeImage(const std::filesystem::path& path, const Image& image, const WholeFileOptions& options = {});

// The image module cannot be loaded. Thrown by every call that needs it; `firstReport`
// is true only the first time in the process, so callers can say it once and then fall
// back quietly.
struct ImageModuleMissing : InputError {
    ImageModuleMissing(const std::string& line, bool first) : InputError(line), firstReport(first) {}
    bool firstReport;
};

// Keeps OpenImageIO's thread pool small: a kiosk has other work to do.
void configureImageLibrary(int threads);

// Loads the image module now rather than on first use (the decoder child does, so that its
// CPU limit counts the decoding, not the loading), without starting its thread pool (the
// decoder server forks copies of itself, which must not hold a pool's locks). Throws
// ImageModuleMissing.
void loadImageModule();

}  // namespace spheremap
