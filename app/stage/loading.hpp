// What the stage reads from files, off the GL thread: each loader reports a bad file in
// one line and returns a built-in stand-in, so a bad file never means black.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "background_job.hpp"
#include "image.hpp"
#include "mesh.hpp"
#include "settings.hpp"

namespace spheremap {

// The default maps' folder: settings.assets, else $SPHEREMAP_ASSETS, else the installed
// share/spheremap/assets beside the binary, else (a developer build run from its build
// tree) the source tree's assets/. Empty if none.
std::filesystem::path findAssets(const std::filesystem::path& configured);

// The environments to cycle: the configured ones, or the four defaults in `assets`.
std::vector<EnvironmentSource> environmentSources(const Settings& settings, const std::filesystem::path& assets);

struct EnvironmentImages {
    Image sharp;
    Image blurred;
};

// Each loader reports a bad file in one line through `warn` and returns the fallback.
EnvironmentImages loadEnvironment(const EnvironmentSource& source, const Warn& warn);
Image loadMask(const std::filesystem::path& path, const Warn& warn);

// The built-in environment: a small baked sky-over-ground, never black.
EnvironmentImages fallbackEnvironment();

// What the first frame needs from files, begun on worker threads before the display and
// EGL come up: the start environment's maps and the mask on one, the mesh (a file is
// decoded in a child, app/decode/decoder.hpp) on another. Each loader's warnings are kept for
// the owner's thread to say. Empty (no jobs): the stage loads everything itself.
struct StageStart {
    struct Images {
        EnvironmentImages environment;
        std::string files;  // fileIdentity() of its maps before they were read
        std::vector<std::string> environmentWarnings;
        Image mask;
        std::string maskFiles;  // the mask's fileIdentity() before it was read
        std::vector<std::string> maskWarnings;
    };
    struct MeshLoad {
        Mesh mesh;            // the built-in torus knot when the file was refused
        std::string failure;  // why it was refused, "" if it loaded: the stage says it, knowing what stays
    };
    std::filesystem::path assets;
    std::vector<EnvironmentSource> sources;
    int environment = 0;  // the one whose maps are read
    std::unique_ptr<BackgroundJob<Images>> images;
    std::unique_ptr<BackgroundJob<MeshLoad>> mesh;
};
StageStart beginStage(const Settings& settings, int startEnvironment);
// The mesh job alone: the model decoded on a thread of its own.
std::unique_ptr<BackgroundJob<StageStart::MeshLoad>> beginMeshLoad(const std::string& nameOrPath);
// The environments a stage of these settings will cycle (for picking the start one).
std::vector<EnvironmentSource> stageSources(const Settings& settings);

// What a file was when it was read (path, inode, size, mtime): a reload keeps what is on
// the GPU when it is the same. An environment's is its maps' (or its panorama's and the
// conversion's settings).
std::string fileIdentity(const std::filesystem::path& path);
std::string environmentIdentity(const EnvironmentSource& source);

}  // namespace spheremap
