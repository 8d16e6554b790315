#include "stage.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>

#include <sys/stat.h>
#include <unistd.h>

#include "bake.hpp"
#include "decoder.hpp"
#include "install_paths.hpp"
#include "log.hpp"
#include "texture_cache.hpp"
#include "world_files.hpp"

namespace spheremap {

namespace {

bool hasDefaultMaps(const std::filesystem::path& folder)
{
    std::error_code error;
    return !folder.empty() && std::filesystem::exists(folder / "lights.png", error);
}

// A rough layer made on the spot from the sharp one with the lobe the baked and converted
// maps use (10 degrees, the default assets' usual width), kept at 64^2 so it stays quick
// on a weak CPU (a rough layer carries little detail anyway).
Image blurredFrom(const Image& sharp) { return roughFromSphereMap(sharp, 10.0f, 64); }

// When the loads that the sweep must not undo begin. A little early: a file's timestamp
// is the kernel's coarse clock, which can lag the clock read here by a tick.
std::filesystem::file_time_type loadsBeginNow()
{
    return std::filesystem::file_time_type::clock::now() - std::chrono::seconds(2);
}

// One line per bad file; a missing image module is said once, as every image falls back.
void reportFallback(const Warn& warn, const InputError& error, const std::string& instead)
{
    if (const auto* missing = dynamic_cast<const ImageModuleMissing*>(&error)) {
        if (missing->firstReport) warn(std::string(error.what()) + "; showing the built-in maps");
        return;
    }
    warn(std::string(error.what()) + "; " + instead);
}

// What a panorama is converted with: a change means converting again.
std::string panoramaOptions(const EnvironmentSource& source)
{
    return (source.exposure ? std::to_string(*source.exposure) : std::string("auto")) + "," +
           std::to_string(source.yaw) + "," + std::to_string(source.pitch) + "," + std::to_string(source.roughness);
}

// Path, device, inode, size and mtime: a file replaced or rewritten reads differently.
std::string fileIdentity(const std::filesystem::path& path)
{
    struct stat status {};
    if (path.empty() || stat(path.c_str(), &status) != 0) return path.string() + ":-;";
    return path.string() + ":" + std::to_string(status.st_dev) + "," + std::to_string(status.st_ino) + "," +
           std::to_string(status.st_size) + "," + std::to_string(status.st_mtim.tv_sec) + "." +
           std::to_string(status.st_mtim.tv_nsec) + ";";
}

std::string environmentIdentity(const EnvironmentSource& source)
{
    return source.name + "|" + fileIdentity(source.sharp) + fileIdentity(source.blurred) +
           fileIdentity(source.panorama) + panoramaOptions(source);
}

// A panorama: converted (app/world/convert.hpp) on first load, from the texture cache after that.
EnvironmentImages loadPanoramaEnvironment(const EnvironmentSource& source, const Warn& warn)
{
    ConvertOptions options;
    options.exposureEV = source.exposure;
    options.confinedDecode = true;
    options.yawDegrees = source.yaw, options.pitchDegrees = source.pitch, options.roughnessDegrees = source.roughness;
    try {
        PanoramaLayers layers = loadPanorama(source.panorama, options);
        if (layers.replacedPixels > 0)
            warn(source.panorama.string() + ": " + std::to_string(layers.replacedPixels) +
                 " pixels were NaN, infinite or negative; set to 0");
        return {std::move(layers.sharp), std::move(layers.rough)};
    } catch (const InputError& e) {
        reportFallback(warn, e, "showing the built-in environment for '" + source.name + "'");
        return fallbackEnvironment();
    }
}

}  // namespace

std::filesystem::path findAssets(const std::filesystem::path& configured)
{
    if (!configured.empty()) return configured;
    if (const char* env = std::getenv("SPHEREMAP_ASSETS"); env && *env) return env;
    for (const auto& candidate : assetFolderCandidates())
        if (hasDefaultMaps(candidate)) return candidate.lexically_normal();
    return {};
}

std::vector<EnvironmentSource> environmentSources(const Settings& settings, const std::filesystem::path& assets)
{
    if (!settings.environments.empty()) return settings.environments;
    std::vector<EnvironmentSource> sources;
    for (const char* name : {"lights", "matte", "silver", "mountain"})
        sources.push_back({name, assets / (std::string(name) + ".png"),
                           assets / (std::string(name) + "-blurred.png")});
    return sources;
}

EnvironmentImages fallbackEnvironment()
{
    Image map = bakeSphereMap(fallbackWorld(), 128, 1);
    return {map, map};  // a smooth gradient: its blur looks the same
}

EnvironmentImages loadEnvironment(const EnvironmentSource& source, const Warn& warn)
{
    if (!source.panorama.empty()) return loadPanoramaEnvironment(source, warn);
    EnvironmentImages images;
    try {
        images.sharp = loadImage(source.sharp);
    } catch (const InputError& e) {
        reportFallback(warn, e, "showing the built-in environment for '" + source.name + "'");
        return fallbackEnvironment();
    }
    if (source.blurred.empty()) {
        images.blurred = blurredFrom(images.sharp);
        return images;
    }
    try {
        images.blurred = loadImage(source.blurred);
    } catch (const InputError& e) {
        reportFallback(warn, e, "blurring the sharp map of '" + source.name + "' instead");
        images.blurred = blurredFrom(images.sharp);
    }
    return images;
}

Image loadMask(const std::filesystem::path& path, const Warn& warn)
{
    try {
        return loadImage(path);
    } catch (const InputError& e) {
        reportFallback(warn, e, "using the built-in roughness mask");
        return bakeMask(64);
    }
}

std::vector<EnvironmentSource> stageSources(const Settings& settings)
{
    return environmentSources(settings, findAssets(settings.assets));
}

StageStart beginStage(const Settings& settings, int startEnvironment)
{
    StageStart start;
    start.assets = findAssets(settings.assets);
    start.sources = environmentSources(settings, start.assets);
    start.environment = std::clamp(startEnvironment, 0, int(start.sources.size()) - 1);
    // Copies only: a job may outlive its stage (see background_job.hpp).
    const EnvironmentSource source = start.sources.at(std::size_t(start.environment));
    const std::filesystem::path mask = settings.mask.empty() ? start.assets / "mask.png" : settings.mask;
    start.images = std::make_unique<BackgroundJob<StageStart::Images>>([source, mask] {
        StageStart::Images images;
        const auto keep = [](std::vector<std::string>& lines) { return [&lines](const std::string& line) { lines.push_back(line); }; };
        images.files = environmentIdentity(source);
        images.environment = loadEnvironment(source, keep(images.environmentWarnings));
        images.maskFiles = mask.string() + "|" + fileIdentity(mask);
        images.mask = loadMask(mask, keep(images.maskWarnings));
        return images;
    });
    start.mesh = beginMeshLoad(settings.mesh);
    return start;
}

std::unique_ptr<BackgroundJob<StageStart::MeshLoad>> beginMeshLoad(const std::string& nameOrPath)
{
    // Abandoned when a reload replaces this job: its decoder is stopped, not left to finish.
    using Work = std::function<StageStart::MeshLoad(const std::atomic<bool>&)>;
    return std::make_unique<BackgroundJob<StageStart::MeshLoad>>(Work([nameOrPath](const std::atomic<bool>& abandoned) {
        try {
            return StageStart::MeshLoad{loadNamedMeshAtArmsLength(nameOrPath, &abandoned), {}};
        } catch (const InputError& e) {
            return StageStart::MeshLoad{makeNamedMesh("torus-knot"), e.what()};
        }
    }));
}

Stage::Stage(const GlApi& gl, const Settings& settings, const Warn& warn, StageStart start, Arrival arrival)
    : renderer_(gl), settings_(settings), warn_(warn), loadsBegan_(loadsBeginNow()), arrival_(arrival)
{
    if (!start.images || !start.mesh) start = beginStage(settings, 0);
    if (start.assets.empty() && settings.environments.empty())
        warn("no default assets found (set SPHEREMAP_ASSETS or scene.assets); showing built-in ones");
    sources_ = std::move(start.sources);
    meshFiles_ = settings.mesh + "|" + fileIdentity(settings.mesh);
    pendingMesh_ = std::move(start.mesh);
    // mesh.hpp's procedural names are made in no time: only a file is worth not waiting for.
    if (arrival == Arrival::MayFollow && !isProceduralMesh(settings.mesh) && !pendingMesh_->done()) {
        logInfo("mesh " + settings.mesh + ": still being decoded; showing the built-in torus knot until it arrives");
        renderer_.setMesh(makeNamedMesh("torus-knot"));
        showingBuiltIn_ = true;
    } else {
        takePendingMesh();
    }
    startEnvironment_ = start.environment;
    startImages_ = std::move(start.images);  // taken by the first draw: nothing before it waits for the files
}

void Stage::takeStartImages()
{
    if (!startImages_ || readAhead_) return;
    readAhead_ = startImages_->take();
    for (const auto& line : readAhead_->maskWarnings) warn_(line);
    renderer_.setMask(readAhead_->mask);
    maskFiles_ = readAhead_->maskFiles;
}

bool Stage::takePendingMesh()
{
    if (!pendingMesh_) return false;
    StageStart::MeshLoad load;
    try {
        load = pendingMesh_->take();
    } catch (const std::exception& e) {  // the decoder could not even be started
        load = {makeNamedMesh("torus-knot"), settings_.mesh + ": " + e.what()};
    }
    pendingMesh_.reset();
    if (!load.failure.empty()) {
        // Nothing is lost: after a reload the object on screen stays; at start-up the
        // built-in one stands in (on screen already if it was shown while decoding).
        const bool keep = meshShown_ || showingBuiltIn_;
        warn_(load.failure + (meshShown_ ? "; keeping the object on screen" : "; showing the built-in torus knot"));
        meshShown_ = true;
        if (keep) return false;
    }
    renderer_.setMesh(load.mesh);
    showingBuiltIn_ = false;
    meshShown_ = true;
    return true;
}

void Stage::reload(const Settings& settings)
{
    const auto assets = findAssets(settings.assets);
    if (assets.empty() && settings.environments.empty())
        warn_("no default assets found (set SPHEREMAP_ASSETS or scene.assets); showing built-in ones");
    std::vector<EnvironmentSource> sources = environmentSources(settings, assets);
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
    settings_ = settings;
    const std::string meshFiles = settings.mesh + "|" + fileIdentity(settings.mesh);
    if (meshFiles != meshFiles_) {
        // Decoded on a worker, as at start-up: the object on screen stays until the new one
        // is in (the loop's takePendingMesh()), so a large model does not stop the show.
        // One still pending from before is no longer wanted: its decoder ends by itself.
        pendingMesh_ = beginMeshLoad(settings.mesh);
        if (isProceduralMesh(settings.mesh)) takePendingMesh();  // made in no time
    }
    meshFiles_ = meshFiles;
    const std::filesystem::path mask = settings.mask.empty() ? assets / "mask.png" : settings.mask;
    if (const std::string maskFiles = mask.string() + "|" + fileIdentity(mask); maskFiles != maskFiles_) {
        if (arrival_ == Arrival::MayFollow) {  // read on a worker; the old mask is used until then
            pendingMask_ = std::make_unique<BackgroundJob<MaskRead>>([mask] {
                MaskRead read;
                read.mask = loadMask(mask, [&read](const std::string& line) { read.warnings.push_back(line); });
                return read;
            });
        } else {
            pendingMask_.reset();
            renderer_.setMask(loadMask(mask, warn_));
        }
        maskFiles_ = maskFiles;
    }
    sources_ = std::move(sources);
    loaded_ = std::move(kept);  // the rest are released here
    startImages_.reset();  // read for the old settings (the mask was seen to above)
    readAhead_.reset();
    startEnvironment_ = -1;
    preload_.reset();  // the same: its worker ends by itself
    sweep_.reset();    // one still running ends by itself; the new content's sweep follows its loads
    swept_ = false;
    loadsBegan_ = loadsBeginNow();
}

const GpuEnvironment& Stage::environment(int index)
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
    const GlApi& gl = renderer_.gl();
    GpuEnvironment gpu{uploadTexture(gl, images.sharp, TextureUse::SphereMap),
                       uploadTexture(gl, images.blurred, TextureUse::SphereMap)};
    return loaded_.emplace(index, Loaded{std::move(gpu), files}).first->second.gpu;
}

bool Stage::preloadStep()
{
    if (pendingMask_) {
        if (!pendingMask_->done()) return true;
        MaskRead read = pendingMask_->take();
        pendingMask_.reset();
        for (const auto& line : read.warnings) warn_(line);
        renderer_.setMask(read.mask);
        arrived_ = true;
    }
    if (preload_) {
        if (!preload_->done()) return true;
        const int index = preloadIndex_;
        environment(index);  // takes what the worker read, and uploads it
        if (index == wanted_) arrived_ = true;
    }
    const int i = nextToLoad();
    if (i < 0) return sweepStep();
    if (i == startEnvironment_ && (readAhead_ || startImages_)) {  // read at start-up: the upload is all
        environment(i);
        if (i == wanted_) arrived_ = true;
        return true;
    }
    const EnvironmentSource source = sources_.at(std::size_t(i));  // a copy: the job may outlive the stage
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
int Stage::nextToLoad() const
{
    if (wanted_ >= 0 && !loaded_.contains(wanted_)) return wanted_;
    for (int i = 0; i < environmentCount(); ++i)
        if (!loaded_.contains(i)) return i;
    return -1;
}

bool Stage::sweepStep()
{
    if (swept_) return false;
    if (pendingMesh_) return true;  // its entry is read or written first (its fd wakes the loop)
    const std::filesystem::path folder = textureCacheFolder();
    const std::uintmax_t limit = std::uintmax_t(settings_.cacheLimitMb) << 20;
    if (!sweep_) {
        if (folder.empty()) {  // no cache ("off"): nothing to keep small
            swept_ = true;
            return false;
        }
        sweep_ = std::make_unique<BackgroundJob<CacheSweep>>(
            [folder, limit, since = loadsBegan_] { return sweepCache(folder, limit, since); });
        return true;
    }
    if (!sweep_->done()) return true;
    const CacheSweep sweep = sweep_->take();
    sweep_.reset();
    if (const std::string line = describeSweep(sweep, folder, limit); !line.empty()) logInfo(line);  // on this thread
    cacheSize_ = CacheSize{sweep.keptBytes, limit};
    swept_ = true;
    return false;
}

bool Stage::preloadOne()
{
    for (int i = 0; i < environmentCount(); ++i)
        if (!loaded_.contains(i)) {
            environment(i);
            return true;
        }
    return false;
}

glm::ivec2 Stage::renderSize(glm::ivec2 viewport)
{
    const RenderScale& scale = settings_.kms.renderScale;
    if (!display_ || display_->renderScaleApplied()) return viewport;
    if (!scale.automatic) return renderSizeFor(viewport, scale, scale.factor);
    // Auto: the interval since the last frame began, against the refresh.
    using namespace std::chrono;
    const double now = duration<double>(steady_clock::now().time_since_epoch()).count();
    const double refresh = display_->refreshHz();
    if (lastFrameSeconds_ >= 0 && refresh > 0) autoScale_.frame(now - lastFrameSeconds_, 1.0 / refresh);
    lastFrameSeconds_ = now;
    return renderSizeFor(viewport, scale, autoScale_.factor());
}

void Stage::drawScene(const ShowState& state, glm::ivec2 size)
{
    const View view = makeTurnedView(settings_.camera, size, float(state.angleDegrees), settings_.rotation);
    renderer_.draw(view, environmentToDraw(state.environment), state.roughness, size, settings_.background);
}

// What a frame shows for environment `wanted`. A one-shot render and the first frame wait
// for it; the show draws the environment on screen until the one asked for is read.
const GpuEnvironment& Stage::environmentToDraw(int wanted)
{
    const bool ready = loaded_.contains(wanted) || wanted == startEnvironment_ ||
                       (preload_ && preloadIndex_ == wanted && preload_->done());
    const bool onScreen = loaded_.contains(shown_) || outgoing_;
    if (arrival_ == Arrival::Waited || ready || !onScreen) {
        const GpuEnvironment& gpu = environment(wanted);
        shown_ = wanted;
        onScreen_ = environmentName(wanted);
        wanted_ = -1;
        outgoing_.reset();
        return gpu;
    }
    if (wanted_ != wanted)
        logInfo("environment " + environmentName(wanted) + ": still being read; the picture on screen stays until it is in");
    wanted_ = wanted;
    return loaded_.contains(shown_) ? loaded_.at(shown_).gpu : *outgoing_;
}

void Stage::draw(const ShowState& state, glm::ivec2 viewport)
{
    const glm::ivec2 size = renderSize(viewport);
    if (size == viewport) {
        drawScene(state, viewport);
        return;
    }
    const GlApi& gl = renderer_.gl();
    GLint target = 0;  // the display's framebuffer (0 on a window, the offscreen one headless)
    gl.GetIntegerv(GL_FRAMEBUFFER_BINDING, &target);
    if (!scaled_ || scaled_->size() != size) {
        scaled_.emplace(gl, size);
        gl.BindTexture(GL_TEXTURE_2D, scaled_->colour().get());
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        logInfo("render scale: drawing at " + std::to_string(size.x) + "x" + std::to_string(size.y) + ", upscaled to " +
                std::to_string(viewport.x) + "x" + std::to_string(viewport.y) + " by a GL pass");
    }
    scaled_->bind();
    drawScene(state, size);
    gl.BindFramebuffer(GL_FRAMEBUFFER, GLuint(target));
    renderer_.drawQuad(scaled_->colour(), viewport);  // linear filtering does the upscale
}

}  // namespace spheremap
