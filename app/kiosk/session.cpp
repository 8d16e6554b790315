#include "session.hpp"

#include <algorithm>
#include <charconv>

#include "heap_warmup.hpp"
#include "log.hpp"
#include "render_scale.hpp"

namespace spheremap {

Warn WarningLog::warn()
{
    return [this](const std::string& line) {
        ++count;
        last = line;
        logWarning(line);
    };
}

glm::ivec2 parseSize(const std::string& text)
{
    const auto x = text.find('x');
    int w = 0, h = 0;
    const char* end = text.data() + text.size();
    const bool ok = x != std::string::npos &&
                    std::from_chars(text.data(), text.data() + x, w).ptr == text.data() + x &&
                    std::from_chars(text.data() + x + 1, end, h).ptr == end && w > 0 && h > 0 &&
                    w <= kMaxOffscreenSide && h <= kMaxOffscreenSide;
    if (!ok)
        throw InputError("--size '" + text + "': expected WIDTHxHEIGHT, each from 1 to " +
                         std::to_string(kMaxOffscreenSide) + ", e.g. 1920x1080");
    return {w, h};
}

Settings resolveSettings(const Overrides& overrides, const Warn& warn)
{
    std::vector<SettingsMistake> mistakes;
    Settings settings = resolveSettings(overrides, mistakes);
    for (const auto& mistake : mistakes) warn(mistake.line());
    return settings;
}

Settings resolveSettings(const Overrides& o, std::vector<SettingsMistake>& mistakes)
{
    Settings settings;
    if (!o.config.empty()) {
        try {
            mistakes = loadSettingsFile(o.config, settings);
        } catch (const InputError& e) {
            mistakes = {{e.what(), "using the built-in settings", 0}};
            settings = Settings{};
        }
    }
    if (o.display) settings.display = *o.display;
    if (o.mesh) settings.mesh = *o.mesh;
    if (o.camera) {
        if (*o.camera != "perspective" && *o.camera != "orthographic")
            throw InputError("--camera '" + *o.camera + "': expected perspective or orthographic");
        settings.camera.orthographic = *o.camera == "orthographic";
    }
    if (o.size) {
        const glm::ivec2 size = parseSize(*o.size);
        settings.width = size.x;
        settings.height = size.y;
    }
    // Same ranges as the settings file; written so that NaN fails too.
    const auto ranged = [](const std::optional<double>& value, const char* flag, double min, double max) {
        if (!(*value >= min && *value <= max))
            throw InputError(std::string(flag) + " " + std::to_string(*value) + ": expected a number from " +
                             std::to_string(int(min)) + " to " + std::to_string(int(max)));
        return *value;
    };
    if (o.speed) settings.rotationSpeed = ranged(o.speed, "--speed", -3600, 3600);
    if (o.fps) settings.fps = ranged(o.fps, "--fps", 1, 1000);
    if (o.tilt) settings.camera.tiltDegrees = float(ranged(o.tilt, "--tilt", -90, 90));
    if (o.fov) settings.camera.fovDegrees = float(ranged(o.fov, "--fov", 5, 120));
    if (o.roughness) settings.startRoughness = *o.roughness;
    if (o.rotation) {
        if (*o.rotation != 0 && *o.rotation != 90 && *o.rotation != 180 && *o.rotation != 270)
            throw InputError("--rotation " + std::to_string(*o.rotation) + ": expected 0, 90, 180 or 270");
        settings.rotation = *o.rotation;
    }
    if (o.card) settings.kms.card = *o.card;
    if (o.connector) settings.kms.connector = *o.connector;
    if (o.mode) settings.kms.mode = *o.mode;
    if (o.statsInterval) settings.kms.statsInterval = ranged(o.statsInterval, "--stats-interval", 0, 86400);
    if (o.attractAfter) settings.input.attractAfter = ranged(o.attractAfter, "--attract-after", 0, 86400);
    if (o.samples) settings.kms.samples = int(ranged(double(*o.samples), "--samples", 0, 16));
    if (o.assets) settings.assets = *o.assets;
    if (o.renderScale) settings.kms.renderScale = parseRenderScale(*o.renderScale);
    if (o.controlSocket) settings.controlSocket = *o.controlSocket;
    return settings;
}

namespace {

// The start environment: the settings' one (a mistake there is reported, then 0), or the
// --environment flag's (a bad one is refused, naming the choices).
int pickStartEnvironment(const Settings& settings, const std::vector<EnvironmentSource>& sources,
                         const std::optional<std::string>& environment, const Warn& warn)
{
    const int count = int(sources.size());
    if (settings.startEnvironment >= count)  // the file's mistake: reported, then the default
        warn("scene.environment = " + std::to_string(settings.startEnvironment) + ": there are " +
             std::to_string(count) + " environments (0 to " + std::to_string(count - 1) + "); starting with 0");
    if (!environment) return settings.startEnvironment < count ? settings.startEnvironment : 0;
    for (int i = 0; i < count; ++i)
        if (sources[std::size_t(i)].name == *environment || std::to_string(i) == *environment) return i;
    std::string names;
    for (int i = 0; i < count; ++i) names += (i ? ", " : "") + sources[std::size_t(i)].name;
    throw InputError("--environment '" + *environment + "': no such environment (choose " + names +
                     " or an index from 0)");
}

}  // namespace

Session::Session(const Settings& s, const OpenDisplay& openDisplay, const Warn& warn,
                 const std::optional<std::string>& environment, const std::function<void(const char*)>& step,
                 Arrival arrival)
    : settings(s)
{
    const auto mark = [&](const char* name) {
        if (step) step(name);
    };
    // The files first, on worker threads, so they are read while the display and EGL come up.
    startEnvironment = pickStartEnvironment(settings, stageSources(settings), environment, warn);
    StageStart start = beginStage(settings, startEnvironment);
    HeapWarmup warmup;  // this thread's first frame finds its pages faulted in
    mark("loads-begun");
    display = openDisplay(settings, warn);
    warmup.release();
    mark("display");
    gl = std::make_unique<GlApi>(display->procAddress());
    if (display->offscreen()) {
        offscreen = std::make_unique<Framebuffer>(*gl, display->size());
        offscreen->bind();
    }
    mark("gl");
    // An offscreen display is a one-shot picture (render, the gallery): it shows the model.
    stage = std::make_unique<Stage>(*gl, settings, warn, std::move(start),
                                    display->offscreen() ? Arrival::Waited : arrival);
    stage->showOn(*display);
    mark("stage");
}

}  // namespace spheremap
