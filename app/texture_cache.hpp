// The decoded-texture cache: RGBA pixels kept on disk so a restart shows its first frame
// without decoding (or loading the image module at all). Entries are untrusted input too:
// each is read only if it is a regular file of exactly the size its header says, with a
// checksum over the pixels; anything else is deleted and rebuilt by the caller.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "image.hpp"

namespace spheremap {

// $SPHEREMAP_CACHE ("off" disables it), systemd's $CACHE_DIRECTORY, $XDG_CACHE_HOME/spheremap
// or ~/.cache/spheremap; empty when off or unknown.
std::filesystem::path textureCacheFolder();

// Names the file's content: its absolute path, size and a 64-bit hash of its bytes, plus
// `variant` (what the decoder was asked for). A file replaced by another of the same size
// and mtime gets a new key; the same file copied elsewhere and back (a new inode and ctime,
// as a VM's or an image's root file system gives it) keeps its entry. Reading the source
// costs far less than decoding it. Empty if it cannot be read as a regular file.
std::string textureCacheKey(const std::filesystem::path& file, const std::string& variant);

// The cached pixels for `key`, or nothing. A damaged entry is deleted.
std::optional<Image> readCachedTexture(const std::filesystem::path& folder, const std::string& key);

// Best effort: a cache that cannot be written only costs speed.
void writeCachedTexture(const std::filesystem::path& folder, const std::string& key, const Image& image);

// Where the entry for `key` lives (for tests).
std::filesystem::path cachedTexturePath(const std::filesystem::path& folder, const std::string& key);

// 64-bit FNV-1a over the bytes, continuing from `hash`.
constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;
std::uint64_t fnv1a64(const std::uint8_t* data, std::size_t size, std::uint64_t hash = kFnvOffset);

}  // namespace spheremap
