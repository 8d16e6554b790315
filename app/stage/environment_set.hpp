// The environments the show cycles, on the GPU: each read and uploaded on first use (so
// the first frame waits for one map only), the rest read on a worker while the show runs,
// and what a frame draws while the one asked for is still being read.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "background_job.hpp"
#include "gl_api.hpp"
#include "loading.hpp"
#include "renderer.hpp"

namespace spheremap {

// Whether the show may go on with what stands in for a file still being read, or waits
// for it (a one-shot render must show what it was asked for). MayFollow (the kiosk):
// the first frame shows the built-in mesh while a model's decoder runs; a switch to an
// environment not yet read, or a reload's new environment or mask, keeps what is on
// screen. Each arrives through a worker's fd that wakes the loop, so no frame waits.
enum class Arrival { Waited, MayFollow };

class EnvironmentSet {
public:
    // `startMask` takes the mask that beginStage()'s worker read with the start environment.
    using StartMask = std::function<void(StageStart::Images& images)>;
    EnvironmentSet(const GlApi& gl, Warn warn, Arrival arrival, StartMask startMask);

    // The environments of the settings at start: `images` (being read) holds the maps of `start`.
    void begin(std::vector<EnvironmentSource> sources, int start, std::unique_ptr<BackgroundJob<StageStart::Images>> images);
    // New settings (a reload): each environment whose files are the same keeps its
    // textures; the one on screen, if not kept, is drawn until the one shown next is in.
    void replace(std::vector<EnvironmentSource> sources);

    // What a frame shows for environment `wanted`: it, read now if it must be; with
    // Arrival::MayFollow the one on screen while `wanted` is still being read.
    const GpuEnvironment& toDraw(int wanted);
    // One step of reading the rest: uploads one a worker has read and begins the next.
    // False once all are in. `arrived`: set when what a frame stood in for is in.
    bool preloadStep(bool& arrived);
    bool preloadOne();  // reads and uploads one not yet loaded, here; false when all are
    int preloadFd() const { return preload_ ? preload_->fd() : -1; }

    int count() const { return int(sources_.size()); }
    const std::string& name(int index) const { return sources_.at(std::size_t(index)).name; }
    // The environment the last frame drew, by its name then; empty before the first frame.
    const std::string& onScreen() const { return onScreen_; }

private:
    const GpuEnvironment& environment(int index);
    int nextToLoad() const;
    void takeStartImages();

    const GlApi& gl_;
    Warn warn_;
    Arrival arrival_;
    StartMask startMask_;
    std::vector<EnvironmentSource> sources_;
    struct Loaded {
        GpuEnvironment gpu;
        std::string files;  // environmentIdentity() of its maps when they were read
    };
    std::map<int, Loaded> loaded_;
    std::unique_ptr<BackgroundJob<StageStart::Images>> startImages_;  // still being read
    std::optional<StageStart::Images> readAhead_;  // read, its environment not yet on the GPU
    int startEnvironment_ = -1;                    // the one read ahead; -1 once uploaded
    struct Read {  // an environment's maps, read off this thread
        EnvironmentImages images;
        std::string files;
        std::vector<std::string> warnings;
    };
    std::unique_ptr<BackgroundJob<Read>> preload_;  // preloadStep()'s worker, reading preloadIndex_
    int preloadIndex_ = -1;
    int shown_ = -1;                          // the environment the last frame drew
    std::string onScreen_;                    // its name when it was drawn
    int wanted_ = -1;                         // one asked for and not yet read: fetched first
    std::optional<GpuEnvironment> outgoing_;  // on screen when a reload let it go, until its successor is in
};

}  // namespace spheremap
