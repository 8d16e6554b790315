// Worlds (app/worlds.cpp) baked into sphere maps, the blur over directions and the
// roughness mask. Everything is a pure function of its arguments: the same bytes on every run.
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

#include "parallel_rows.hpp"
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

int defaultThreads() { return std::clamp(int(std::thread::hardware_concurrency()), 2, 8); }

float angleBetween(glm::vec3 a, glm::vec3 b) { return std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f)); }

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
