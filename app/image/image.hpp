// Images in memory and through OpenImageIO. Every image read or written goes through here.
#pragma once

#include <filesystem>
#include <string>

#include "errors.hpp"
#include "pixels.hpp"
#include "whole_file.hpp"

namespace spheremap {

// Reads an image as float RGB through the module, in this process, with no cache and the
// same header checks and size reduction as decodeImageFile; values are not clamped. Throws
// InputError naming the file on failure.
FloatImage loadFloatImage(const std::filesystem::path& path);
// Writes float RGB (an .hdr or .exr, by the name) through the module; rows flipped back.
void writeFloatImage(const std::filesystem::path& path, const FloatImage& image);

// Decodes any image OpenImageIO knows (PNG, JPEG, EXR, HDR, TIFF, ...) in this process
// through the module, with no cache: gray is spread to RGB, a missing alpha becomes opaque,
// float (linear) images are clamped and encoded to sRGB, rows are flipped to bottom-up.
// Sizes are checked from the header before decoding (image_oiio.cpp), and larger images
// are reduced to kMaxDecodedSide while they are read. Throws InputError naming the file.
// The show reads images with loadImage (decoder.hpp): at arm's length, through the cache.
Image decodeImageFile(const std::filesystem::path& path);

// Throws InputError unless `path` is a regular file this process may read: a permission
// problem is said as one, before any decoder sees the file.
void checkReadable(const std::filesystem::path& path);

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

// Throws ImageModuleMissing (not first) once the module is known to be missing, here or
// in a decoder child (remembered with rememberImageModuleMissing): no child is started then.
void checkImageModuleNotMissing();
void rememberImageModuleMissing(const std::string& line);

// Keeps OpenImageIO's thread pool small: a kiosk has other work to do.
void configureImageLibrary(int threads);

// Loads the image module now rather than on first use (the decoder child does, so that its
// CPU limit counts the decoding, not the loading), without starting its thread pool (the
// decoder server forks copies of itself, which must not hold a pool's locks). Throws
// ImageModuleMissing.
void loadImageModule();

}  // namespace spheremap
