// What the on-disk caches of decoded things (texture_cache.hpp, mesh_cache.hpp) share:
// where a key's entry lives, reading an entry as the untrusted input it is (a regular file
// only: never a FIFO, a device or a link; a damaged one deleted so the caller rebuilds it),
// writing one atomically, the header's key, and the checksum.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <utility>

namespace spheremap {

// Keys longer than this are not stored (no real path is this long).
constexpr std::uint32_t kMaxCacheKeyLength = 4096;

// `folder`/<64-bit hash of the key><extension> (extension with its dot: ".rgba").
std::filesystem::path cacheEntryPath(const std::filesystem::path& folder, const std::string& key,
                                     const std::string& extension);

enum class CacheEntry { Good, Missing, OtherKey, Damaged };

// Opens `file` without following a link or blocking on a FIFO and, if it is a regular
// file, hands its descriptor and size to `read`, whose verdict is returned. Damaged (a
// FIFO, device, directory or link, or `read`'s verdict) deletes the entry.
CacheEntry readCacheEntry(const std::filesystem::path& file,
                          const std::function<CacheEntry(int fd, std::uint64_t size)>& read);

// Best effort: the parts, in order, into a temporary file beside `file` (unique per call,
// so threads and processes writing the same key do not mix), renamed into place so a
// reader sees all of an entry or none. Creates the folder.
void writeCacheEntry(const std::filesystem::path& file, std::initializer_list<std::pair<const void*, std::size_t>> parts);

// Little by little through an entry's first bytes in memory; every read checks what is left.
struct CacheHeaderReader {
    std::span<const std::uint8_t> bytes;
    std::size_t at = 0;
    bool take(void* out, std::size_t size)
    {
        if (bytes.size() - at < size) return false;
        std::memcpy(out, bytes.data() + at, size);
        at += size;
        return true;
    }
    // The 8-byte magic, then a 32-bit key length (at most kMaxCacheKeyLength) and the key.
    std::optional<std::string> magicAndKey(const char (&magic)[8]);
};

}  // namespace spheremap
