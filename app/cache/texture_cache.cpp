#include "texture_cache.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "content_hash.hpp"
#include "fd_io.hpp"
#include "image_codec.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kMaxKeyLength = kMaxCacheKeyLength;
// Larger sources are decoded every time rather than hashed (no real map is this big).
constexpr off_t kMaxHashedBytes = off_t(1) << 30;

// magic, key length, key, width, height, checksum, then width * height * 4 bytes.
constexpr std::size_t kFixedHeaderBytes = 8 + 4 + 4 + 4 + 8;
std::uint64_t entrySize(std::uint64_t keyLength, std::uint64_t width, std::uint64_t height)
{
    return kFixedHeaderBytes + keyLength + width * height * 4;
}

CacheEntry readEntry(int fd, std::uint64_t fileSize, const std::string& key, Image& image)
{
    std::vector<std::uint8_t> start(std::min<std::uint64_t>(fileSize, textureCacheHeaderBytes()));
    if (!readAll(fd, start.data(), start.size())) return CacheEntry::Damaged;
    const auto header = parseTextureCacheHeader(start, fileSize);
    if (!header) return CacheEntry::Damaged;
    if (header->key != key) return CacheEntry::OtherKey;  // another file with the same hash
    // The pixels go straight into the image (no second copy): the header said how many.
    Image loaded{header->width, header->height};
    const std::size_t inStart = start.size() - header->pixelOffset;  // pixels already read
    std::memcpy(loaded.rgba.data(), start.data() + header->pixelOffset, inStart);
    if (!readAll(fd, loaded.rgba.data() + inStart, loaded.rgba.size() - inStart) ||
        !textureCachePixelsMatch(*header, loaded.rgba))
        return CacheEntry::Damaged;
    image = std::move(loaded);
    return CacheEntry::Good;
}

}  // namespace

std::size_t textureCacheHeaderBytes() { return kFixedHeaderBytes + kMaxKeyLength; }

std::optional<TextureCacheHeader> parseTextureCacheHeader(std::span<const std::uint8_t> start, std::uint64_t entrySizeBytes)
{
    // Sizes are checked before anything the header asks for is allocated.
    if (entrySizeBytes > entrySize(kMaxKeyLength, kMaxDecodedSide, kMaxDecodedSide)) return std::nullopt;
    CacheHeaderReader in{start};
    auto key = in.magicAndKey(kTextureEntries.magic);
    if (!key) return std::nullopt;
    const auto keyLength = std::uint32_t(key->size());
    TextureCacheHeader header;
    header.key = std::move(*key);
    std::uint32_t width = 0, height = 0;
    if (!in.take(&width, 4) || !in.take(&height, 4) || !in.take(&header.checksum, 8)) return std::nullopt;
    if (width == 0 || height == 0 || width > kMaxDecodedSide || height > kMaxDecodedSide ||
        entrySizeBytes != entrySize(keyLength, width, height))
        return std::nullopt;
    header.width = int(width);
    header.height = int(height);
    header.pixelOffset = in.at;
    return header;
}

bool textureCachePixelsMatch(const TextureCacheHeader& header, std::span<const std::uint8_t> pixels)
{
    return pixels.size() == std::size_t(header.width) * std::size_t(header.height) * 4 &&
           contentHash(pixels.data(), pixels.size()) == header.checksum;
}

fs::path textureCacheFolder()
{
    for (const char* variable : {"SPHEREMAP_CACHE", "CACHE_DIRECTORY"})  // the latter: systemd's CacheDirectory=
        if (const char* value = std::getenv(variable); value && *value)
            return std::string(value) == "off" ? fs::path{} : fs::path(value);
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "spheremap";
    if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache/spheremap";
    return {};
}

std::string textureCacheKey(const fs::path& file, const std::string& variant)
{
    // O_NONBLOCK: a FIFO in the settings must not hang the start (it is refused later).
    const Fd fd(open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK));
    struct stat info {};
    if (fd.get() < 0 || fstat(fd.get(), &info) != 0 || !S_ISREG(info.st_mode) || info.st_size > kMaxHashedBytes) return {};
    ContentHash hash;
    std::vector<std::uint8_t> chunk(std::size_t(1) << 20);
    std::uint64_t total = 0;
    for (;;) {
        const ssize_t n = read(fd.get(), chunk.data(), chunk.size());
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return {};
        if (n == 0) break;
        hash.add(chunk.data(), std::size_t(n));
        total += std::uint64_t(n);
    }
    std::error_code error;
    const auto absolute = fs::absolute(file, error).lexically_normal().string();
    char digest[17];
    std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(hash.value()));
    return variant + "|" + absolute + "|" + std::to_string(total) + "|" + digest;
}

fs::path cachedTexturePath(const fs::path& folder, const std::string& key) { return cacheEntryPath(folder, kTextureEntries, key); }

std::optional<Image> readCachedTexture(const fs::path& folder, const std::string& key)
{
    if (folder.empty() || key.empty()) return std::nullopt;
    Image image;
    const auto read = [&](int fd, std::uint64_t size) { return readEntry(fd, size, key, image); };
    if (readCacheEntry(cachedTexturePath(folder, key), read) != CacheEntry::Good) return std::nullopt;
    return image;
}

void writeCachedTexture(const fs::path& folder, const std::string& key, const Image& image)
{
    if (folder.empty() || key.empty() || key.size() > kMaxKeyLength || image.empty() ||
        image.width > kMaxDecodedSide || image.height > kMaxDecodedSide)
        return;
    const auto keyLength = std::uint32_t(key.size());
    const auto width = std::uint32_t(image.width), height = std::uint32_t(image.height);
    const std::uint64_t checksum = contentHash(image.rgba.data(), image.rgba.size());
    writeCacheEntry(cachedTexturePath(folder, key), {{kTextureEntries.magic.data(), 8},
                                                     {&keyLength, 4},
                                                     {key.data(), keyLength},
                                                     {&width, 4},
                                                     {&height, 4},
                                                     {&checksum, 8},
                                                     {image.rgba.data(), image.rgba.size()}});
}

}  // namespace spheremap
