// Fuzz target for a mesh-cache entry: the bytes are a whole entry file, read by the same
// pure steps the cache uses (mesh_cache.hpp): the header checked against the entry's size,
// then the arrays against the header's checksum, indices and numbers. Nothing may crash,
// and an accepted header must describe exactly the bytes there are.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "mesh_cache.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    const std::span<const std::uint8_t> entry(data, size);
    // The cache reads at most the header's bytes first, as a short read would give them.
    const auto header = parseMeshCacheHeader(entry.first(std::min(size, meshCacheHeaderBytes())), size);
    if (!header) return 0;
    const std::size_t vertexBytes = std::size_t(header->vertexCount) * sizeof(Vertex);
    const std::size_t indexBytes = std::size_t(header->indexCount) * sizeof(std::uint32_t);
    if (header->payloadOffset > size || size - header->payloadOffset != vertexBytes + indexBytes) std::abort();  // a lying header got through
    // What the cache then allocates and reads, and the check it makes.
    Mesh mesh;
    mesh.vertices.resize(std::size_t(header->vertexCount));
    mesh.indices.resize(std::size_t(header->indexCount));
    std::memcpy(mesh.vertices.data(), data + header->payloadOffset, vertexBytes);
    std::memcpy(mesh.indices.data(), data + header->payloadOffset + vertexBytes, indexBytes);
    if (meshCacheEntryMatches(*header, mesh))
        for (const std::uint32_t index : mesh.indices)
            if (index >= mesh.vertices.size()) std::abort();  // an index past the vertices passed
    return 0;
}
