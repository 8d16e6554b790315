// What every drawing command sets up: settings, a display, the GL table and the stage.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "gl_objects.hpp"
#include "scene.hpp"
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
    std::optional<std::string> controlSocket;
};

// Defaults, then the file, then the flags. A bad settings file is reported in one line
// and the built-in settings are used (the kiosk must keep showing something); a bad flag
// is the caller's to report: it throws InputError.
Settings resolveSettings(const Overrides& overrides, const Warn& warn);

// Prints one line to stderr as "spheremap: ..." and counts it.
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

    Session(const Settings& settings, const OpenDisplay& openDisplay, const Warn& warn,
            const std::optional<std::string>& environment);
    glm::ivec2 size() const { return display->size(); }
};

// "1920x1080" -> {1920, 1080}; throws InputError naming the flag otherwise.
glm::ivec2 parseSize(const std::string& text);

}  // namespace spheremap
