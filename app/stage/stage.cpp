#include "stage.hpp"

#include "log.hpp"

namespace spheremap {

Stage::Stage(const GlApi& gl, const Settings& settings, const Warn& warn, StageStart start, Arrival arrival)
    : renderer_(gl), settings_(settings), warn_(warn), arrival_(arrival),
      environments_(gl, warn, arrival, [this](StageStart::Images& images) {
          for (const auto& line : images.maskWarnings) warn_(line);
          renderer_.setMask(images.mask);
          mask_.files = images.maskFiles;
      })
{
    if (!start.images || !start.mesh) start = beginStage(settings, 0);
    if (start.assets.empty() && settings.environments.empty())
        warn("no default assets found (set SPHEREMAP_ASSETS or scene.assets); showing built-in ones");
    target_.setScale(settings.kms.renderScale);
    model_.files = settings.mesh + "|" + fileIdentity(settings.mesh);
    model_.pending = std::move(start.mesh);
    // mesh.hpp's procedural names are made in no time: only a file is worth not waiting for.
    if (arrival == Arrival::MayFollow && !isProceduralMesh(settings.mesh) && !model_.pending->done()) {
        logInfo("mesh " + settings.mesh + ": still being decoded; showing the built-in torus knot until it arrives");
        renderer_.setMesh(makeNamedMesh("torus-knot"));
        model_.onScreen = MeshOnScreen::StandIn;
    } else {
        takePendingMesh();
    }
    environments_.begin(std::move(start.sources), start.environment, std::move(start.images));
}

bool Stage::takePendingMesh()
{
    if (!model_.pending) return false;
    StageStart::MeshLoad load;
    try {
        load = model_.pending->take();
    } catch (const std::exception& e) {  // the decoder could not even be started
        load = {makeNamedMesh("torus-knot"), settings_.mesh + ": " + e.what()};
    }
    model_.pending.reset();
    if (!load.failure.empty()) {
        // Nothing is lost: after a reload the object on screen stays; at start-up the
        // built-in one stands in (on screen already if it was shown while decoding).
        const bool shown = model_.onScreen == MeshOnScreen::Shown;
        const bool keep = model_.onScreen != MeshOnScreen::Nothing;
        warn_(load.failure + (shown ? "; keeping the object on screen" : "; showing the built-in torus knot"));
        model_.onScreen = MeshOnScreen::Shown;
        if (keep) return false;
    }
    renderer_.setMesh(load.mesh);
    model_.onScreen = MeshOnScreen::Shown;
    return true;
}

void Stage::reload(const Settings& settings)
{
    const auto assets = findAssets(settings.assets);
    if (assets.empty() && settings.environments.empty())
        warn_("no default assets found (set SPHEREMAP_ASSETS or scene.assets); showing built-in ones");
    settings_ = settings;
    target_.setScale(settings.kms.renderScale);
    const std::string meshFiles = settings.mesh + "|" + fileIdentity(settings.mesh);
    if (meshFiles != model_.files) {
        // Decoded on a worker, as at start-up: the object on screen stays until the new one
        // is in (the loop's takePendingMesh()), so a large model does not stop the show.
        // One still pending from before is no longer wanted: its decoder ends by itself.
        model_.pending = beginMeshLoad(settings.mesh);
        if (isProceduralMesh(settings.mesh)) takePendingMesh();  // made in no time
    }
    model_.files = meshFiles;
    const std::filesystem::path mask = settings.mask.empty() ? assets / "mask.png" : settings.mask;
    if (const std::string maskFiles = mask.string() + "|" + fileIdentity(mask); maskFiles != mask_.files) {
        if (arrival_ == Arrival::MayFollow) {  // read on a worker; the old mask is used until then
            mask_.pending = std::make_unique<BackgroundJob<MaskRead>>([mask] {
                MaskRead read;
                read.mask = loadMask(mask, [&read](const std::string& line) { read.warnings.push_back(line); });
                return read;
            });
        } else {
            mask_.pending.reset();
            renderer_.setMask(loadMask(mask, warn_));
        }
        mask_.files = maskFiles;
    }
    environments_.replace(environmentSources(settings, assets));  // after the mask: the start job's is let go
    sweeper_.restart();  // the new content's sweep follows its loads
}

bool Stage::preloadStep()
{
    if (mask_.pending) {
        if (!mask_.pending->done()) return true;
        MaskRead read = mask_.pending->take();
        mask_.pending.reset();
        for (const auto& line : read.warnings) warn_(line);
        renderer_.setMask(read.mask);
        arrived_ = true;
    }
    if (environments_.preloadStep(arrived_)) return true;
    if (sweeper_.done()) return false;
    if (model_.pending) return true;  // its cache entry is read or written first (its fd wakes the loop)
    return sweeper_.step(std::uintmax_t(settings_.cacheLimitMb) << 20);
}

int Stage::preloadFd() const
{
    if (mask_.pending) return mask_.pending->fd();
    if (const int fd = environments_.preloadFd(); fd >= 0) return fd;
    return sweeper_.fd();
}

void Stage::drawScene(const ShowState& state, glm::ivec2 size)
{
    const ObjectPose pose{float(state.angleDegrees), state.handTurn, state.distanceScale};
    const View view = makeTurnedView(settings_.camera, size, pose, settings_.rotation);
    renderer_.draw(view, environments_.toDraw(state.environment), state.roughness, size, settings_.background);
}

void Stage::draw(const ShowState& state, glm::ivec2 viewport)
{
    target_.draw(renderer_, viewport, [&](glm::ivec2 size) { drawScene(state, size); });
}

}  // namespace spheremap
