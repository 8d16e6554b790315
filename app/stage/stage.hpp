// What the show is made of: the mesh, the environments and the roughness mask, loaded
// from the settings with a built-in fallback for each (loading.hpp), so a bad file never
// means black.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "background_job.hpp"
#include "cache_sweep.hpp"
#include "display.hpp"
#include "environment_set.hpp"
#include "gl_api.hpp"
#include "image.hpp"
#include "loading.hpp"
#include "renderer.hpp"
#include "scaled_target.hpp"
#include "settings.hpp"
#include "show.hpp"

namespace spheremap {

// The scene on the GPU: the model, the environments (environment_set.hpp) and the mask,
// drawn at the render scale (scaled_target.hpp). What arrives from files is put in as it
// arrives, and the decoded-content cache is swept once it is all in.
class Stage {
public:
    Stage(const GlApi& gl, const Settings& settings, const Warn& warn, StageStart start = {},
          Arrival arrival = Arrival::Waited);

    // The display drawn on: with a render scale it does not apply itself, the scene is
    // drawn into a framebuffer of the scaled size and upscaled. Without one (tests), no scaling.
    void showOn(const Display& display) { target_.showOn(display); }
    void draw(const ShowState& state, glm::ivec2 viewport);
    bool preloadOne() { return environments_.preloadOne(); }  // one environment not yet loaded; false when all are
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
    int preloadFd() const;
    // True once after preloadStep() put in what a frame stood in for: draw again.
    bool takeArrival() { return std::exchange(arrived_, false); }
    // A model still being decoded (Arrival::MayFollow): its job's fd, readable when it
    // ends; -1 when none is pending. takePendingMesh() then puts the model in place of
    // the built-in mesh (or says the decoder's warning, and the built-in one stays);
    // true if the picture changed. waitForMesh() blocks until it is in.
    int pendingMeshFd() const { return model_.pending ? model_.pending->fd() : -1; }
    bool takePendingMesh();
    void waitForMesh() { takePendingMesh(); }
    // New settings in place (a reload): the environments, mesh and mask again, keeping on
    // the GPU each environment whose files are the same (path, inode, size, mtime) and the
    // mesh if its file is unchanged. Same GL context, so nothing on screen goes black. A new
    // model file is decoded on a worker and arrives as at start-up (pendingMeshFd()); the
    // object shown before stays until then.
    void reload(const Settings& settings);
    // The cache's size and limit as the last sweep left them (for `ctl status`).
    using CacheSize = CacheSweeper::Size;
    std::optional<CacheSize> cacheSize() const { return sweeper_.size(); }
    int environmentCount() const { return environments_.count(); }
    const std::string& environmentName(int index) const { return environments_.name(index); }
    // The environment the last frame drew, by its name then (a reload may have renamed it
    // since); empty before the first frame. It differs from the one asked for while that
    // one is still being read (Arrival::MayFollow).
    const std::string& environmentOnScreen() const { return environments_.onScreen(); }
    Renderer& renderer() { return renderer_; }

private:
    void drawScene(const ShowState& state, glm::ivec2 size);

    Renderer renderer_;
    ScaledTarget target_;
    Settings settings_;
    Warn warn_;
    Arrival arrival_;
    EnvironmentSet environments_;
    // The model: what is on the GPU (kept by a reload if its file is unchanged), one being decoded.
    enum class MeshOnScreen { Nothing, StandIn, Shown };  // StandIn: the built-in one while decoding
    struct Model {
        MeshOnScreen onScreen = MeshOnScreen::Nothing;
        std::string files;  // the file and its identity, as a reload compares them
        std::unique_ptr<BackgroundJob<StageStart::MeshLoad>> pending;
    } model_;
    // The mask: what is on the GPU, and a reload's new one being read.
    struct MaskRead {
        Image mask;
        std::vector<std::string> warnings;
    };
    struct Mask {
        std::string files;
        std::unique_ptr<BackgroundJob<MaskRead>> pending;
    } mask_;
    CacheSweeper sweeper_;
    bool arrived_ = false;
};

}  // namespace spheremap
