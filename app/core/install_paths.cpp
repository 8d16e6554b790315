#include "install_paths.hpp"

#include <algorithm>

namespace spheremap {

namespace fs = std::filesystem;

namespace {

fs::path executableFolder()
{
    std::error_code error;
    const auto self = fs::read_symlink("/proc/self/exe", error);
    return error ? fs::path{} : self.parent_path();
}

// True when the running binary lies inside the build tree it was built in.
[[maybe_unused]] bool runningInBuildTree(const fs::path& buildTree)
{
    std::error_code error;
    const fs::path exe = fs::weakly_canonical(executableFolder(), error);
    const fs::path tree = fs::weakly_canonical(buildTree, error);
    if (error || exe.empty() || tree.empty()) return false;
    return std::mismatch(tree.begin(), tree.end(), exe.begin(), exe.end()).first == tree.end();
}

// Relative to the binary's folder; the build system passes the installed layout.
fs::path besideExecutable(const char* relative)
{
    const fs::path folder = executableFolder();
    return folder.empty() ? fs::path{} : (folder / relative).lexically_normal();
}

}  // namespace

const char* imageModuleName() { return SPHEREMAP_MODULE_NAME; }

std::vector<fs::path> imageModuleCandidates()
{
    std::vector<fs::path> candidates;
    if (auto installed = besideExecutable(SPHEREMAP_MODULE_FROM_BINDIR); !installed.empty())
        candidates.push_back(installed / SPHEREMAP_MODULE_NAME);
#ifdef SPHEREMAP_DEV_BUILD_TREE
    if (runningInBuildTree(SPHEREMAP_DEV_BUILD_TREE)) candidates.push_back(fs::path(SPHEREMAP_DEV_MODULE_DIR) / SPHEREMAP_MODULE_NAME);
#endif
    return candidates;
}

std::string imageModuleRemedy()
{
    return "reinstall the " SPHEREMAP_MODULE_PACKAGE " package (apt install --reinstall " SPHEREMAP_MODULE_PACKAGE ")";
}

std::vector<fs::path> assetFolderCandidates()
{
    std::vector<fs::path> candidates;
    if (auto installed = besideExecutable(SPHEREMAP_ASSETS_FROM_BINDIR); !installed.empty()) candidates.push_back(installed);
#ifdef SPHEREMAP_DEV_BUILD_TREE
    if (runningInBuildTree(SPHEREMAP_DEV_BUILD_TREE)) candidates.push_back(SPHEREMAP_DEV_SOURCE_ASSETS);
#endif
    return candidates;
}

}  // namespace spheremap
