#include "environment_set.hpp"

#include "log.hpp"

namespace spheremap {

EnvironmentSet::EnvironmentSet(const GlApi& gl, Warn warn, Arrival arrival, StartMask startMask)
    : gl_(gl), warn_(std::move(warn)), arrival_(arrival), startMask_(std::move(startMask))
{
}

void EnvironmentSet::begin(std::vector<EnvironmentSource> sources, int start,
                           std::unique_ptr<BackgroundJob<StageStart::Images>> images)
{
    sources_ = std::move(sources);
    startEnvironment_ = start;
    startImages_ = std::move(images);  // taken by the first draw: nothing before it waits for the files
}

void EnvironmentSet::replace(std::vector<EnvironmentSource> sources)
{
    std::map<int, Loaded> kept;
    int shownNow = -1;
    for (std::size_t i = 0; i < sources.size(); ++i) {
        const std::string files = environmentIdentity(sources[i]);
        for (auto it = loaded_.begin(); it != loaded_.end(); ++it)
            if (it->second.files == files) {
                if (it->first == shown_) shownNow = int(i);
                kept.emplace(int(i), std::move(it->second));
                loaded_.erase(it);
                break;
            }
    }
    // Not kept: it stays on screen until the environment the reload shows is in.
    if (auto it = loaded_.find(shown_); it != loaded_.end()) outgoing_ = std::move(it->second.gpu);
    shown_ = shownNow;
    wanted_ = -1;
    sources_ = std::move(sources);
    loaded_ = std::move(kept);  // the rest are released here
    startImages_.reset();       // read for the old settings
    readAhead_.reset();
    startEnvironment_ = -1;
    preload_.reset();  // the same: its worker ends by itself
}

void EnvironmentSet::takeStartImages()
{
    if (!startImages_ || readAhead_) return;
    readAhead_ = startImages_->take();
    startMask_(*readAhead_);
}

const GpuEnvironment& EnvironmentSet::environment(int index)
{
    auto found = loaded_.find(index);
    if (found != loaded_.end()) return found->second.gpu;
    const EnvironmentSource& source = sources_.at(std::size_t(index));
    std::string files;
    EnvironmentImages images;
    takeStartImages();
    if (readAhead_ && index == startEnvironment_) {  // read by beginStage()'s worker
        for (const auto& line : readAhead_->environmentWarnings) warn_(line);
        files = std::move(readAhead_->files);
        images = std::move(readAhead_->environment);
        startEnvironment_ = -1;
    } else if (preload_ && index == preloadIndex_) {  // being read by preloadStep()'s worker
        Read read = preload_->take();
        preload_.reset();
        for (const auto& line : read.warnings) warn_(line);
        files = std::move(read.files);
        images = std::move(read.images);
    } else {
        files = environmentIdentity(source);  // before reading: a later change is seen
        images = loadEnvironment(source, warn_);
    }
    GpuEnvironment gpu{uploadTexture(gl_, images.sharp, TextureUse::SphereMap),
                       uploadTexture(gl_, images.blurred, TextureUse::SphereMap)};
    return loaded_.emplace(index, Loaded{std::move(gpu), files}).first->second.gpu;
}

bool EnvironmentSet::preloadStep(bool& arrived)
{
    if (preload_) {
        if (!preload_->done()) return true;
        const int index = preloadIndex_;
        environment(index);  // takes what the worker read, and uploads it
        if (index == wanted_) arrived = true;
    }
    const int i = nextToLoad();
    if (i < 0) return false;
    if (i == startEnvironment_ && (readAhead_ || startImages_)) {  // read at start-up: the upload is all
        environment(i);
        if (i == wanted_) arrived = true;
        return true;
    }
    const EnvironmentSource source = sources_.at(std::size_t(i));  // a copy: the job may outlive the set
    preload_ = std::make_unique<BackgroundJob<Read>>([source] {
        Read read;
        read.files = environmentIdentity(source);  // before reading: a later change is seen
        read.images = loadEnvironment(source, [&read](const std::string& line) { read.warnings.push_back(line); });
        return read;
    });
    preloadIndex_ = i;
    return true;
}

// The one a switch asked for first, then the rest in order.
int EnvironmentSet::nextToLoad() const
{
    if (wanted_ >= 0 && !loaded_.contains(wanted_)) return wanted_;
    for (int i = 0; i < count(); ++i)
        if (!loaded_.contains(i)) return i;
    return -1;
}

bool EnvironmentSet::preloadOne()
{
    for (int i = 0; i < count(); ++i)
        if (!loaded_.contains(i)) {
            environment(i);
            return true;
        }
    return false;
}

// A one-shot render and the first frame wait for `wanted`; the show draws the environment
// on screen until the one asked for is read.
const GpuEnvironment& EnvironmentSet::toDraw(int wanted)
{
    const bool ready = loaded_.contains(wanted) || wanted == startEnvironment_ ||
                       (preload_ && preloadIndex_ == wanted && preload_->done());
    const bool onScreen = loaded_.contains(shown_) || outgoing_;
    if (arrival_ == Arrival::Waited || ready || !onScreen) {
        const GpuEnvironment& gpu = environment(wanted);
        shown_ = wanted;
        onScreen_ = name(wanted);
        wanted_ = -1;
        outgoing_.reset();
        return gpu;
    }
    if (wanted_ != wanted)
        logInfo("environment " + name(wanted) + ": still being read; the picture on screen stays until it is in");
    wanted_ = wanted;
    return loaded_.contains(shown_) ? loaded_.at(shown_).gpu : *outgoing_;
}

}  // namespace spheremap
