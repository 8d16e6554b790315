#include "mesh_cache.hpp"

#include <cmath>
#include <vector>

#include <unistd.h>

#include "cache_entry.hpp"
#include "content_hash.hpp"
#include "fd_io.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

static_assert(sizeof(Vertex) == 32, "the entry stores Vertex as 8 floats");

// magic, key length, key, vertex count, index count, flags, checksum, then the vertices
// (sizeof(Vertex) bytes each) and the indices (4 bytes each), little-endian as written.
constexpr std::size_t kFixedHeaderBytes = 8 + 4 + 8 + 8 + 8 + 8;
// No more than the decoder may hand back: an entry is never larger than a reply.
const std::uint64_t kMaxPayloadBytes = kMaxDecodedBytes;

std::uint64_t payloadBytes(std::uint64_t vertexCount, std::uint64_t indexCount)
{
    return vertexCount * sizeof(Vertex) + indexCount * sizeof(std::uint32_t);
}

std::uint64_t arraysChecksum(const Mesh& mesh)
{
    ContentHash hash;
    hash.add(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vertex));
    hash.add(mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    return hash.value();
}

CacheEntry readEntry(int fd, std::uint64_t fileSize, const std::string& key, Mesh& mesh)
{
    std::vector<std::uint8_t> start(std::min<std::uint64_t>(fileSize, meshCacheHeaderBytes()));
    if (!readAll(fd, start.data(), start.size())) return CacheEntry::Damaged;
    const auto header = parseMeshCacheHeader(start, fileSize);
    if (!header) return CacheEntry::Damaged;
    if (header->key != key) return CacheEntry::OtherKey;  // another file with the same hash
    // The arrays go straight into the mesh: the header (checked against the size) said how big.
    Mesh loaded;
    loaded.vertices.resize(std::size_t(header->vertexCount));
    loaded.indices.resize(std::size_t(header->indexCount));
    loaded.closed = header->closed;
    if (lseek(fd, off_t(header->payloadOffset), SEEK_SET) != off_t(header->payloadOffset) ||
        !readAll(fd, loaded.vertices.data(), loaded.vertices.size() * sizeof(Vertex)) ||
        !readAll(fd, loaded.indices.data(), loaded.indices.size() * sizeof(std::uint32_t)) ||
        !meshCacheEntryMatches(*header, loaded))
        return CacheEntry::Damaged;
    mesh = std::move(loaded);
    return CacheEntry::Good;
}

}  // namespace

std::size_t meshCacheHeaderBytes() { return kFixedHeaderBytes + kMaxCacheKeyLength; }

std::optional<MeshCacheHeader> parseMeshCacheHeader(std::span<const std::uint8_t> start, std::uint64_t entrySize)
{
    // Sizes are checked before anything the header asks for is allocated.
    if (entrySize > meshCacheHeaderBytes() + kMaxPayloadBytes) return std::nullopt;
    CacheHeaderReader in{start};
    auto key = in.magicAndKey(kMeshEntries.magic);
    if (!key) return std::nullopt;
    MeshCacheHeader header;
    header.key = std::move(*key);
    std::uint64_t flags = 0;
    if (!in.take(&header.vertexCount, 8) || !in.take(&header.indexCount, 8) || !in.take(&flags, 8) ||
        !in.take(&header.checksum, 8))
        return std::nullopt;
    // Each count alone within the limit, so their sum below cannot overflow.
    const std::uint64_t maxVertices = kMaxPayloadBytes / sizeof(Vertex), maxIndices = kMaxPayloadBytes / 4;
    if (header.vertexCount < 3 || header.vertexCount > maxVertices || header.indexCount < 3 ||
        header.indexCount > maxIndices || header.indexCount % 3 != 0 || flags > 1)
        return std::nullopt;
    const std::uint64_t payload = payloadBytes(header.vertexCount, header.indexCount);
    if (payload > kMaxPayloadBytes || entrySize != in.at + payload) return std::nullopt;
    header.closed = flags == 1;
    header.payloadOffset = in.at;
    return header;
}

bool meshCacheEntryMatches(const MeshCacheHeader& header, const Mesh& mesh)
{
    if (mesh.vertices.size() != header.vertexCount || mesh.indices.size() != header.indexCount ||
        arraysChecksum(mesh) != header.checksum)
        return false;
    // A checksum is no signature: what the GPU trusts is checked as the decoder's reply is.
    for (const std::uint32_t index : mesh.indices)
        if (index >= mesh.vertices.size()) return false;
    for (const Vertex& v : mesh.vertices)
        if (!std::isfinite(v.position.x + v.position.y + v.position.z + v.normal.x + v.normal.y + v.normal.z + v.uv.x + v.uv.y))
            return false;
    return true;
}

std::string meshCacheKey(const fs::path& file)
{
    return textureCacheKey(file, "mesh-loader-" + std::to_string(kMeshLoaderVersion));
}

fs::path cachedMeshPath(const fs::path& folder, const std::string& key) { return cacheEntryPath(folder, kMeshEntries, key); }

std::optional<Mesh> readCachedMesh(const fs::path& folder, const std::string& key)
{
    if (folder.empty() || key.empty()) return std::nullopt;
    Mesh mesh;
    const auto read = [&](int fd, std::uint64_t size) { return readEntry(fd, size, key, mesh); };
    if (readCacheEntry(cachedMeshPath(folder, key), read) != CacheEntry::Good) return std::nullopt;
    return mesh;
}

void writeCachedMesh(const fs::path& folder, const std::string& key, const Mesh& mesh)
{
    if (folder.empty() || key.empty() || key.size() > kMaxCacheKeyLength || mesh.vertices.size() < 3 ||
        mesh.indices.size() < 3 || mesh.indices.size() % 3 != 0 ||
        payloadBytes(mesh.vertices.size(), mesh.indices.size()) > kMaxPayloadBytes)
        return;
    const auto keyLength = std::uint32_t(key.size());
    const std::uint64_t vertexCount = mesh.vertices.size(), indexCount = mesh.indices.size();
    const std::uint64_t flags = mesh.closed ? 1 : 0, checksum = arraysChecksum(mesh);
    writeCacheEntry(cachedMeshPath(folder, key), {{kMeshEntries.magic.data(), 8},
                                                  {&keyLength, 4},
                                                  {key.data(), keyLength},
                                                  {&vertexCount, 8},
                                                  {&indexCount, 8},
                                                  {&flags, 8},
                                                  {&checksum, 8},
                                                  {mesh.vertices.data(), vertexCount * sizeof(Vertex)},
                                                  {mesh.indices.data(), indexCount * sizeof(std::uint32_t)}});
}

Mesh loadMeshThroughCache(const fs::path& folder, const fs::path& file, const std::function<Mesh(const fs::path&)>& decode)
{
    const std::string key = folder.empty() ? std::string{} : meshCacheKey(file);
    if (auto cached = readCachedMesh(folder, key)) return std::move(*cached);
    Mesh mesh = decode(file);  // a refusal throws past the store
    writeCachedMesh(folder, key, mesh);
    return mesh;
}

}  // namespace spheremap
