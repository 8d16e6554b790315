#include "texture_cache.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fd_io.hpp"
#include "image_codec.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'S', 'M', 'R', 'G', 'B', 'A', '0', '2'};
constexpr std::uint32_t kMaxKeyLength = 4096;
// Larger sources are decoded every time rather than hashed (no real map is this big).
constexpr off_t kMaxHashedBytes = off_t(1) << 30;

// magic, key length, key, width, height, checksum, then width * height * 4 bytes.
constexpr std::size_t kFixedHeaderBytes = 8 + 4 + 4 + 4 + 8;
std::uint64_t entrySize(std::uint64_t keyLength, std::uint64_t width, std::uint64_t height)
{
    return kFixedHeaderBytes + keyLength + width * height * 4;
}

// Little by little through a header in memory; every read checks what is left.
struct HeaderReader {
    std::span<const std::uint8_t> bytes;
    std::size_t at = 0;
    bool take(void* out, std::size_t size)
    {
        if (bytes.size() - at < size) return false;
        std::memcpy(out, bytes.data() + at, size);
        at += size;
        return true;
    }
};

enum class Entry { Good, Missing, OtherKey, Damaged };

Entry readEntry(const fs::path& file, const std::string& key, Image& image)
{
    // O_NONBLOCK: a FIFO planted here must not hang the start; O_NOFOLLOW: nor a link.
    const Fd fd(open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
    if (fd.get() < 0) return errno == ENOENT ? Entry::Missing : Entry::Damaged;
    struct stat info {};
    if (fstat(fd.get(), &info) != 0 || !S_ISREG(info.st_mode)) return Entry::Damaged;
    const auto fileSize = std::uint64_t(info.st_size);
    std::vector<std::uint8_t> start(std::min<std::uint64_t>(fileSize, textureCacheHeaderBytes()));
    if (!readAll(fd.get(), start.data(), start.size())) return Entry::Damaged;
    const auto header = parseTextureCacheHeader(start, fileSize);
    if (!header) return Entry::Damaged;
    if (header->key != key) return Entry::OtherKey;  // another file with the same hash
    // The pixels go straight into the image (no second copy): the header said how many.
    Image loaded{header->width, header->height};
    const std::size_t inStart = start.size() - header->pixelOffset;  // pixels already read
    std::memcpy(loaded.rgba.data(), start.data() + header->pixelOffset, inStart);
    if (!readAll(fd.get(), loaded.rgba.data() + inStart, loaded.rgba.size() - inStart) ||
        !textureCachePixelsMatch(*header, loaded.rgba))
        return Entry::Damaged;
    image = std::move(loaded);
    return Entry::Good;
}

}  // namespace

std::size_t textureCacheHeaderBytes() { return kFixedHeaderBytes + kMaxKeyLength; }

std::optional<TextureCacheHeader> parseTextureCacheHeader(std::span<const std::uint8_t> start, std::uint64_t entrySizeBytes)
{
    // Sizes are checked before anything the header asks for is allocated.
    if (entrySizeBytes > entrySize(kMaxKeyLength, kMaxDecodedSide, kMaxDecodedSide)) return std::nullopt;
    HeaderReader in{start};
    char magic[8];
    std::uint32_t keyLength = 0;
    if (!in.take(magic, 8) || std::memcmp(magic, kMagic, 8) != 0) return std::nullopt;
    if (!in.take(&keyLength, 4) || keyLength > kMaxKeyLength || start.size() - in.at < keyLength) return std::nullopt;
    TextureCacheHeader header;
    header.key.assign(reinterpret_cast<const char*>(start.data() + in.at), keyLength);
    in.at += keyLength;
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
           fnv1a64(pixels.data(), pixels.size()) == header.checksum;
}

std::uint64_t fnv1a64(const std::uint8_t* data, std::size_t size, std::uint64_t hash)
{
    for (std::size_t i = 0; i < size; ++i) hash = (hash ^ data[i]) * 0x100000001b3ull;
    return hash;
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
    std::uint64_t hash = kFnvOffset;
    std::vector<std::uint8_t> chunk(std::size_t(1) << 20);
    std::uint64_t total = 0;
    for (;;) {
        const ssize_t n = read(fd.get(), chunk.data(), chunk.size());
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return {};
        if (n == 0) break;
        hash = fnv1a64(chunk.data(), std::size_t(n), hash);
        total += std::uint64_t(n);
    }
    std::error_code error;
    const auto absolute = fs::absolute(file, error).lexically_normal().string();
    char digest[17];
    std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(hash));
    return variant + "|" + absolute + "|" + std::to_string(total) + "|" + digest;
}

fs::path cachedTexturePath(const fs::path& folder, const std::string& key)
{
    char name[32];
    const auto hash = fnv1a64(reinterpret_cast<const std::uint8_t*>(key.data()), key.size());
    std::snprintf(name, sizeof name, "%016llx.rgba", static_cast<unsigned long long>(hash));
    return folder / name;
}

std::optional<Image> readCachedTexture(const fs::path& folder, const std::string& key)
{
    if (folder.empty() || key.empty()) return std::nullopt;
    const fs::path file = cachedTexturePath(folder, key);
    Image image;
    switch (readEntry(file, key, image)) {
    case Entry::Good:
        return image;
    case Entry::Damaged: {
        std::error_code ignored;
        fs::remove(file, ignored);  // rebuilt by the caller's decode
        return std::nullopt;
    }
    default:
        return std::nullopt;
    }
}

void writeCachedTexture(const fs::path& folder, const std::string& key, const Image& image)
{
    if (folder.empty() || key.empty() || key.size() > kMaxKeyLength || image.empty() ||
        image.width > kMaxDecodedSide || image.height > kMaxDecodedSide)
        return;
    std::error_code error;
    fs::create_directories(folder, error);
    const fs::path file = cachedTexturePath(folder, key);
    const fs::path temporary = file.string() + "." + std::to_string(getpid());
    bool ok = false;
    {
        const Fd fd(open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644));
        if (fd.get() < 0) return;
        const auto keyLength = std::uint32_t(key.size());
        const auto width = std::uint32_t(image.width), height = std::uint32_t(image.height);
        const std::uint64_t checksum = fnv1a64(image.rgba.data(), image.rgba.size());
        ok = writeAll(fd.get(), kMagic, 8) && writeAll(fd.get(), &keyLength, 4) && writeAll(fd.get(), key.data(), keyLength) &&
             writeAll(fd.get(), &width, 4) && writeAll(fd.get(), &height, 4) && writeAll(fd.get(), &checksum, 8) &&
             writeAll(fd.get(), image.rgba.data(), image.rgba.size());
    }
    if (ok) fs::rename(temporary, file, error);  // atomic: readers see all or nothing
    if (!ok || error) fs::remove(temporary, error);
}

}  // namespace spheremap
