// What the stage reads from files, off the GL thread: the environments' maps (or the
// built-in one), the mask and the model, and the jobs that read them before the display is up.
#include "loading.hpp"

#include <algorithm>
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

}  // namespace spheremap
