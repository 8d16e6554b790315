// What the on-disk caches (texture_cache.hpp, mesh_cache.hpp, program_cache.hpp) share:
// the kinds of entry and their names, reading an entry as the untrusted input it is (a
// regular file only: never a FIFO, a device or a link; a damaged one deleted so the caller
// rebuilds it), marking it used, writing one atomically, the header's key, and the checksum.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace spheremap {

// Keys longer than this are not stored (no real path is this long).
constexpr std::uint32_t kMaxCacheKeyLength = 4096;
// The most a decoder child hands back (its output limit, decoder_protocol.hpp), and so
// the most pixels or vertices one cache entry may hold.
constexpr std::uint64_t kMaxDecodedBytes = std::uint64_t(256) << 20;

// Each kind of entry the caches write: its file name (prefix, 16 hex digits, extension)
// and the 8 bytes it begins with. Bump a magic's digit when its format changes: the sweep
// (cache_sweep.hpp) then removes the old entries, which nothing would read again.
struct CacheKind {
    std::string_view prefix, extension;
    std::array<char, 8> magic;
};
inline constexpr CacheKind kTextureEntries{"", ".rgba", {'S', 'M', 'R', 'G', 'B', 'A', '0', '3'}};  // 03: XXH3
inline constexpr CacheKind kMeshEntries{"", ".mesh", {'S', 'M', 'M', 'E', 'S', 'H', '0', '2'}};     // 02: XXH3
inline constexpr CacheKind kProgramEntries{"program-", ".bin", {'S', 'M', 'P', 'R', 'O', 'G', '2', '\n'}};  // 2: XXH3
inline constexpr std::array kCacheKinds{kTextureEntries, kMeshEntries, kProgramEntries};

// `folder`/<prefix><64-bit hash of the key><extension>.
std::filesystem::path cacheEntryPath(const std::filesystem::path& folder, const CacheKind& kind, std::string_view key);

enum class CacheEntry { Good, Missing, OtherKey, Damaged };

// Opens `file` without following a link or blocking on a FIFO and, if it is a regular
// file, hands its descriptor and size to `read`, whose verdict is returned. Good marks the
// entry used (its mtime set to now: the sweep removes the least recently used first).
// Damaged (a FIFO, device, directory or link, or `read`'s verdict) deletes the entry.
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
    std::optional<std::string> magicAndKey(const std::array<char, 8>& magic);
};

}  // namespace spheremap
