// Fuzz target for a texture-cache entry: the bytes are a whole entry file, read by the same
// two pure steps the cache uses (texture_cache.hpp): the header checked against the
// entry's size, then the pixels against the header's checksum. Nothing may crash, and an
// accepted header must describe exactly the bytes there are.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "texture_cache.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    const std::span<const std::uint8_t> entry(data, size);
    // The cache hands over at most the header's bytes first, as a short read would.
    const std::span<const std::uint8_t> start = entry.first(std::min(size, textureCacheHeaderBytes()));
    const auto header = parseTextureCacheHeader(start, size);
    if (!header) return 0;
    const std::size_t pixelBytes = std::size_t(header->width) * std::size_t(header->height) * 4;
    if (header->pixelOffset > size || size - header->pixelOffset != pixelBytes) std::abort();  // a lying header got through
    if (textureCachePixelsMatch(*header, entry.subspan(header->pixelOffset))) {
        const Image image(header->width, header->height);  // what the cache then allocates
        if (image.rgba.size() != pixelBytes) std::abort();
    }
    return 0;
}
