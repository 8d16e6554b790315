// Linked programs kept on disk as driver binaries (GL_OES_get_program_binary), beside the
// texture cache, so a restart skips compiling and linking: start-up time on a software
// rasteriser. Keyed by the renderer and version strings and the program's sources, so a
// new driver or shader never reads an old binary; one the driver refuses is deleted and
// the program is built from source.
#pragma once

#include <filesystem>
#include <string>

#include "gl_objects.hpp"

namespace spheremap {

// buildProgram(), through the cache in `folder` when the driver offers binaries (at least
// one format) and `folder` is not empty.
Program buildCachedProgram(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                           const char* fragmentName, const std::string& defines = {});

// The cache file for a program (for tests and for `bench --steps`' cold runs).
std::filesystem::path programCachePath(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                                       const char* fragmentName, const std::string& defines);

}  // namespace spheremap
