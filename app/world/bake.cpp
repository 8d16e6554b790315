// Worlds (app/world/worlds.cpp) baked into sphere maps, their rough layers (the reflection lobe
// of app/world/convert.hpp) and the roughness mask. Everything is a pure function of its
// arguments: the same bytes on every run and for every thread count.
#include "bake.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "convert.hpp"
#include "sphere_map.hpp"

namespace spheremap {
namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

// ---- colour -------------------------------------------------------------------------

// The exact sRGB transfer functions (IEC 61966-2-1).
float srgbEncode(float linear)
{
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float srgbDecode(float encoded)
{
    return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

void storeLinear(Image& image, int x, int y, glm::vec3 linear)
{
    std::uint8_t* p = image.pixel(x, y);
    for (int c = 0; c < 3; ++c) p[c] = std::uint8_t(std::lround(srgbEncode(linear[c]) * 255.0f));
    p[3] = 255;
}

// ---- environments for the rough layer -------------------------------------------------

// A described world as an environment: the mean of kWorldTaps x kWorldTaps directions
// across the footprint, so thin strip lights are not missed between the lobe's samples.
class WorldEnvironment final : public Environment {
public:
    explicit WorldEnvironment(const World& world) : world_(world) {}

    glm::vec3 radiance(glm::vec3 d, float angle) const override
    {
        constexpr int kWorldTaps = 4;
        const glm::vec3 helper = std::abs(d.y) < 0.9f ? glm::vec3(0.0f, 1.0f, 0.0f) : glm::vec3(1.0f, 0.0f, 0.0f);
        const glm::vec3 u = glm::normalize(glm::cross(d, helper)), v = glm::cross(d, u);
        glm::vec3 sum(0.0f);
        for (int j = 0; j < kWorldTaps; ++j)
            for (int i = 0; i < kWorldTaps; ++i) {
                const float a = angle * ((float(i) + 0.5f) / kWorldTaps - 0.5f);
                const float b = angle * ((float(j) + 0.5f) / kWorldTaps - 0.5f);
                sum += world_(glm::normalize(d + a * u + b * v));
            }
        return sum / float(kWorldTaps * kWorldTaps);
    }

private:
    const World& world_;
};

// A sphere map image (sRGB, rows bottom-up) as an environment, in linear light: a texel of
// an N-texel map spans about 4 / N radians (16 sr per unit of st area), so a footprint
// `angle` across is read from the mip level where a texel is that wide.
class SphereMapEnvironment final : public Environment {
public:
    explicit SphereMapEnvironment(const Image& map) : pyramid_(linearImage(map)) {}

    glm::vec3 radiance(glm::vec3 d, float angle) const override
    {
        const glm::vec2 st = sphereMapUV(d);
        const float texels = float(std::min(pyramid_.width(), pyramid_.height())) / 4.0f;
        return pyramid_.sample(st.x, st.y, std::log2(std::max(angle * texels, 1.0f)), false);
    }

private:
    static FloatImage linearImage(const Image& map)
    {
        std::array<float, 256> decode{};
        for (int i = 0; i < 256; ++i) decode[std::size_t(i)] = srgbDecode(float(i) / 255.0f);
        FloatImage image;
        image.width = map.width, image.height = map.height;
        image.rgb.resize(std::size_t(map.width) * map.height * 3);
        for (int y = 0; y < map.height; ++y)
            for (int x = 0; x < map.width; ++x)
                for (int c = 0; c < 3; ++c)
                    image.rgb[(std::size_t(y) * map.width + x) * 3 + c] = decode[map.pixel(x, y)[c]];
        return image;
    }

    Pyramid pyramid_;
};

Image roughLayer(const Environment& environment, float roughnessDegrees, int size, int threads)
{
    if (size <= 0 || !(roughnessDegrees > 0.0f))
        throw std::invalid_argument("rough layer: needs a positive roughness and a positive size");
    ConvertOptions options;
    options.size = size;
    options.roughnessDegrees = roughnessDegrees;
    options.threads = threads;
    return encodeMap(renderRoughMap(environment, options), false, 0.0f);
}

// The part of a texel inside the disc: its solid angle and the centroid (in st) of that part.
struct DiscPart {
    float solidAngle = 0.0f;
    glm::vec2 centroid{0.0f};
};

// Solid angle: r = (2zx, 2zy, 2z^2 - 1) is the mirror reflection of the view ray about the
// ball normal n = (x, y, z). Reflection doubles the polar angle, so dOmega_r = 4 cos(theta)
// dOmega_n, and the orthographic projection gives dA_xy = cos(theta) dOmega_n: dOmega_r = 4
// dA_xy = 16 ds dt, uniform over the disc (4 x its area pi = 4 pi). Rim texels count only
// their inside part, measured on a fine grid.
DiscPart texelDiscPart(int x, int y, int size)
{
    const float h = 2.0f / float(size);  // texel side in map xy units
    const float x0 = -1.0f + float(x) * h, x1 = x0 + h;
    const float y0 = -1.0f + float(y) * h, y1 = y0 + h;
    const auto sq = [](float a) { return a * a; };
    const float far2 = std::max(sq(x0), sq(x1)) + std::max(sq(y0), sq(y1));
    const float near2 = sq(std::clamp(0.0f, x0, x1)) + sq(std::clamp(0.0f, y0, y1));
    const float full = 16.0f / (float(size) * float(size));
    if (far2 <= 1.0f) return {full, {(float(x) + 0.5f) / float(size), (float(y) + 0.5f) / float(size)}};
    if (near2 >= 1.0f) return {};
    constexpr int n = 16;
    int inside = 0;
    glm::vec2 sum(0.0f);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const glm::vec2 st((float(x) + (float(i) + 0.5f) / n) / float(size),
                               (float(y) + (float(j) + 0.5f) / n) / float(size));
            if (insideDisc(st)) ++inside, sum += st;
        }
    if (inside == 0) return {};
    return {full * float(inside) / float(n * n), sum / float(inside)};
}

// ---- mask ---------------------------------------------------------------------------

constexpr float kMaskBand = 0.12f;  // half-width of the soft edge, in pattern units

}  // namespace

// ---- baking -------------------------------------------------------------------------

Image bakeSphereMap(const World& world, int size, int supersample)
{
    if (size <= 0 || supersample <= 0)
        throw std::invalid_argument("bakeSphereMap: size and supersample must be positive");
    const glm::vec3 back = world({0.0f, 0.0f, -1.0f});
    const float n = float(supersample);
    Image image(size, size);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            glm::vec3 sum(0.0f);
            for (int j = 0; j < supersample; ++j)
                for (int i = 0; i < supersample; ++i) {
                    const glm::vec2 st((float(x) + (float(i) + 0.5f) / n) / float(size),
                                       (float(y) + (float(j) + 0.5f) / n) / float(size));
                    sum += insideDisc(st) ? world(sphereMapDirection(st)) : back;
                }
            storeLinear(image, x, y, sum / (n * n));
        }
    return image;
}

float sphereMapTexelSolidAngle(int x, int y, int size) { return texelDiscPart(x, y, size).solidAngle; }

Image bakeRoughMap(const World& world, float roughnessDegrees, int size, int threads)
{
    return roughLayer(WorldEnvironment(world), roughnessDegrees, size, threads);
}

Image roughFromSphereMap(const Image& sphereMap, float roughnessDegrees, int size, int threads)
{
    if (sphereMap.empty()) throw std::invalid_argument("roughFromSphereMap: needs an image");
    return roughLayer(SphereMapEnvironment(sphereMap), roughnessDegrees, size, threads);
}

float maskPattern(glm::vec2 uv)
{
    // A few waves with whole numbers of periods across the tile, in domain-warped
    // coordinates (the warp is periodic too): organic blobs that tile seamlessly.
    const float u = kTwoPi * uv.x, v = kTwoPi * uv.y;
    const float wu = u + 0.9f * std::sin(v + 0.5f) + 0.4f * std::sin(3.0f * v + 2.0f);
    const float wv = v + 0.8f * std::sin(2.0f * u + 1.1f);
    const float f = std::sin(2.0f * wu + wv + 0.3f) + 0.8f * std::sin(3.0f * wv - wu + 1.7f) +
                    0.6f * std::cos(3.0f * wu) * std::sin(2.0f * wv + 0.5f) +
                    0.35f * std::sin(5.0f * wu - 2.0f * wv + 2.2f);
    return glm::smoothstep(-kMaskBand, kMaskBand, f);
}

Image bakeMask(int size)
{
    if (size <= 0) throw std::invalid_argument("bakeMask: size must be positive");
    Image image(size, size);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float m = maskPattern({(float(x) + 0.5f) / float(size), (float(y) + 0.5f) / float(size)});
            std::uint8_t* p = image.pixel(x, y);
            p[0] = p[1] = p[2] = std::uint8_t(std::lround(m * 255.0f));
            p[3] = 255;
        }
    return image;
}

std::vector<BakedAsset> bakeDefaultAssets()
{
    // Sharp maps at 512; their rough layers at 256, the lobe's width in degrees (sigma).
    struct Spec {
        const char* name;
        World (*world)();
        float roughnessDegrees;
    };
    constexpr std::array<Spec, 4> kSpecs{{
        {"lights", lightsWorld, kDefaultRoughness.lights},
        {"matte", matteWorld, kDefaultRoughness.matte},
        {"silver", silverWorld, kDefaultRoughness.silver},
        {"mountain", mountainWorld, kDefaultRoughness.mountain},
    }};
    std::vector<BakedAsset> assets;
    for (const Spec& spec : kSpecs) {
        const World world = spec.world();
        assets.push_back({std::string(spec.name) + ".png", bakeSphereMap(world, 512)});
        assets.push_back({std::string(spec.name) + "-blurred.png", bakeRoughMap(world, spec.roughnessDegrees, 256)});
    }
    assets.push_back({"mask.png", bakeMask(256)});
    return assets;
}

}  // namespace spheremap
