// The glTF extensions tinygltf does not decode itself (mesh_gltf_meshopt.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "mesh_formats.hpp"

namespace tinygltf {
class Model;
}

namespace spheremap::mesh_formats {

// Whether the JSON text names the extension anywhere (a cheap test before any work).
bool mentions(std::string_view json, std::string_view extension);

// The file's bytes with EXT_meshopt_compression's fallback buffers (a length, no data)
// given a placeholder data URI, so that tinygltf accepts them; `json` is the file's JSON text.
std::string withMeshoptPlaceholders(const std::string& bytes, std::string_view json, bool binary);

// Decodes every EXT_meshopt_compression buffer view into a buffer of its own.
void decodeMeshopt(tinygltf::Model& model, const std::filesystem::path& path);

}  // namespace spheremap::mesh_formats
