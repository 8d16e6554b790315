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

#include "image.hpp"
#include "mesh.hpp"

namespace spheremap {

struct DecoderLimits {
    // What the decoding may map beyond the child's libraries (counted once they are in).
    std::uint64_t addressSpaceBytes = std::uint64_t(5) << 29;  // 2.5 GiB: an 8k float panorama and its reduction
    int cpuSeconds = 20;  // for the decoding, counted once the child's libraries are loaded
    // A child that uses no CPU for wallSeconds is hung and stopped; one still working (starved
    // on a busy machine) is given up to wallWindows such windows in all.
    int wallSeconds = 30;
    int wallWindows = 6;
    std::uint64_t maxOutputBytes = std::uint64_t(256) << 20;
};

// What a test asks the child to do instead of decoding (hidden: for tests of the parent).
// Escape tries to create the file it was given and to open a socket, and reports how that went;
// Busy works for 2.5 s (as a starved decoder takes long) and then decodes; SlowStart uses
// 2.5 s of CPU before its CPU limit starts (as the image module's loading does on a slow or
// emulated machine) and 0.5 s after, then decodes; NoFork is refused by the decoder server
// as where it cannot start children (app/decoder_server.hpp), and decodes.
enum class Misbehaviour { None, Crash, Spin, Sleep, Flood, Escape, Busy, SlowStart, NoFork };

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

// Decode in a child when enabled. Throw InputError naming the file on any failure.
// $SPHEREMAP_DECODER_TEST (crash, spin, sleep, flood, escape, busy or slow-start; for tests only) makes the child
// misbehave instead of decoding, to show what the show does then.
Image decodeImageAtArmsLength(const std::filesystem::path& file);
// Float RGB (app/convert.hpp's panoramas), the same way: loadFloatImage in the child.
FloatImage decodeFloatImageAtArmsLength(const std::filesystem::path& file);
// A model file decoded in a child when enabled (in this process otherwise); no cache. Once
// `abandoned` is set (a reload chose another model) the child is stopped and this throws.
Mesh decodeMeshAtArmsLength(const std::filesystem::path& file, const std::atomic<bool>* abandoned = nullptr);
// A built-in name (sphere, torus, torus-knot) is made here; a file comes from the mesh
// cache (mesh_cache.hpp), or is decoded as above and stored there.
Mesh loadNamedMeshAtArmsLength(const std::string& nameOrPath, const std::atomic<bool>* abandoned = nullptr);

// The same with explicit executable, limits and misbehaviour (for tests).
Image decodeImageInChild(const std::filesystem::path& executable, const std::filesystem::path& file,
                         const DecoderLimits& limits, Misbehaviour misbehaviour = Misbehaviour::None);
Mesh decodeMeshInChild(const std::filesystem::path& executable, const std::filesystem::path& file,
                       const DecoderLimits& limits, Misbehaviour misbehaviour = Misbehaviour::None,
                       const std::atomic<bool>* abandoned = nullptr);

// The child's side, `spheremap decode-child KIND FILE MISBEHAVIOUR AS_BYTES CPU_SECONDS
// OUTPUT_BYTES` (KIND: image or mesh): applies the limits, decodes, writes the reply to
// stdout; returns the exit status.
// `deathSignal`: ask to be killed when the parent thread ends (PR_SET_PDEATHSIG); false
// where the caller has asked already (the decoder server's children, once adopted).
int runDecoderChild(int argc, char** argv, bool deathSignal = true);

}  // namespace spheremap
