// What every drawing command sets up: settings, a display, the GL table and the stage.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "display.hpp"
#include "input.hpp"
#include "gl_objects.hpp"
#include "stage.hpp"
#include "settings.hpp"

namespace spheremap {

// Command-line values that win over the settings file.
struct Overrides {
    std::filesystem::path config;
    std::optional<std::string> display, mesh, camera, environment, size;
    std::optional<double> speed, fps, tilt, fov;
    std::optional<bool> roughness;
    std::optional<int> rotation;
    std::optional<std::string> card, connector, mode;
    std::optional<double> statsInterval;
    std::optional<int> samples;
    std::optional<double> attractAfter;
    std::optional<std::filesystem::path> assets;
    std::optional<std::string> renderScale;  // --render-scale: 0.25-1, auto or WxH
    std::optional<std::string> controlSocket;
};

// Defaults, then the file, then the flags. Each mistake in the settings file is reported
// in one line and that key keeps its default; a file that cannot be read at all (or is not
// TOML) is reported in one line and the built-in settings are used (the kiosk must keep
// showing something). A bad flag is the caller's to report: it throws InputError.
Settings resolveSettings(const Overrides& overrides, const Warn& warn);
// The same, with the file's mistakes handed back instead of reported (reload, check).
Settings resolveSettings(const Overrides& overrides, std::vector<SettingsMistake>& mistakes);

// Logs one line at warning priority (log.hpp) and counts it.
struct WarningLog {
    int count = 0;
    std::string last;  // for `ctl status`
    Warn warn();
};

struct Session {
    Settings settings;
    std::unique_ptr<Display> display;
    std::unique_ptr<GlApi> gl;
    std::unique_ptr<Stage> stage;
    std::unique_ptr<Framebuffer> offscreen;  // for displays without a framebuffer of their own
    int startEnvironment = 0;

    // `step` is told the name of each start-up step as it ends (the bench times them).
    // `arrival`: whether the first frame may show the built-in mesh while the model is
    // decoded (the kiosk's show); an offscreen display always waits for the model.
    Session(const Settings& settings, const OpenDisplay& openDisplay, const Warn& warn,
            const std::optional<std::string>& environment, const std::function<void(const char*)>& step = {},
            Arrival arrival = Arrival::Waited);
    glm::ivec2 size() const { return display->size(); }
};

// "1920x1080" -> {1920, 1080}; throws InputError naming the flag otherwise.
glm::ivec2 parseSize(const std::string& text);

}  // namespace spheremap
