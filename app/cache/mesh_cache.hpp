// The decoded-mesh cache: a model file's vertex and index arrays, as the loader left them
// (normals and UVs made, fitted to the unit sphere), kept beside the texture cache's
// entries so a restart shows the object without starting a decoder. Entries are untrusted
// input: read only if a regular file of exactly the size its header says, within the
// decoder's output limit, with a checksum over the arrays and every index and number
// checked as the decoder's reply is; anything else is deleted and rebuilt.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "mesh.hpp"

namespace spheremap {

// Part of every entry's key: bump it whenever what loadMesh returns for a file changes
// (a loader fix, new normals or UVs, another fit), so old entries are not shown.
constexpr int kMeshLoaderVersion = 1;

// The key of `file`'s entry: texture_cache.hpp's (path, size, hash of the bytes) with the
// loader version. Empty if the file cannot be read as a regular file.
std::string meshCacheKey(const std::filesystem::path& file);

// The cached mesh for `key` in `folder`, or nothing. A damaged entry is deleted.
std::optional<Mesh> readCachedMesh(const std::filesystem::path& folder, const std::string& key);
// Best effort: a cache that cannot be written only costs time.
void writeCachedMesh(const std::filesystem::path& folder, const std::string& key, const Mesh& mesh);
// Where the entry for `key` lives (for tests).
std::filesystem::path cachedMeshPath(const std::filesystem::path& folder, const std::string& key);

// `file`'s mesh from the cache in `folder` (empty: no cache), else `decode(file)`, stored
// there. A refused file (decode throws) is not stored. Synchronous; safe to call from any
// thread (nothing shared but the files, each written whole and renamed into place).
Mesh loadMeshThroughCache(const std::filesystem::path& folder, const std::filesystem::path& file,
                          const std::function<Mesh(const std::filesystem::path&)>& decode);

// An entry's header, checked against the entry's size before anything is allocated.
struct MeshCacheHeader {
    std::string key;
    std::uint64_t vertexCount = 0, indexCount = 0;
    bool closed = false;
    std::uint64_t checksum = 0;    // contentHash of the vertex bytes, then the index bytes
    std::size_t payloadOffset = 0; // where the vertices start; the indices follow them
};

// The pure half of reading an entry, shared with its fuzz target: `start` is the entry's
// first bytes (meshCacheHeaderBytes(), or all of it if shorter), `entrySize` its size.
std::optional<MeshCacheHeader> parseMeshCacheHeader(std::span<const std::uint8_t> start, std::uint64_t entrySize);
// Whether `mesh` (its arrays read from the entry) is the entry's: the header's counts and
// checksum, every index in range and every number finite.
bool meshCacheEntryMatches(const MeshCacheHeader& header, const Mesh& mesh);
std::size_t meshCacheHeaderBytes();
}  // namespace spheremap
