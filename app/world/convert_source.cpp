// Inputs of `spheremap convert` as environments: direction -> radiance, filtered over a
// footprint through a mip pyramid of the input (convert.hpp has the direction conventions).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include "convert.hpp"
#include "errors.hpp"
#include "parallel_rows.hpp"
#include "sphere_map.hpp"

namespace spheremap {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// One level down: each texel the mean of (up to) 2x2 of the level above.
FloatImage halve(const FloatImage& image)
{
    FloatImage out;
    out.width = std::max(1, (image.width + 1) / 2);
    out.height = std::max(1, (image.height + 1) / 2);
    out.hdr = image.hdr;
    out.rgb.resize(std::size_t(out.width) * out.height * 3);
    // Rows side by side: halving a 4096x2048 base is ~150 ms of one core.
    forEachRow(out.height, 0, [&](int y) {
        for (int x = 0; x < out.width; ++x) {
            const int x0 = std::min(2 * x, image.width - 1), x1 = std::min(2 * x + 1, image.width - 1);
            const int y0 = std::min(2 * y, image.height - 1), y1 = std::min(2 * y + 1, image.height - 1);
            const glm::vec3 mean = 0.25f * (image.at(x0, y0) + image.at(x1, y0) + image.at(x0, y1) + image.at(x1, y1));
            float* p = &out.rgb[(std::size_t(y) * out.width + x) * 3];
            p[0] = mean.r, p[1] = mean.g, p[2] = mean.b;
        }
    });
    return out;
}

}  // namespace

Pyramid::Pyramid(FloatImage base)
{
    if (base.empty()) throw std::invalid_argument("Pyramid: empty image");
    levels_.push_back(std::move(base));
    while (levels_.back().width > 1 || levels_.back().height > 1) levels_.push_back(halve(levels_.back()));
}

glm::vec3 Pyramid::bilinear(const FloatImage& level, float u, float v, bool wrapU) const
{
    const float fx = u * float(level.width) - 0.5f, fy = std::clamp(v * float(level.height) - 0.5f, 0.0f, float(level.height - 1));
    const int y0 = int(fy), y1 = std::min(y0 + 1, level.height - 1);
    const float wy = fy - float(y0);
    int x0, x1;
    float wx;
    if (wrapU) {
        const float fl = std::floor(fx);
        wx = fx - fl;
        x0 = int(fl) % level.width;
        if (x0 < 0) x0 += level.width;
        x1 = (x0 + 1) % level.width;
    } else {
        const float c = std::clamp(fx, 0.0f, float(level.width - 1));
        x0 = int(c), x1 = std::min(x0 + 1, level.width - 1), wx = c - float(x0);
    }
    return glm::mix(glm::mix(level.at(x0, y0), level.at(x1, y0), wx), glm::mix(level.at(x0, y1), level.at(x1, y1), wx), wy);
}

glm::vec3 Pyramid::sample(float u, float v, float lod, bool wrapU) const
{
    const float top = float(levels_.size() - 1);
    lod = std::clamp(lod, 0.0f, top);
    const int l0 = int(lod);
    const float f = lod - float(l0);
    const glm::vec3 a = bilinear(levels_[l0], u, v, wrapU);
    if (f <= 0.0f || l0 + 1 >= int(levels_.size())) return a;
    return glm::mix(a, bilinear(levels_[l0 + 1], u, v, wrapU), f);
}

// ---- direction conventions ------------------------------------------------------------

glm::vec2 equirectUV(glm::vec3 d)
{
    const float lon = std::atan2(-d.x, d.z);
    const float lat = std::asin(std::clamp(d.y, -1.0f, 1.0f));
    return {0.5f + lon / (2.0f * kPi), 0.5f + lat / kPi};
}

glm::vec3 equirectDirection(glm::vec2 uv)
{
    const float lon = (uv.x - 0.5f) * 2.0f * kPi, lat = (uv.y - 0.5f) * kPi;
    return {-std::sin(lon) * std::cos(lat), std::sin(lat), std::cos(lon) * std::cos(lat)};
}

FaceTexel cubeFaceTexel(glm::vec3 d)
{
    const glm::vec3 q(-d.x, d.y, d.z);  // cube space (convert.hpp)
    const glm::vec3 a = glm::abs(q);
    int face;
    float sc, tc, ma;
    if (a.x >= a.y && a.x >= a.z) {
        face = q.x > 0 ? 0 : 1, ma = a.x, sc = q.x > 0 ? -q.z : q.z, tc = -q.y;
    } else if (a.y >= a.z) {
        face = q.y > 0 ? 2 : 3, ma = a.y, sc = q.x, tc = q.y > 0 ? q.z : -q.z;
    } else {
        face = q.z > 0 ? 4 : 5, ma = a.z, sc = q.z > 0 ? q.x : -q.x, tc = -q.y;
    }
    return {face, {0.5f * (sc / ma + 1.0f), 0.5f * (tc / ma + 1.0f)}};
}

glm::vec3 cubeFaceDirection(int face, glm::vec2 st)
{
    const float sc = 2.0f * st.x - 1.0f, tc = 2.0f * st.y - 1.0f;
    glm::vec3 q;
    switch (face) {
    case 0: q = {1.0f, -tc, -sc}; break;
    case 1: q = {-1.0f, -tc, sc}; break;
    case 2: q = {sc, 1.0f, tc}; break;
    case 3: q = {sc, -1.0f, -tc}; break;
    case 4: q = {sc, -tc, 1.0f}; break;
    default: q = {-sc, -tc, -1.0f}; break;
    }
    q = glm::normalize(q);
    return {-q.x, q.y, q.z};
}

// ---- environments ---------------------------------------------------------------------

namespace {

class EquirectEnvironment final : public Environment {
public:
    explicit EquirectEnvironment(FloatImage image) : pyramid_(std::move(image)) {}

    // Rows are evenly spaced in latitude, columns in longitude: a footprint `angle` across
    // covers angle / (pi / h) rows, but 1 / cos(latitude) times as many columns. Up to
    // kMaxTaps taps spread along the row cover that; the level covers what they do not.
    glm::vec3 radiance(glm::vec3 d, float angle) const override
    {
        constexpr int kMaxTaps = 16;
        const glm::vec2 uv = equirectUV(d);
        const float rowAngle = kPi / float(pyramid_.height());
        const float cosLat = std::sqrt(std::max(0.0f, 1.0f - d.y * d.y));
        const float spanU = std::min(1.0f, angle / (2.0f * kPi * std::max(cosLat, 1e-6f)));
        const float columns = spanU * float(pyramid_.width());
        const float rowsAcross = angle / rowAngle;
        const int taps = std::clamp(int(std::ceil(columns / std::max(rowsAcross, 1.0f))), 1, kMaxTaps);
        const float lod = std::log2(std::max({rowsAcross, columns / float(taps), 1.0f}));
        if (taps == 1) return pyramid_.sample(uv.x, uv.y, lod, true);
        glm::vec3 sum(0.0f);
        for (int i = 0; i < taps; ++i)
            sum += pyramid_.sample(uv.x + spanU * ((float(i) + 0.5f) / float(taps) - 0.5f), uv.y, lod, true);
        return sum / float(taps);
    }

private:
    Pyramid pyramid_;
};

class CubeEnvironment final : public Environment {
public:
    explicit CubeEnvironment(std::array<FloatImage, 6> faces)
    {
        for (auto& face : faces) faces_.emplace_back(std::move(face));
    }

    // A face texel at (a, b) in [-1,1]^2 spans about (2 / F) / (1 + a^2 + b^2)^(3/4) radians.
    glm::vec3 radiance(glm::vec3 d, float angle) const override
    {
        const FaceTexel texel = cubeFaceTexel(d);
        const Pyramid& face = faces_[std::size_t(texel.face)];
        const float a = 2.0f * texel.st.x - 1.0f, b = 2.0f * texel.st.y - 1.0f;
        const float texelAngle = 2.0f / float(face.width()) / std::pow(1.0f + a * a + b * b, 0.75f);
        // Pyramid rows are bottom-up; face t = 0 is the top row of the file.
        return face.sample(texel.st.x, 1.0f - texel.st.y, std::log2(std::max(angle / texelAngle, 1.0f)), false);
    }

private:
    std::vector<Pyramid> faces_;
};

class MirrorBallEnvironment final : public Environment {
public:
    MirrorBallEnvironment(const FloatImage& photo, BallCircle circle, float distance)
        : pyramid_(photo), circle_(circle), distance_(distance)
    {
    }

    // The ball is a sphere map of radius R pixels: 16 sr per unit of st area, so a pixel
    // spans about 2 / R radians (more along the rim, where the photo has little to give).
    glm::vec3 radiance(glm::vec3 d, float angle) const override
    {
        const glm::vec2 p = ballPoint(d);  // in the circle, x right, y up, radius 1
        const float px = circle_.centre.x + p.x * circle_.radius;
        const float pyDown = circle_.centre.y - p.y * circle_.radius;
        const float lod = std::log2(std::max(angle * circle_.radius / 2.0f, 1.0f));
        return pyramid_.sample(px / float(pyramid_.width()), 1.0f - pyDown / float(pyramid_.height()), lod, false);
    }

private:
    // Where in the ball's circle direction d is seen. Orthographic: at the normal halfway
    // between d and the view ray, sphereMapUV(d). Perspective (camera at (0, 0, D), unit
    // ball): the normal n reflects the camera's ray v = normalize(n - camera) into d, so
    // n = normalize(d - v); a few fixed-point steps from the orthographic normal find it
    // (they converge fast for D of a few radii and more). Its picture is the pinhole
    // projection, scaled so the silhouette (tan = 1 / sqrt(D^2 - 1)) is the circle.
    glm::vec2 ballPoint(glm::vec3 d) const
    {
        if (distance_ <= 0.0f) return 2.0f * sphereMapUV(d) - 1.0f;
        const glm::vec3 camera(0.0f, 0.0f, distance_);
        const glm::vec3 halfway = d + glm::vec3(0.0f, 0.0f, 1.0f);
        glm::vec3 n = glm::length(halfway) > 1e-6f ? glm::normalize(halfway) : glm::vec3(1.0f, 0.0f, 0.0f);
        for (int i = 0; i < 12; ++i) {
            const glm::vec3 towards = d - glm::normalize(n - camera);
            const float len = glm::length(towards);
            if (len < 1e-6f) break;  // d straight back along the ray: the rim, as it stands
            n = towards / len;
        }
        const glm::vec3 q = n - camera;
        const float tanSilhouette = 1.0f / std::sqrt(distance_ * distance_ - 1.0f);
        glm::vec2 p = glm::vec2(q.x, q.y) / (-q.z * tanSilhouette);
        // Directions in the cone hidden behind the ball land past the silhouette: its edge.
        const float r = glm::length(p);
        return r > 1.0f ? p / r : p;
    }
    Pyramid pyramid_;
    BallCircle circle_;
    float distance_;
};

// Copies the square of side `side` whose top-left pixel is (left, top) (top from the top
// of the file), turned by 180 degrees when `turned`.
FloatImage cutFace(const FloatImage& image, int left, int top, int side, bool turned)
{
    FloatImage face;
    face.width = face.height = side;
    face.hdr = image.hdr;
    face.rgb.resize(std::size_t(side) * side * 3);
    for (int y = 0; y < side; ++y)          // face rows bottom-up, as FloatImage keeps them
        for (int x = 0; x < side; ++x) {
            const int cx = turned ? side - 1 - x : x, cyDown = turned ? y : side - 1 - y;
            const int sx = left + cx, sy = image.height - 1 - (top + cyDown);
            const glm::vec3 c = image.at(sx, sy);
            float* p = &face.rgb[(std::size_t(y) * side + x) * 3];
            p[0] = c.r, p[1] = c.g, p[2] = c.b;
        }
    return face;
}

}  // namespace

std::unique_ptr<Environment> equirectEnvironment(FloatImage image)
{
    return std::make_unique<EquirectEnvironment>(std::move(image));
}

std::unique_ptr<Environment> cubeEnvironment(std::array<FloatImage, 6> faces)
{
    return std::make_unique<CubeEnvironment>(std::move(faces));
}

std::unique_ptr<Environment> mirrorBallEnvironment(const FloatImage& photo, BallCircle circle, float distance)
{
    return std::make_unique<MirrorBallEnvironment>(photo, circle, distance);
}

std::array<FloatImage, 6> facesFromLayout(const FloatImage& image, PanoramaLayout layout)
{
    struct Cell {
        int col, row;
        bool turned;
    };
    std::array<Cell, 6> cells{};  // in kFaceNames order: +X, -X, +Y, -Y, +Z, -Z
    int across = 0, down = 0;
    switch (layout) {
    case PanoramaLayout::CrossHorizontal:  //    +Y / -X +Z +X -Z / -Y
        across = 4, down = 3, cells = {{{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {3, 1, false}}};
        break;
    case PanoramaLayout::CrossVertical:  // +Y / -X +Z +X / -Y / -Z turned 180 degrees
        across = 3, down = 4, cells = {{{2, 1, false}, {0, 1, false}, {1, 0, false}, {1, 2, false}, {1, 1, false}, {1, 3, true}}};
        break;
    case PanoramaLayout::StripHorizontal:
        across = 6, down = 1;
        for (int i = 0; i < 6; ++i) cells[std::size_t(i)] = {i, 0, false};
        break;
    case PanoramaLayout::StripVertical:
        across = 1, down = 6;
        for (int i = 0; i < 6; ++i) cells[std::size_t(i)] = {0, i, false};
        break;
    default: throw std::invalid_argument("facesFromLayout: not a cross or a strip");
    }
    // A picture a pixel or two off its shape (layoutFits: a resize rounded its sides) has
    // cells of a fractional side: each starts where that puts it, rounded, and all are of
    // the whole side that fits both ways, so none reaches outside the picture (start at
    // most (n-1)/n of the side plus a half, plus at most 1/n of it). An exact shape is cut
    // at multiples of its side, as it always was.
    const int side = std::min(image.width / across, image.height / down);
    if (side < 1) throw std::invalid_argument("facesFromLayout: the picture is smaller than the layout's cells");
    const auto start = [](int cell, int length, int cells) { return int((std::int64_t(2 * cell) * length + cells) / (2 * cells)); };
    std::array<FloatImage, 6> faces;
    for (std::size_t i = 0; i < 6; ++i)
        faces[i] = cutFace(image, start(cells[i].col, image.width, across), start(cells[i].row, image.height, down), side,
                           cells[i].turned);
    return faces;
}

std::string layoutName(PanoramaLayout layout)
{
    switch (layout) {
    case PanoramaLayout::Equirect: return "equirectangular";
    case PanoramaLayout::CrossHorizontal: return "cube cross 4:3";
    case PanoramaLayout::CrossVertical: return "cube cross 3:4";
    case PanoramaLayout::StripHorizontal: return "cube strip 6:1";
    case PanoramaLayout::StripVertical: return "cube strip 1:6";
    case PanoramaLayout::Faces: return "six cube faces";
    case PanoramaLayout::MirrorBall: return "mirror ball";
    case PanoramaLayout::Cross: return "cube cross";
    case PanoramaLayout::Strip: return "cube strip";
    default: return "auto";
    }
}

std::string layoutAspect(PanoramaLayout layout)
{
    switch (layout) {
    case PanoramaLayout::Equirect: return "2:1";
    case PanoramaLayout::CrossHorizontal: return "4:3";
    case PanoramaLayout::CrossVertical: return "3:4";
    case PanoramaLayout::StripHorizontal: return "6:1";
    case PanoramaLayout::StripVertical: return "1:6";
    case PanoramaLayout::MirrorBall: return "1:1";
    case PanoramaLayout::Cross: return "4:3 or 3:4";
    case PanoramaLayout::Strip: return "6:1 or 1:6";
    default: return "any shape";
    }
}

namespace {

// The single-picture layouts, in the order a shape is tried, with their cells across and
// down and how far (a share of the cell side, at least a pixel) the two sides may differ.
struct Shape {
    PanoramaLayout layout;
    int across, down;
    double slack;
};
constexpr std::array<Shape, 6> kShapeRules{{
    {PanoramaLayout::Equirect, 2, 1, 0.01},
    {PanoramaLayout::CrossHorizontal, 4, 3, 0.01},
    {PanoramaLayout::CrossVertical, 3, 4, 0.01},
    {PanoramaLayout::StripHorizontal, 6, 1, 0.01},
    {PanoramaLayout::StripVertical, 1, 6, 0.01},
    {PanoramaLayout::MirrorBall, 1, 1, 0.02},  // cropped to the ball by hand
}};

}  // namespace

bool layoutFits(PanoramaLayout layout, int width, int height)
{
    if (layout == PanoramaLayout::Cross)
        return layoutFits(PanoramaLayout::CrossHorizontal, width, height) || layoutFits(PanoramaLayout::CrossVertical, width, height);
    if (layout == PanoramaLayout::Strip)
        return layoutFits(PanoramaLayout::StripHorizontal, width, height) || layoutFits(PanoramaLayout::StripVertical, width, height);
    for (const Shape& rule : kShapeRules) {
        if (rule.layout != layout) continue;
        if (width < rule.across || height < rule.down) return false;  // not one pixel a cell
        const double across = double(width) / rule.across, down = double(height) / rule.down;
        return std::abs(across - down) <= std::max(1.0, rule.slack * std::max(across, down));
    }
    return false;
}

PanoramaLayout layoutFromShape(int width, int height)
{
    for (const Shape& rule : kShapeRules)
        if (layoutFits(rule.layout, width, height)) return rule.layout;
    return PanoramaLayout::Auto;
}

}  // namespace spheremap
