// Inside the mesh loaders: the file formats read from memory (so the fuzz targets can call
// them), the limits every format is held to, and the shared finishing step.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "mesh.hpp"

namespace spheremap::mesh_formats {

// A kiosk board draws a few million triangles at most; a bigger file is refused before it
// is decoded wherever the format says its size up front.
constexpr std::size_t kMaxVertices = 4'000'000;
constexpr std::size_t kMaxTriangles = 4'000'000;
constexpr std::size_t kMaxFileBytes = std::size_t(1) << 30;  // any file a model reads
// glTF JSON nests about ten levels; the JSON library recurses once per level.
constexpr int kMaxJsonDepth = 128;

constexpr const char* kFix = "fix or re-export the mesh";

// Throws InputError "PATH: WHAT (REMEDY)".
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, const std::string& remedy);

// Refuses a mesh over the vertex or triangle budget, saying how to reduce it.
void checkBudget(const std::filesystem::path& path, std::size_t vertices, std::size_t triangles);

// `name`, relative to `folder`, as the file it really is, if that still lies inside `folder`
// once every link on the way is followed (a link beside a model must not reach out of its
// folder; `..` and absolute names are refused before this). Empty: it lies outside. The
// decoder child cannot use openat2's RESOLVE_BENEATH (its filter refuses openat2, whose
// flags a seccomp filter cannot read), so the links are resolved here and then checked.
std::optional<std::filesystem::path> resolveInside(const std::filesystem::path& folder, const std::filesystem::path& name);

// The whole of a regular file of at most `limit` bytes; the error names the reason
// (missing, permission, not a regular file, too big, read error).
std::string readFileCapped(const std::filesystem::path& path, std::size_t limit, const char* what);

// Library messages come as several lines; ours are one.
std::string oneLine(std::string text);

// Loaders leave a missing normal zero and a missing UV NaN. finish() refuses a mesh with no
// visible area and fills the gaps: smooth normals, spherical UVs.
Mesh finish(Mesh mesh, const std::filesystem::path& path);

// The formats, from the file's bytes, before finish(); `path` names the file in errors
// (and, for glTF, the folder its buffers are confined to).
Mesh readObj(std::string_view text, const std::filesystem::path& path);
Mesh readGltf(const std::string& bytes, const std::filesystem::path& path, bool binary);
// FBX, DAE, STL, PLY, 3DS and Draco-compressed glTF through assimp; other files the model
// names are read only from its folder.
Mesh readAssimp(std::string bytes, const std::filesystem::path& path);

// The file extensions assimp reads for us, lower case with the dot.
bool readByAssimp(const std::string& extension);

// Deepest [ / { nesting in JSON text, strings skipped; stops counting past `limit`.
int jsonDepth(std::string_view json, int limit);

}  // namespace spheremap::mesh_formats
