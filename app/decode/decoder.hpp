// Decoding at arm's length: images and model files come from whoever made them, so the
// third-party parsers (OpenImageIO, tinyobjloader, tinygltf) run in a short-lived child
// of this binary (re-executed, with a hidden subcommand) under limits on memory, CPU time,
// files and output, with a seccomp filter that forbids writing files and the network.
// The child hands back plain pixels or vertex/index arrays over a pipe; a crash, hang,
// bomb or library bug in it becomes one InputError naming the file.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>

#include "decoder_protocol.hpp"
#include "image.hpp"
#include "mesh.hpp"

namespace spheremap {

// The binary to run as the decoder (normally /proc/self/exe of spheremap itself); empty:
// decode in this process (library users and unit tests that link the app directly).
void useChildDecoder(const std::filesystem::path& executable);
bool childDecoderEnabled();
// The process-wide decoder server that starts the children (for tests).
class DecoderServer;
DecoderServer& decoderServer();

// The memory a model's decoder may use: 32 times its size (a .gltf's with the files beside
// it, its buffers), at least 256 MiB and at most half the machine's memory. A small file
// that claims or instances gigabytes is refused inside its budget, never left to the
// kernel's OOM killer.
std::uint64_t meshDecoderMemory(std::uint64_t fileBytes, std::uint64_t physicalBytes);

// Reads an image as decodeImageFile does (image.hpp), but from the texture cache when it
// holds the file (texture_cache.hpp), and otherwise decoded at arm's length and stored
// there, so a restart shows its first frame without loading the image module. Throws
// InputError naming the file on failure.
Image loadImage(const std::filesystem::path& path);

// Decode in a child when enabled. Throw InputError naming the file on any failure. Only a
// test build can make the child misbehave instead (decoder_faults.hpp).
Image decodeImageAtArmsLength(const std::filesystem::path& file);
// Float RGB (app/world/convert.hpp's panoramas), the same way: loadFloatImage in the child.
FloatImage decodeFloatImageAtArmsLength(const std::filesystem::path& file);
// A model file decoded in a child when enabled (in this process otherwise); no cache. Once
// `abandoned` is set (a reload chose another model) the child is stopped and this throws.
Mesh decodeMeshAtArmsLength(const std::filesystem::path& file, const std::atomic<bool>* abandoned = nullptr);
// A built-in name (sphere, torus, torus-knot) is made here; a file comes from the mesh
// cache (mesh_cache.hpp), or is decoded as above and stored there.
Mesh loadNamedMeshAtArmsLength(const std::string& nameOrPath, const std::atomic<bool>* abandoned = nullptr);

// The same with explicit executable and limits (for tests).
Image decodeImageInChild(const std::filesystem::path& executable, const std::filesystem::path& file,
                         const DecoderLimits& limits);
Mesh decodeMeshInChild(const std::filesystem::path& executable, const std::filesystem::path& file,
                       const DecoderLimits& limits, const std::atomic<bool>* abandoned = nullptr);

}  // namespace spheremap
