// A fast 64-bit hash of bytes: XXH3 (libxxhash, inlined from its header, so nothing more
// to load at run time). Names cache entries by their files' contents and checks an entry's
// payload; not for security.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace spheremap {

inline std::uint64_t contentHash(const void* data, std::size_t size) { return XXH3_64bits(data, size); }

// The same hash over parts given one after another (equal to contentHash of them joined).
class ContentHash {
public:
    ContentHash() { XXH3_64bits_reset(&state_); }
    ContentHash(const ContentHash&) = delete;
    ContentHash& operator=(const ContentHash&) = delete;
    void add(const void* data, std::size_t size) { XXH3_64bits_update(&state_, data, size); }
    void add(std::string_view text) { add(text.data(), text.size()); }
    std::uint64_t value() const { return XXH3_64bits_digest(&state_); }

private:
    XXH3_state_t state_;
};

}  // namespace spheremap
