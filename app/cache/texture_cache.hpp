// The decoded-texture cache: RGBA pixels kept on disk so a restart shows its first frame
// without decoding (or loading the image module at all). Entries are untrusted input too:
// each is read only if it is a regular file of exactly the size its header says, with a
// checksum over the pixels; anything else is deleted and rebuilt by the caller.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "cache_entry.hpp"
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

// An entry's header, checked against the entry's size: what is known before the pixels
// are read (and before anything the header asks for is allocated).
struct TextureCacheHeader {
    std::string key;             // the key it was written for
    int width = 0, height = 0;   // at most kMaxDecodedSide each
    std::uint64_t checksum = 0;  // contentHash of the pixels
    std::size_t pixelOffset = 0; // where the width * height * 4 pixel bytes start
};

// The pure half of reading an entry, shared by the cache and its fuzz target: `start` is the
// entry's first bytes (its header, or all of it), `entrySize` its size in bytes. Nothing if
// the magic, key length, sides or size disagree.
std::optional<TextureCacheHeader> parseTextureCacheHeader(std::span<const std::uint8_t> start, std::uint64_t entrySize);
// Whether `pixels` are the entry's: width * height * 4 bytes with the header's checksum.
bool textureCachePixelsMatch(const TextureCacheHeader& header, std::span<const std::uint8_t> pixels);
// The most header bytes an entry can have (read this much, or the whole entry if shorter).
std::size_t textureCacheHeaderBytes();

}  // namespace spheremap
