// Settings: built-in defaults, then a TOML file, then command-line flags (flags win).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "camera.hpp"

namespace spheremap {

// One environment: a sphere map, and the blurred layer roughness mixes in (when empty,
// one is made from the sharp map at load time).
struct EnvironmentSource {
    std::string name;
    std::filesystem::path sharp;
    std::filesystem::path blurred;
};

struct Settings {
    std::string display = "auto";  // auto | surfaceless | osmesa
    int width = 1280;              // offscreen size
    int height = 720;

    std::string mesh = "torus-knot";  // sphere | torus | torus-knot | a .obj/.gltf/.glb file
    double rotationSpeed = 20.0;      // degrees per second; 0 = still
    CameraSettings camera;
    glm::vec3 background{0.055f, 0.06f, 0.075f};
    std::filesystem::path assets;     // folder of the default maps; empty = search
    std::vector<EnvironmentSource> environments;  // empty = the four default ones
    std::filesystem::path mask;       // empty = assets/mask.png
    int startEnvironment = 0;
    bool startRoughness = false;

    double fps = 60.0;  // the fixed timestep of headless rendering
};

// Reads a TOML settings file over `settings`. Relative paths in it are relative to the
// file. Throws InputError "FILE:LINE: KEY: expected ..., got ..." on the first problem,
// and for keys it does not know (with the nearest known ones listed).
void loadSettingsFile(const std::filesystem::path& file, Settings& settings);

// The same, from TOML text (for tests); `origin` names it in errors.
void loadSettingsText(const std::string& text, const std::filesystem::path& origin, Settings& settings);

}  // namespace spheremap
