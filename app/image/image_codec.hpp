// The seam between the app and app/image/image_oiio.cpp, which is built as a module of its
// own and loaded on first use. Debian's OpenImageIO pulls in ~270 libraries (OpenCV,
// FFmpeg, GDAL, ...): linking it costs every start ~0.35 s and ~130 MB before main()
// runs. Loaded only when an image must really be decoded or written, a kiosk with a warm
// texture cache never maps it at all.
#pragma once

#include <string>
#include <vector>

#include "pixels.hpp"

namespace spheremap {

// What a decoded map may measure on its longer side: about what the GPUs of the boards we
// run on show (larger files are reduced while they are read, never held at full size).
constexpr int kMaxDecodedSide = 4096;

// Names what the decoder returns, in texture-cache keys: change it when that changes.
inline constexpr const char* kTextureCacheVariant = "rgba8-max4096-v2";

struct ImageCodec {
    // Each returns false and sets `error` (one line naming the file) on failure.
    bool (*load)(const std::string& path, Image& out, std::string& error);
    // The bytes of a file in the format `name`'s extension says (image.hpp writes them).
    bool (*encode)(const std::string& name, const Image& image, std::vector<unsigned char>& bytes, std::string& error);
    void (*setThreads)(int threads);
    bool (*loadFloat)(const std::string& path, FloatImage& out, std::string& error);  // unclamped, for convert
    bool (*encodeFloat)(const std::string& name, const FloatImage& image, std::vector<unsigned char>& bytes,
                        std::string& error);
};

}  // namespace spheremap

// The module's one export.
extern "C" const spheremap::ImageCodec* spheremap_image_codec();
