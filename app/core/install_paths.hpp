// Where the binary finds its image module and its default assets: relative to its own
// location, as installed (bin/ -> lib/<multiarch>/spheremap/, share/spheremap/assets/), so
// an installed binary carries no absolute path. A developer build (the CMake option
// SPHEREMAP_DEV_PATHS) also looks in its build and source trees, but only while the
// running binary lies inside that build tree: a copied or installed binary never loads
// code from a leftover tree.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace spheremap {

// The image module's file name (libspheremap_oiio.so) and where to look for it, in order.
const char* imageModuleName();
std::vector<std::filesystem::path> imageModuleCandidates();

// What to tell the user when the module cannot be loaded: "reinstall the ... package".
std::string imageModuleRemedy();

// Folders that may hold the default assets, in order.
std::vector<std::filesystem::path> assetFolderCandidates();

}  // namespace spheremap
