// The described worlds the default maps show: lights, matte, silver, mountain, and the
// built-in fallback. Each is a pure function of the eye-space direction (linear RGB).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "bake.hpp"

namespace spheremap {
namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

// ---- shapes the worlds are made of --------------------------------------------------

float angleBetween(glm::vec3 a, glm::vec3 b) { return std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f)); }

// A round light of angular radius `radius`, its edge softened over +-`soft` radians.
float softDisc(glm::vec3 d, glm::vec3 centre, float radius, float soft)
{
    return 1.0f - glm::smoothstep(radius - soft, radius + soft, angleBetween(d, centre));
}

// A glow lobe exp(kappa (cos t - 1)) ~ exp(-kappa t^2 / 2): smooth everywhere, no edge.
float lobe(glm::vec3 d, glm::vec3 centre, float kappa)
{
    return std::exp(kappa * (glm::dot(d, centre) - 1.0f));
}

// A rectangular strip light: `along` is its long axis; sizes are half-angles in radians.
struct Strip {
    glm::vec3 centre, along;
    float halfLength, halfWidth;
};

// The strip as a frame (centre, width axis, length axis), built once per world.
struct StripFrame {
    glm::vec3 c, u, v;
    float halfLength, halfWidth;
};

StripFrame frameOf(const Strip& s)
{
    const glm::vec3 c = glm::normalize(s.centre);
    const glm::vec3 v = glm::normalize(s.along - glm::dot(s.along, c) * c);
    return {c, glm::cross(v, c), v, s.halfLength, s.halfWidth};
}

// 1 inside the strip, 0 outside, over a narrow band: polished metal shows crisp edges.
float stripLight(glm::vec3 d, const StripFrame& f)
{
    constexpr float kEdge = 0.006f;
    const float z = glm::dot(d, f.c);
    if (z <= 0.0f) return 0.0f;
    const float a = std::abs(std::atan2(glm::dot(d, f.u), z));
    const float b = std::abs(std::atan2(glm::dot(d, f.v), z));
    return (1.0f - glm::smoothstep(f.halfWidth - kEdge, f.halfWidth + kEdge, a)) *
           (1.0f - glm::smoothstep(f.halfLength - kEdge, f.halfLength + kEdge, b));
}

// ---- lights world -------------------------------------------------------------------
// Red upper left and green upper right, both on the viewer's side so they sit well inside
// the map; blue low and a little behind, so it rims the underside of the object.
constexpr glm::vec3 kRedLightDirection{-0.55f, 0.5f, 0.65f};
constexpr glm::vec3 kRedLightColour{1.0f, 0.12f, 0.08f};
constexpr glm::vec3 kGreenLightDirection{0.6f, 0.45f, 0.6f};
constexpr glm::vec3 kGreenLightColour{0.15f, 1.0f, 0.2f};
constexpr glm::vec3 kBlueLightDirection{0.15f, -0.8f, -0.1f};
constexpr glm::vec3 kBlueLightColour{0.15f, 0.3f, 1.0f};
constexpr float kLightRadius = 0.14f;     // ~8 degrees
constexpr float kLightIntensity = 1.6f;   // the cores clip to a saturated colour
constexpr float kLightGlow = 0.22f;

// Dark grey walls darkening towards the ceiling, a lighter floor brightest at the horizon:
// the soft line where they meet shows the object's shape.
glm::vec3 studio(glm::vec3 d)
{
    const glm::vec3 wall = glm::mix(glm::vec3(0.06f, 0.062f, 0.068f), glm::vec3(0.035f, 0.036f, 0.042f),
                                    std::max(d.y, 0.0f));
    const glm::vec3 floor = glm::mix(glm::vec3(0.11f, 0.104f, 0.098f), glm::vec3(0.05f, 0.048f, 0.046f),
                                     std::sqrt(std::max(-d.y, 0.0f)));
    return glm::mix(wall, floor, glm::smoothstep(0.12f, -0.12f, d.y));
}

// ---- matte world --------------------------------------------------------------------
// One broad warm key light from above (a little towards the viewer) over grey: the lobe is
// wide enough that the map has no edge anywhere.
constexpr glm::vec3 kMatteKeyDirection{0.15f, 1.0f, 0.35f};
constexpr glm::vec3 kMatteKeyColour{1.0f, 0.88f, 0.72f};
constexpr float kMatteKeyIntensity = 0.45f;
constexpr glm::vec3 kMatteAmbient{0.16f, 0.16f, 0.165f};

// ---- silver world -------------------------------------------------------------------
// White strips: one long overhead, one tall on each side towards the viewer, one small
// behind the object (it shows as a rim light near the edge of the map).
constexpr std::array<Strip, 4> kSilverStrips{{
    {{0.0f, 1.0f, 0.45f}, {1.0f, 0.0f, 0.0f}, 0.7f, 0.09f},
    {{-0.8f, 0.15f, 0.6f}, {0.0f, 1.0f, 0.0f}, 0.55f, 0.07f},
    {{0.85f, 0.0f, 0.5f}, {0.0f, 1.0f, 0.0f}, 0.5f, 0.05f},
    {{0.35f, 0.2f, -1.0f}, {0.0f, 1.0f, 0.0f}, 0.4f, 0.06f},
}};
constexpr float kStripIntensity = 1.2f;
constexpr glm::vec3 kSilverAbove{0.32f, 0.32f, 0.33f};
constexpr glm::vec3 kSilverBelow{0.07f, 0.07f, 0.075f};

// ---- mountain world -----------------------------------------------------------------
// Sun upper left on the viewer's side, high enough to clear every peak.
constexpr glm::vec3 kSunDirection{-0.45f, 0.4f, 0.8f};
constexpr glm::vec3 kSunColour{1.0f, 0.96f, 0.88f};
constexpr glm::vec3 kSunGlowColour{1.0f, 0.85f, 0.6f};
constexpr glm::vec3 kZenith{0.04f, 0.12f, 0.42f};
constexpr glm::vec3 kHorizon{0.55f, 0.68f, 0.82f};
constexpr glm::vec3 kRock{0.07f, 0.085f, 0.1f};
constexpr glm::vec3 kSnow{0.8f, 0.83f, 0.88f};
constexpr glm::vec3 kGrass{0.07f, 0.13f, 0.04f};
constexpr glm::vec3 kEarth{0.14f, 0.1f, 0.06f};
constexpr float kSnowLine = 0.2f;  // elevation (radians) above which peaks are white

// Elevation (radians) of the ridge at azimuth phi: integer frequencies so it closes up
// at phi = +-pi; where it dips below 0 the plain runs to the horizon.
float ridge(float phi)
{
    return 0.12f + 0.09f * std::sin(3.0f * phi + 0.4f) + 0.05f * std::sin(7.0f * phi + 1.3f) +
           0.025f * std::sin(13.0f * phi + 2.1f) + 0.01f * std::sin(31.0f * phi + 0.7f);
}

// ---- fallback world -----------------------------------------------------------------
constexpr glm::vec3 kFallbackZenith{0.22f, 0.38f, 0.65f};
constexpr glm::vec3 kFallbackHorizon{0.62f, 0.7f, 0.8f};
constexpr glm::vec3 kFallbackGroundNear{0.32f, 0.29f, 0.24f};
constexpr glm::vec3 kFallbackGroundFar{0.16f, 0.14f, 0.12f};

}  // namespace

// ---- worlds -------------------------------------------------------------------------

World lightsWorld()
{
    const glm::vec3 red = glm::normalize(kRedLightDirection);
    const glm::vec3 green = glm::normalize(kGreenLightDirection);
    const glm::vec3 blue = glm::normalize(kBlueLightDirection);
    return [=](glm::vec3 d) {
        const auto light = [&](glm::vec3 dir, glm::vec3 colour) {
            return colour * (kLightIntensity * softDisc(d, dir, kLightRadius, 0.04f) +
                             kLightGlow * lobe(d, dir, 12.0f));
        };
        return studio(d) + light(red, kRedLightColour) + light(green, kGreenLightColour) +
               light(blue, kBlueLightColour);
    };
}

World matteWorld()
{
    const glm::vec3 key = glm::normalize(kMatteKeyDirection);
    return [=](glm::vec3 d) {
        const float k = 0.5f + 0.5f * glm::dot(d, key);  // 1 facing the key, 0 opposite
        return kMatteAmbient + kMatteKeyColour * (kMatteKeyIntensity * k * k);
    };
}

World silverWorld()
{
    std::array<StripFrame, kSilverStrips.size()> strips{};
    std::transform(kSilverStrips.begin(), kSilverStrips.end(), strips.begin(), frameOf);
    return [=](glm::vec3 d) {
        float light = 0.0f;
        for (const auto& s : strips) light = std::max(light, stripLight(d, s));
        const glm::vec3 room = glm::mix(kSilverBelow, kSilverAbove, glm::smoothstep(-0.6f, 0.8f, d.y));
        return glm::mix(room, glm::vec3(kStripIntensity), light);
    };
}

World mountainWorld()
{
    const glm::vec3 sun = glm::normalize(kSunDirection);
    return [=](glm::vec3 d) {
        const float elevation = std::asin(std::clamp(d.y, -1.0f, 1.0f));
        const float azimuth = std::atan2(d.x, -d.z);
        if (elevation < 0.0f) {
            // Fields of grass and earth (a pattern in 3D, so nothing pinches at the nadir),
            // fading into haze towards the horizon.
            const float patch = std::sin(9.0f * d.x + 5.0f * d.z + 2.0f) +
                                0.8f * std::sin(10.0f * d.z - 6.0f * d.x + 1.0f) +
                                0.5f * std::sin(14.0f * d.y + 3.0f * d.x);
            const glm::vec3 ground = glm::mix(kGrass, kEarth, glm::smoothstep(-0.7f, 0.7f, patch));
            return glm::mix(ground, 0.9f * kHorizon, 0.8f * std::exp(elevation / 0.06f));
        }
        const glm::vec3 sky = glm::mix(kHorizon, kZenith, std::sqrt(d.y)) +
                              kSunColour * (4.0f * softDisc(d, sun, 0.04f, 0.01f)) +
                              kSunGlowColour * (0.35f * lobe(d, sun, 150.0f) + 0.12f * lobe(d, sun, 10.0f));
        const float top = ridge(azimuth);
        if (top <= 0.0f) return sky;
        // Rock hazier at its foot, snow above an uneven snow line.
        const float height = std::clamp(elevation / top, 0.0f, 1.0f);
        glm::vec3 mountain = glm::mix(kRock, kHorizon, 0.55f - 0.3f * height);
        const float snowLine = kSnowLine + 0.015f * std::sin(17.0f * azimuth);
        const float snow = glm::smoothstep(snowLine - 0.006f, snowLine + 0.006f, elevation);
        mountain = glm::mix(mountain, kSnow, snow);
        return glm::mix(mountain, sky, glm::smoothstep(top - 0.003f, top + 0.003f, elevation));
    };
}

World fallbackWorld()
{
    return [](glm::vec3 d) {
        const glm::vec3 sky = glm::mix(kFallbackHorizon, kFallbackZenith, std::sqrt(std::max(d.y, 0.0f)));
        const glm::vec3 ground =
            glm::mix(kFallbackGroundNear, kFallbackGroundFar, std::sqrt(std::max(-d.y, 0.0f)));
        return glm::mix(ground, sky, glm::smoothstep(-0.03f, 0.03f, d.y));
    };
}

}  // namespace spheremap
