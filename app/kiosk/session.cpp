#include "session.hpp"

#include "heap_warmup.hpp"
#include "log.hpp"
#include "render_scale.hpp"
#include "settings_schema.hpp"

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
    const glm::ivec2 size = parseRenderSize(text);  // each side within width's and height's range
    if (size.x == 0)
        throw InputError("--size '" + text + "': expected WIDTHxHEIGHT, each from " + rangeText(settingKey("width")) +
                         ", e.g. 1920x1080");
    return size;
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
    if (o.display) settings.display = flagWord("display", *o.display);
    if (o.mesh) settings.mesh = *o.mesh;
    if (o.camera) settings.camera.orthographic = flagWord("scene.camera", *o.camera) == "orthographic";
    if (o.size) {
        const glm::ivec2 size = parseSize(*o.size);
        settings.width = size.x;
        settings.height = size.y;
    }
    // Each flag is checked against its key's row in the settings schema, as the file is.
    if (o.speed) settings.rotationSpeed = flagNumber("scene.rotation_speed", *o.speed);
    if (o.fps) settings.fps = flagNumber("fps", *o.fps);
    if (o.tilt) settings.camera.tiltDegrees = float(flagNumber("scene.tilt", *o.tilt));
    if (o.fov) settings.camera.fovDegrees = float(flagNumber("scene.fov", *o.fov));
    if (o.roughness) settings.startRoughness = *o.roughness;
    if (o.rotation) settings.rotation = flagInteger("rotation", *o.rotation);
    if (o.card) settings.kms.card = *o.card;
    if (o.connector) settings.kms.connector = *o.connector;
    if (o.mode) settings.kms.mode = *o.mode;
    if (o.statsInterval) settings.kms.statsInterval = flagNumber("kms.stats_interval", *o.statsInterval);
    if (o.attractAfter) settings.input.attractAfter = flagNumber("input.attract_after", *o.attractAfter);
    if (o.samples) settings.kms.samples = flagInteger("kms.samples", *o.samples);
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
