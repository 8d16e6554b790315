// Environments to sphere maps: the sharp layer by footprint integration, the rough layer
// by a lobe convolution on a small cube, exposure and the tone curve.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <thread>

#include "bake.hpp"
#include "convert.hpp"
#include "parallel_rows.hpp"
#include "sphere_map.hpp"

namespace spheremap {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// A sphere-map texel of side h (in disc units, x = 2s - 1) at distance rho from the centre
// spans 2h / c radians radially and 2h c tangentially, c = sqrt(1 - rho^2) (the map is
// equal-area: the product is constant). Its footprint is covered by kTangentialTaps x
// ceil(kTangentialTaps / c^2) taps along those axes (at most maxRadial), each filtered over
// the spacing between taps; taps outside the disc take the rim's colour, `back`.
constexpr int kTangentialTaps = 1;

template <class Sample>
LinearMap renderByFootprint(int size, int threads, int maxRadial, glm::vec3 back, const Sample& sample)
{
    LinearMap map;
    map.size = size;
    map.texels.assign(std::size_t(size) * size, back);
    const float h = 2.0f / float(size);
    forEachRow(size, threads, [&](int y) {
        for (int x = 0; x < size; ++x) {
            const glm::vec2 p(-1.0f + (float(x) + 0.5f) * h, -1.0f + (float(y) + 0.5f) * h);
            const float rho = glm::length(p);
            if (rho - 0.7072f * h >= 1.0f) continue;  // wholly outside the disc
            const float c2 = std::max(1.0f - rho * rho, h);
            const int radial = std::clamp(int(std::ceil(float(kTangentialTaps) / c2)), kTangentialTaps, maxRadial);
            const float c = std::sqrt(c2);
            const float angle = std::max(2.0f * h * c / kTangentialTaps, 2.0f * h / (c * float(radial)));
            const glm::vec2 er = rho > 1e-6f ? p / rho : glm::vec2(1.0f, 0.0f), et(-er.y, er.x);
            glm::vec3 sum(0.0f);
            for (int i = 0; i < radial; ++i)
                for (int j = 0; j < kTangentialTaps; ++j) {
                    const glm::vec2 q = p + h * ((float(i) + 0.5f) / float(radial) - 0.5f) * er +
                                        h * ((float(j) + 0.5f) / kTangentialTaps - 0.5f) * et;
                    const glm::vec2 st = 0.5f * (q + 1.0f);
                    sum += insideDisc(st) ? sample(sphereMapDirection(st), angle) : back;
                }
            map.at(x, y) = sum / float(radial * kTangentialTaps);
        }
    });
    return map;
}

// The lobe, unnormalised: exp((cos a - 1) / sigma^2), ~ exp(-a^2 / (2 sigma^2)) for small a
// (a von Mises-Fisher lobe). Weights below kLobeCut are dropped.
constexpr float kLobeCut = 1e-4f;

// The environment on a small cube (faces of `side` plus a one-texel border, so bilinear
// lookups never cross a face edge), then convolved with the lobe over the inner texels.
class ConvolvedCube {
public:
    ConvolvedCube(const Environment& world, float sigma, int threads)
    {
        // Texels of about sigma / 3 (2 / side radians at a face's centre): the lobe is
        // smooth at that spacing. Box-filtered sources and bilinear lookups widen it by
        // about texel^2 / 12 + texel^2 / 6 in variance, taken off the lobe used here.
        side_ = std::clamp(int(std::ceil(6.0f / sigma)), 8, 128);
        const float texel = 2.0f / float(side_);
        sigma = std::sqrt(std::max(sigma * sigma - 0.25f * texel * texel, 0.25f * sigma * sigma));
        const int b = side_ + 2;
        std::vector<glm::vec3> dirs(std::size_t(6) * b * b);
        for (int f = 0; f < 6; ++f)
            for (int y = 0; y < b; ++y)
                for (int x = 0; x < b; ++x) dirs[index(f, x, y)] = direction(f, x, y);
        // Sources: the inner texels, with their solid angles (2/F)^2 / (1 + a^2 + b^2)^(3/2),
        // in 8x8 tiles with a bounding cone each so that tiles out of the lobe's reach are skipped.
        struct Tile {
            glm::vec3 axis;
            float cosReach;
            int begin, end;
        };
        std::vector<glm::vec3> srcDir, srcRadiance;
        std::vector<float> srcWeight;
        std::vector<Tile> tiles;
        const float reach = std::acos(std::max(-1.0f, 1.0f + sigma * sigma * std::log(kLobeCut)));
        const float texelAngle = texel;
        for (int f = 0; f < 6; ++f)
            for (int ty = 1; ty <= side_; ty += 8)
                for (int tx = 1; tx <= side_; tx += 8) {
                    Tile tile{glm::vec3(0.0f), -2.0f, int(srcDir.size()), 0};
                    for (int y = ty; y < std::min(ty + 8, side_ + 1); ++y)
                        for (int x = tx; x < std::min(tx + 8, side_ + 1); ++x) {
                            const glm::vec3 d = dirs[index(f, x, y)];
                            const float a = (2.0f * float(x) - 1.0f) / float(side_) - 1.0f;
                            const float bb = (2.0f * float(y) - 1.0f) / float(side_) - 1.0f;
                            srcDir.push_back(d);
                            srcWeight.push_back(texelAngle * texelAngle / std::pow(1.0f + a * a + bb * bb, 1.5f));
                            tile.axis += d;
                        }
                    tile.end = int(srcDir.size());
                    tile.axis = glm::normalize(tile.axis);
                    float radius = 0.0f;
                    for (int i = tile.begin; i < tile.end; ++i)
                        radius = std::max(radius, std::acos(std::clamp(glm::dot(tile.axis, srcDir[std::size_t(i)]), -1.0f, 1.0f)));
                    tile.cosReach = reach + radius >= kPi ? -2.0f : std::cos(reach + radius);
                    tiles.push_back(tile);
                }
        srcRadiance.resize(srcDir.size());
        forEachRow(int(srcDir.size()), threads, [&](int i) {
            srcRadiance[std::size_t(i)] = world.radiance(srcDir[std::size_t(i)], texelAngle);
        });
        const float invSigma2 = 1.0f / (sigma * sigma);
        texels_.resize(dirs.size());
        forEachRow(int(dirs.size()), threads, [&](int o) {
            const glm::vec3 d = dirs[std::size_t(o)];
            glm::vec3 sum(0.0f);
            float total = 0.0f;
            for (const Tile& tile : tiles) {
                if (glm::dot(d, tile.axis) < tile.cosReach) continue;
                for (int i = tile.begin; i < tile.end; ++i) {
                    const float w = std::exp((glm::dot(d, srcDir[std::size_t(i)]) - 1.0f) * invSigma2);
                    if (w < kLobeCut) continue;
                    sum += (w * srcWeight[std::size_t(i)]) * srcRadiance[std::size_t(i)];
                    total += w * srcWeight[std::size_t(i)];
                }
            }
            texels_[std::size_t(o)] = sum / total;  // the nearest source always counts: total > 0
        });
    }

    glm::vec3 radiance(glm::vec3 d) const
    {
        const FaceTexel t = cubeFaceTexel(d);
        const float fx = t.st.x * float(side_) + 0.5f, fy = t.st.y * float(side_) + 0.5f;
        const int x0 = std::min(int(fx), side_), y0 = std::min(int(fy), side_);
        const float wx = fx - float(x0), wy = fy - float(y0);
        const auto at = [&](int x, int y) { return texels_[index(t.face, x, y)]; };
        return glm::mix(glm::mix(at(x0, y0), at(x0 + 1, y0), wx), glm::mix(at(x0, y0 + 1), at(x0 + 1, y0 + 1), wx), wy);
    }

private:
    std::size_t index(int f, int x, int y) const
    {
        const int b = side_ + 2;
        return (std::size_t(f) * b + std::size_t(y)) * b + std::size_t(x);
    }
    // Bordered texel (x, y) of face f: centre at st = (x - 1/2) / side (t down the file).
    glm::vec3 direction(int f, int x, int y) const
    {
        return cubeFaceDirection(f, {(float(x) - 0.5f) / float(side_), (float(y) - 0.5f) / float(side_)});
    }

    int side_ = 0;
    std::vector<glm::vec3> texels_;
};

double luminance(glm::vec3 c) { return 0.2126 * double(c.r) + 0.7152 * double(c.g) + 0.0722 * double(c.b); }

}  // namespace

glm::vec3 worldDirection(glm::vec3 r, float yawDegrees, float pitchDegrees)
{
    const float yaw = glm::radians(yawDegrees), pitch = glm::radians(pitchDegrees);
    // Pitch turns +z towards +y, then yaw turns +z towards -x (the observer's right).
    const glm::vec3 v(r.x, r.y * std::cos(pitch) + r.z * std::sin(pitch), -r.y * std::sin(pitch) + r.z * std::cos(pitch));
    return {v.x * std::cos(yaw) - v.z * std::sin(yaw), v.y, v.x * std::sin(yaw) + v.z * std::cos(yaw)};
}

LinearMap renderSharpMap(const Environment& world, const ConvertOptions& o)
{
    const auto toWorld = [&](glm::vec3 r) { return worldDirection(r, o.yawDegrees, o.pitchDegrees); };
    const glm::vec3 back = world.radiance(toWorld({0.0f, 0.0f, -1.0f}), 4.0f / float(o.size));
    return renderByFootprint(o.size, o.threads, 32, back,
                             [&](glm::vec3 r, float angle) { return world.radiance(toWorld(r), angle); });
}

LinearMap renderRoughMap(const Environment& world, const ConvertOptions& o)
{
    const ConvolvedCube cube(world, glm::radians(std::max(o.roughnessDegrees, 0.5f)), o.threads);
    const auto toWorld = [&](glm::vec3 r) { return worldDirection(r, o.yawDegrees, o.pitchDegrees); };
    const glm::vec3 back = cube.radiance(toWorld({0.0f, 0.0f, -1.0f}));
    // The convolved cube is smooth: a few taps across the rim's slivers are enough.
    return renderByFootprint(o.size, o.threads, 8, back, [&](glm::vec3 r, float) { return cube.radiance(toWorld(r)); });
}

LinearMap convolveBruteForce(const LinearMap& map, float roughnessDegrees, int outputSize)
{
    const float sigma = glm::radians(roughnessDegrees);
    std::vector<glm::vec3> dirs, radiance;
    std::vector<float> weights;
    for (int y = 0; y < map.size; ++y)
        for (int x = 0; x < map.size; ++x) {
            const glm::vec2 st((float(x) + 0.5f) / float(map.size), (float(y) + 0.5f) / float(map.size));
            const float w = sphereMapTexelSolidAngle(x, y, map.size);
            if (w <= 0.0f || !insideDisc(st)) continue;
            dirs.push_back(sphereMapDirection(st)), radiance.push_back(map.at(x, y)), weights.push_back(w);
        }
    const auto at = [&](glm::vec3 d) {
        glm::vec3 sum(0.0f);
        float total = 0.0f;
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            const float w = std::exp((glm::dot(d, dirs[i]) - 1.0f) / (sigma * sigma)) * weights[i];
            sum += w * radiance[i], total += w;
        }
        return sum / total;
    };
    LinearMap out;
    out.size = outputSize;
    out.texels.assign(std::size_t(outputSize) * outputSize, at({0.0f, 0.0f, -1.0f}));
    forEachRow(outputSize, 0, [&](int y) {
        for (int x = 0; x < outputSize; ++x) {
            const glm::vec2 st((float(x) + 0.5f) / float(outputSize), (float(y) + 0.5f) / float(outputSize));
            if (insideDisc(st)) out.at(x, y) = at(sphereMapDirection(st));
        }
    });
    return out;
}

float autoExposureEV(const LinearMap& sharp)
{
    // Texels inside the disc all span the same solid angle: a plain mean is the weighted one.
    // In double, each term at most ln(3.4e38) = 89: the sum cannot overflow.
    double sum = 0.0;
    long count = 0;
    for (int y = 0; y < sharp.size; ++y)
        for (int x = 0; x < sharp.size; ++x) {
            const glm::vec2 st((float(x) + 0.5f) / float(sharp.size), (float(y) + 0.5f) / float(sharp.size));
            const double lum = luminance(sharp.at(x, y));
            if (!insideDisc(st) || !std::isfinite(lum)) continue;
            sum += std::log(1e-4 + std::max(lum, 0.0));
            ++count;
        }
    if (count == 0) return 0.0f;
    const double ev = std::log2(0.18 / std::exp(sum / double(count)));  // the mean is at most 89: exp is finite
    return float(std::clamp(ev, -double(kMaxExposureEV), double(kMaxExposureEV)));
}

float encodeSrgb(float linear)
{
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float toneCurve(float x)
{
    // Written so NaN is 0; from 8 on the curve is 1 (x(2.51x...) would overflow near 1e19).
    if (!(x > 0.0f)) return 0.0f;
    if (x >= 8.0f) return 1.0f;
    return std::clamp(x * (2.51f * x + 0.03f) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
}

Image encodeMap(const LinearMap& map, bool hdr, float exposureEV)
{
    const float scale = std::exp2(exposureEV);
    Image image(map.size, map.size);
    forEachRow(map.size, 0, [&](int y) {  // ~75 ms of one core per 1024^2 map
        for (int x = 0; x < map.size; ++x) {
            const glm::vec3 c = map.at(x, y);
            std::uint8_t* p = image.pixel(x, y);
            for (int k = 0; k < 3; ++k)
                p[k] = std::uint8_t(std::lround(255.0f * encodeSrgb(hdr ? toneCurve(c[k] * scale) : c[k])));
            p[3] = 255;
        }
    });
    return image;
}

long sanitizeHdr(FloatImage& image)
{
    long replaced = 0;
    for (std::size_t i = 0; i < image.rgb.size(); i += 3) {
        float* p = &image.rgb[i];
        if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) && p[0] >= 0.0f && p[1] >= 0.0f && p[2] >= 0.0f) {
            for (int k = 0; k < 3; ++k) p[k] = std::min(p[k], kMaxRadiance);
            continue;
        }
        p[0] = p[1] = p[2] = 0.0f;
        ++replaced;
    }
    return replaced;
}

void decodeSrgb(FloatImage& image)
{
    for (float& v : image.rgb) {
        const float c = std::clamp(v, 0.0f, 1.0f);
        v = c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
    }
}

}  // namespace spheremap
