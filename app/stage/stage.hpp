// What the show is made of: the mesh, the environments and the roughness mask, loaded
// from the settings with a built-in fallback for each, so a bad file never means black.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "background_job.hpp"
#include "cache_sweep.hpp"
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

// Whether the show may go on with what stands in for a file still being read, or waits
// for it (a one-shot render must show what it was asked for). MayFollow (the kiosk):
// the first frame shows the built-in mesh while a model's decoder runs; a switch to an
// environment not yet read, or a reload's new environment or mask, keeps what is on
// screen. Each arrives through a worker's fd that wakes the loop, so no frame waits.
enum class Arrival { Waited, MayFollow };

// The scene on the GPU. Environments are read and uploaded on first use, so the first
// frame waits for one map only; preloadOne() fetches the rest while the show runs.
class Stage {
public:
    Stage(const GlApi& gl, const Settings& settings, const Warn& warn, StageStart start = {},
          Arrival arrival = Arrival::Waited);

    // The display drawn on: with a render scale it does not apply itself, the scene is
    // drawn into a framebuffer of the scaled size and a GL pass upscales it to the
    // viewport. Without a display (tests), no scaling.
    void showOn(const Display& display) { display_ = &display; }
    void draw(const ShowState& state, glm::ivec2 viewport);
    bool preloadOne();  // loads one environment not yet loaded; false when all are
    // The loop's way of fetching the rest: the files are read and decoded on a worker (a
    // decoder child or a panorama's conversion can take seconds, and the show must not
    // stop for them), one environment at a time; only the upload is on this thread.
    // preloadStep() uploads a finished one and begins the next. Its last step, once all
    // are in and no model is still being decoded, sweeps the cache (cache_sweep.hpp) on a
    // worker; false when that is done. preloadFd() is readable once the work begun has
    // ended (-1: none begun).
    // A switch to an environment not yet read is fetched first; with Arrival::MayFollow
    // the one on screen is drawn until it is in.
    bool preloadStep();
    int preloadFd() const
    {
        return pendingMask_ ? pendingMask_->fd() : preload_ ? preload_->fd() : sweep_ ? sweep_->fd() : -1;
    }
    // True once after preloadStep() put in what a frame stood in for: draw again.
    bool takeArrival() { return std::exchange(arrived_, false); }
    // A model still being decoded (Arrival::MayFollow): its job's fd, readable when it
    // ends; -1 when none is pending. takePendingMesh() then puts the model in place of
    // the built-in mesh (or says the decoder's warning, and the built-in one stays);
    // true if the picture changed. waitForMesh() blocks until it is in.
    int pendingMeshFd() const { return pendingMesh_ ? pendingMesh_->fd() : -1; }
    bool takePendingMesh();
    void waitForMesh() { takePendingMesh(); }
    // New settings in place (a reload): the environments, mesh and mask again, keeping on
    // the GPU each environment whose files are the same (path, inode, size, mtime) and the
    // mesh if its file is unchanged. Same GL context, so nothing on screen goes black. A new
    // model file is decoded on a worker and arrives as at start-up (pendingMeshFd()); the
    // object shown before stays until then.
    void reload(const Settings& settings);
    // The cache's size and limit as the last sweep left them (for `ctl status`); empty
    // before the first sweep ends, or with no cache.
    struct CacheSize {
        std::uintmax_t bytes = 0, limitBytes = 0;  // limit 0: none
    };
    std::optional<CacheSize> cacheSize() const { return cacheSize_; }
    int environmentCount() const { return int(sources_.size()); }
    const std::string& environmentName(int index) const { return sources_.at(std::size_t(index)).name; }
    // The environment the last frame drew, by its name then (a reload may have renamed it
    // since); empty before the first frame. It differs from the one asked for while that
    // one is still being read (Arrival::MayFollow).
    const std::string& environmentOnScreen() const { return onScreen_; }
    Renderer& renderer() { return renderer_; }

private:
    const GpuEnvironment& environment(int index);
    const GpuEnvironment& environmentToDraw(int wanted);
    int nextToLoad() const;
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
    std::string meshFiles_, maskFiles_;  // what is on the GPU: kept by a reload if unchanged
    std::unique_ptr<BackgroundJob<StageStart::MeshLoad>> pendingMesh_;
    void takeStartImages();
    std::unique_ptr<BackgroundJob<StageStart::Images>> startImages_;  // still being read
    std::optional<StageStart::Images> readAhead_;  // read, its environment not yet on the GPU
    struct Read {  // an environment's maps, read off this thread
        EnvironmentImages images;
        std::string files;
        std::vector<std::string> warnings;
    };
    std::unique_ptr<BackgroundJob<Read>> preload_;  // preloadStep()'s worker, reading preloadIndex_
    int preloadIndex_ = -1;
    bool sweepStep();
    std::unique_ptr<BackgroundJob<CacheSweep>> sweep_;
    bool swept_ = false;  // since the start or the last reload
    std::optional<CacheSize> cacheSize_;  // after the last sweep
    std::filesystem::file_time_type loadsBegan_;  // entries used since then are the show's: the sweep keeps them
    int startEnvironment_ = -1;  // the one read ahead; -1 once uploaded
    Arrival arrival_;
    int shown_ = -1;                         // the environment the last frame drew
    std::string onScreen_;                   // its name when it was drawn
    int wanted_ = -1;                        // one asked for and not yet read: fetched first
    std::optional<GpuEnvironment> outgoing_;  // on screen when a reload let it go, until its successor is in
    struct MaskRead {
        Image mask;
        std::vector<std::string> warnings;
    };
    std::unique_ptr<BackgroundJob<MaskRead>> pendingMask_;  // a reload's new mask, being read
    bool arrived_ = false;
    bool showingBuiltIn_ = false;  // in place of a model still being decoded
    bool meshShown_ = false;       // a mesh (the settings' or the stand-in for a refused one) is on screen
};

}  // namespace spheremap
