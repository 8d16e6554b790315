// Procedural worlds baked into sphere maps, the blur over directions and the roughness
// mask. Everything is a pure function of its arguments: the same bytes on every run.
#include "bake.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <thread>
#include <vector>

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

std::array<float, 256> srgbDecodeTable()
{
    std::array<float, 256> table{};
    for (int i = 0; i < 256; ++i) table[i] = srgbDecode(float(i) / 255.0f);
    return table;
}

void storeLinear(Image& image, int x, int y, glm::vec3 linear)
{
    std::uint8_t* p = image.pixel(x, y);
    for (int c = 0; c < 3; ++c) p[c] = std::uint8_t(std::lround(srgbEncode(linear[c]) * 255.0f));
    p[3] = 255;
}

// Runs row(y) for every y in [0, rows) on `threads` threads. Rows are independent and each
// is computed the same way wherever it runs, so the result does not depend on the count.
template <class RowFn>
void forEachRow(int rows, int threads, const RowFn& row)
{
    std::atomic<int> next{0};
    auto work = [&] {
        for (int y = next++; y < rows; y = next++) row(y);
    };
    std::vector<std::jthread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back(work);
    work();
}

int defaultThreads() { return std::clamp(int(std::thread::hardware_concurrency()), 2, 8); }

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

// ---- blur ---------------------------------------------------------------------------

constexpr int kBlurWorkingSize = 128;  // the input is box-averaged down to this first
constexpr int kBlurTile = 8;           // working texels per tile side, for culling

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

// The input as weighted directions, grouped in tiles of nearby texels. Each tile has a
// bounding cone so a whole tile out of the kernel's reach is skipped with one test, and is
// padded with weightless samples to a whole number of lanes so the inner loop has no tail.
constexpr int kLanes = 8;

struct BlurSamples {
    std::vector<float> x, y, z, weight;  // direction and solid angle
    std::vector<float> r, g, b;          // linear colour
    struct Tile {
        int begin, end;
        glm::vec3 axis;
        float angularRadius;
    };
    std::vector<Tile> tiles;

    void add(glm::vec3 d, float w, glm::vec3 c)
    {
        x.push_back(d.x), y.push_back(d.y), z.push_back(d.z), weight.push_back(w);
        r.push_back(c.r), g.push_back(c.g), b.push_back(c.b);
    }
};

BlurSamples blurSamples(const Image& map)
{
    const int w = std::min({kBlurWorkingSize, map.width, map.height});
    const auto decode = srgbDecodeTable();
    // Box average in linear light of the input texels whose centres lie inside the disc.
    std::vector<glm::vec3> sum(std::size_t(w) * w, glm::vec3(0.0f));
    std::vector<int> count(std::size_t(w) * w, 0);
    for (int iy = 0; iy < map.height; ++iy)
        for (int ix = 0; ix < map.width; ++ix) {
            const glm::vec2 st((float(ix) + 0.5f) / float(map.width), (float(iy) + 0.5f) / float(map.height));
            if (!insideDisc(st)) continue;
            const std::size_t k = std::size_t(iy * w / map.height) * w + ix * w / map.width;
            const std::uint8_t* p = map.pixel(ix, iy);
            sum[k] += glm::vec3(decode[p[0]], decode[p[1]], decode[p[2]]);
            ++count[k];
        }

    BlurSamples s;
    for (int ty = 0; ty < w; ty += kBlurTile)
        for (int tx = 0; tx < w; tx += kBlurTile) {
            const int begin = int(s.x.size());
            glm::vec3 axis(0.0f);
            for (int y = ty; y < std::min(ty + kBlurTile, w); ++y)
                for (int x = tx; x < std::min(tx + kBlurTile, w); ++x) {
                    const std::size_t k = std::size_t(y) * w + x;
                    const DiscPart part = texelDiscPart(x, y, w);
                    // A sliver of rim with no input texel centre in it: negligible, dropped.
                    if (count[k] == 0 || part.solidAngle <= 0.0f) continue;
                    const glm::vec3 d = sphereMapDirection(part.centroid);
                    s.add(d, part.solidAngle, sum[k] / float(count[k]));
                    axis += d;
                }
            const int real = int(s.x.size());
            if (real == begin) continue;
            // Rim tiles can span nearly opposite directions: then the cone is everything.
            const float len = glm::length(axis);
            BlurSamples::Tile tile{begin, 0, glm::vec3(0.0f, 0.0f, 1.0f), std::numbers::pi_v<float>};
            if (len > 1e-3f) {
                tile.axis = axis / len;
                tile.angularRadius = 0.0f;
                for (int i = begin; i < real; ++i) {
                    const float a = angleBetween(tile.axis, {s.x[i], s.y[i], s.z[i]});
                    tile.angularRadius = std::max(tile.angularRadius, a);
                }
            }
            while ((s.x.size() - begin) % kLanes != 0) s.add(glm::vec3(0.0f), 0.0f, glm::vec3(0.0f));
            tile.end = int(s.x.size());
            s.tiles.push_back(tile);
        }
    return s;
}

// The blur kernel: ((cos t - c0) / (1 - c0))^8 inside the cone cos t > c0, 0 outside. It is
// smooth (its first 7 derivatives vanish at the edge), needs no exp, and with 1 - c0 =
// 4 radius^2 it follows exp(-(t / radius)^2) closely: (1 - x / 8)^8 ~ exp(-x).
struct Kernel {
    float cosEdge, invSpan;
    std::vector<float> tileCosReach;  // per tile: below this cosine the tile is out of reach

    Kernel(float radius, const BlurSamples& s)
    {
        cosEdge = std::max(-1.0f, 1.0f - 4.0f * radius * radius);
        invSpan = 1.0f / (1.0f - cosEdge);
        const float reach = std::acos(cosEdge);
        for (const auto& t : s.tiles) {
            const float a = reach + t.angularRadius;
            tileCosReach.push_back(a >= std::numbers::pi_v<float> ? -2.0f : std::cos(a));
        }
    }
};

// The blurred colour in direction d: the kernel- and solid-angle-weighted mean. Lanes are
// summed in a fixed order, so every thread count gives the same bits.
glm::vec3 blurAt(glm::vec3 d, const BlurSamples& s, const Kernel& k)
{
    std::array<float, kLanes> r{}, g{}, b{}, total{};
    for (std::size_t t = 0; t < s.tiles.size(); ++t) {
        const auto& tile = s.tiles[t];
        if (glm::dot(d, tile.axis) < k.tileCosReach[t]) continue;
        for (int i = tile.begin; i < tile.end; i += kLanes)
            for (int j = 0; j < kLanes; ++j) {
                const int n = i + j;
                const float c = d.x * s.x[n] + d.y * s.y[n] + d.z * s.z[n];
                const float u = std::max(0.0f, c - k.cosEdge) * k.invSpan;
                const float u2 = u * u, u4 = u2 * u2;
                const float w = u4 * u4 * s.weight[n];
                r[j] += w * s.r[n], g[j] += w * s.g[n], b[j] += w * s.b[n], total[j] += w;
            }
    }
    glm::vec3 sum(0.0f);
    float weight = 0.0f;
    for (int j = 0; j < kLanes; ++j) sum += glm::vec3(r[j], g[j], b[j]), weight += total[j];
    if (weight > 0.0f) return sum / weight;
    // A radius smaller than a working texel: take the nearest sample instead.
    std::size_t best = 0;
    float bestCos = -2.0f;
    for (std::size_t n = 0; n < s.x.size(); ++n) {
        const float c = d.x * s.x[n] + d.y * s.y[n] + d.z * s.z[n];
        if (s.weight[n] > 0.0f && c > bestCos) best = n, bestCos = c;
    }
    return {s.r[best], s.g[best], s.b[best]};
}

// ---- mask ---------------------------------------------------------------------------

constexpr float kMaskBand = 0.12f;  // half-width of the soft edge, in pattern units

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

Image blurSphereMap(const Image& sphereMap, float radiusRadians, int outputSize, int threads)
{
    if (sphereMap.empty() || outputSize <= 0 || !(radiusRadians > 0.0f))
        throw std::invalid_argument("blurSphereMap: needs an image, a positive radius and a positive size");
    const BlurSamples samples = blurSamples(sphereMap);
    const Kernel kernel(radiusRadians, samples);
    const glm::vec3 back = blurAt({0.0f, 0.0f, -1.0f}, samples, kernel);
    Image out(outputSize, outputSize);
    forEachRow(outputSize, threads > 0 ? threads : defaultThreads(), [&](int y) {
        for (int x = 0; x < outputSize; ++x) {
            const glm::vec2 st((float(x) + 0.5f) / float(outputSize), (float(y) + 0.5f) / float(outputSize));
            storeLinear(out, x, y, insideDisc(st) ? blurAt(sphereMapDirection(st), samples, kernel) : back);
        }
    });
    return out;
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
    // Sharp maps at 512, their rough layers blurred over `radius` radians at 256.
    struct Spec {
        const char* name;
        World (*world)();
        float radius;
    };
    constexpr std::array<Spec, 4> kSpecs{{
        {"lights", lightsWorld, 0.25f},
        {"matte", matteWorld, 0.3f},
        {"silver", silverWorld, 0.2f},
        {"mountain", mountainWorld, 0.25f},
    }};
    std::vector<BakedAsset> assets;
    for (const Spec& spec : kSpecs) {
        Image sharp = bakeSphereMap(spec.world(), 512);
        Image blurred = blurSphereMap(sharp, spec.radius, 256);
        assets.push_back({std::string(spec.name) + ".png", std::move(sharp)});
        assets.push_back({std::string(spec.name) + "-blurred.png", std::move(blurred)});
    }
    assets.push_back({"mask.png", bakeMask(256)});
    return assets;
}

}  // namespace spheremap
