// What the show is made of: the mesh, the environments and the roughness mask, loaded
// from the settings with a built-in fallback for each, so a bad file never means black.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "display.hpp"
#include "gl_api.hpp"
#include "gl_objects.hpp"
#include "image.hpp"
#include "mesh.hpp"
#include "render_scale.hpp"
#include "renderer.hpp"
#include "settings.hpp"
#include "show.hpp"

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
Mesh loadSceneMesh(const std::string& nameOrPath, const Warn& warn);

// The built-in environment: a small baked sky-over-ground, never black.
EnvironmentImages fallbackEnvironment();

// The scene on the GPU. Environments are read and uploaded on first use, so the first
// frame waits for one map only; preloadOne() fetches the rest while the show runs.
class Stage {
public:
    Stage(const GlApi& gl, const Settings& settings, const Warn& warn);

    // The display drawn on: with a render scale it does not apply itself, the scene is
    // drawn into a framebuffer of the scaled size and a GL pass upscales it to the
    // viewport. Without a display (tests), no scaling.
    void showOn(const Display& display) { display_ = &display; }
    void draw(const ShowState& state, glm::ivec2 viewport);
    bool preloadOne();  // loads one environment not yet loaded; false when all are
    // New settings in place (a reload): the environments, mesh and mask again, keeping on
    // the GPU each environment whose files are the same (path, inode, size, mtime) and the
    // mesh if its file is unchanged. Same GL context, so nothing on screen goes black.
    void reload(const Settings& settings);
    int environmentCount() const { return int(sources_.size()); }
    const std::string& environmentName(int index) const { return sources_.at(std::size_t(index)).name; }
    Renderer& renderer() { return renderer_; }

private:
    const GpuEnvironment& environment(int index);
    glm::ivec2 renderSize(glm::ivec2 viewport);
    void drawScene(const ShowState& state, glm::ivec2 size);

    Renderer renderer_;
    const Display* display_ = nullptr;
    std::optional<Framebuffer> scaled_;  // the scene at the render scale, before the upscale
    AutoScale autoScale_;
    double lastFrameSeconds_ = -1;
    Settings settings_;
    Warn warn_;
    struct Loaded {
        GpuEnvironment gpu;
        std::string files;  // fileIdentity() of its maps when they were read
    };
    std::vector<EnvironmentSource> sources_;
    std::map<int, Loaded> loaded_;
    std::string meshFiles_;
};

}  // namespace spheremap
