// The baker: worlds land on the texels whose direction they describe, the rim and corners
// carry the -z colour, the rough layer is a lobe over directions (not a blur of the 2D
// image), the mask tiles, and everything is deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>
#include <utility>

#include "bake.hpp"
#include "sphere_map.hpp"

namespace spheremap {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// The sRGB transfer functions, written out again so the test does not trust the baker's.
float encode(float c) { return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }
float decode(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

glm::vec2 texelCentre(int x, int y, int size) { return {(x + 0.5f) / size, (y + 0.5f) / size}; }

glm::vec3 linearAt(const Image& im, int x, int y)
{
    const std::uint8_t* p = im.pixel(x, y);
    return {decode(p[0] / 255.0f), decode(p[1] / 255.0f), decode(p[2] / 255.0f)};
}

// Bilinear in linear light at the point of the map that shows direction d.
glm::vec3 linearAt(const Image& im, glm::vec3 d)
{
    const glm::vec2 p = sphereMapUV(glm::normalize(d)) * float(im.width) - 0.5f;
    const int x = int(std::floor(p.x)), y = int(std::floor(p.y));
    const float fx = p.x - x, fy = p.y - y;
    const auto at = [&](int i, int j) {
        return linearAt(im, std::clamp(i, 0, im.width - 1), std::clamp(j, 0, im.height - 1));
    };
    return glm::mix(glm::mix(at(x, y), at(x + 1, y), fx), glm::mix(at(x, y + 1), at(x + 1, y + 1), fx), fy);
}

// d rotated by `angle` towards the unit vector `towards` (perpendicular to d).
glm::vec3 rotated(glm::vec3 d, glm::vec3 towards, float angle)
{
    return std::cos(angle) * d + std::sin(angle) * towards;
}

// A world dark everywhere except a round light of angular radius `radius` around `centre`.
World spotWorld(glm::vec3 centre, float radius)
{
    centre = glm::normalize(centre);
    return [=](glm::vec3 d) { return glm::vec3(glm::dot(d, centre) > std::cos(radius) ? 1.0f : 0.0f); };
}

// Whether the whole texel (x, y) lies outside the disc.
bool texelOutsideDisc(int x, int y, int size)
{
    const float h = 2.0f / size;
    const float x0 = -1 + x * h, y0 = -1 + y * h;
    const float nx = std::clamp(0.0f, x0, x0 + h), ny = std::clamp(0.0f, y0, y0 + h);
    return nx * nx + ny * ny > 1.0f;
}

TEST(BakeSphereMap, EachTexelShowsItsDirection)
{
    constexpr int size = 32;
    const World world = [](glm::vec3 d) { return d * 0.5f + 0.5f; };
    const Image map = bakeSphereMap(world, size, 1);
    ASSERT_EQ(map.width, size);
    ASSERT_EQ(map.height, size);
    int checked = 0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const glm::vec2 st = texelCentre(x, y, size);
            if (!insideDisc(st)) continue;
            const glm::vec3 d = sphereMapDirection(st);
            const std::uint8_t* p = map.pixel(x, y);
            for (int c = 0; c < 3; ++c) {
                const long expected = std::lround(encode(d[c] * 0.5f + 0.5f) * 255.0f);
                EXPECT_LE(std::abs(long(p[c]) - expected), 1) << x << "," << y << " channel " << c;
            }
            EXPECT_EQ(p[3], 255);
            const glm::vec3 decoded = linearAt(map, x, y) * 2.0f - 1.0f;
            EXPECT_LT(glm::length(decoded - d), 0.03f) << x << "," << y;
            ++checked;
        }
    EXPECT_GT(checked, size * size / 2);
}

TEST(BakeSphereMap, TopIsSkyAndCentreIsBehindTheCamera)
{
    constexpr int size = 32;
    const Image sky = bakeSphereMap([](glm::vec3 d) { return glm::vec3(d.y > 0 ? 1.0f : 0.0f); }, size);
    for (int y = size / 2 + 1; y < size - 2; ++y) {
        EXPECT_EQ(sky.pixel(size / 2, y)[0], 255) << "row " << y << " should see the sky";
        EXPECT_EQ(sky.pixel(size / 2, size - 1 - y)[0], 0) << "row " << size - 1 - y << " should be ground";
    }
    // Bright only within ~25 degrees of +z: the middle of the map, not the +x point or the rim.
    const Image front = bakeSphereMap([](glm::vec3 d) { return glm::vec3(d.z > 0.9f ? 1.0f : 0.0f); }, size);
    EXPECT_EQ(front.pixel(size / 2, size / 2)[0], 255);
    const glm::vec2 plusX = sphereMapUV({1, 0, 0}) * float(size);
    EXPECT_EQ(front.pixel(int(plusX.x), int(plusX.y))[0], 0);
    EXPECT_EQ(front.pixel(0, size / 2)[0], 0);
}

TEST(BakeSphereMap, CornersAndRimHaveTheBackColour)
{
    constexpr int size = 32;
    const World world = [](glm::vec3 d) { return d * 0.5f + 0.5f; };
    const Image map = bakeSphereMap(world, size);
    const std::uint8_t* back = map.pixel(0, 0);  // a corner
    const long expected = std::lround(encode(0.5f) * 255.0f);  // world(0, 0, -1) = (0.5, 0.5, 0)
    EXPECT_EQ(back[0], expected);
    EXPECT_EQ(back[1], expected);
    EXPECT_EQ(back[2], 0);
    int outside = 0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x)
            if (texelOutsideDisc(x, y, size)) {
                ++outside;
                for (int c = 0; c < 4; ++c) EXPECT_EQ(map.pixel(x, y)[c], back[c]) << x << "," << y;
            }
    EXPECT_GT(outside, size * size / 8);
}

TEST(SolidAngle, TexelWeightsSumToFourPi)
{
    for (int size : {16, 64, 128}) {
        double sum = 0;
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) sum += sphereMapTexelSolidAngle(x, y, size);
        EXPECT_NEAR(sum, 4 * std::numbers::pi, 0.01 * 4 * std::numbers::pi) << "size " << size;
    }
    EXPECT_EQ(sphereMapTexelSolidAngle(0, 0, 64), 0.0f);  // a corner: all outside
}

// The weights claim 16 sr per unit of st area everywhere in the disc; check that against
// the mapping itself: the area of a small st square's image on the unit sphere.
TEST(SolidAngle, DensityMatchesTheMapping)
{
    constexpr float h = 2e-4f;
    for (float rho : {0.0f, 0.3f, 0.6f, 0.8f, 0.9f, 0.95f})
        for (float angle : {0.3f, 2.0f, 4.0f}) {
            const glm::vec2 st(0.5f + 0.5f * rho * std::cos(angle), 0.5f + 0.5f * rho * std::sin(angle));
            const glm::vec2 hs(h, 0), ht(0, h);
            const glm::vec3 ds = sphereMapDirection(st + hs) - sphereMapDirection(st - hs);
            const glm::vec3 dt = sphereMapDirection(st + ht) - sphereMapDirection(st - ht);
            const float density = glm::length(glm::cross(ds, dt)) / (4 * h * h);
            EXPECT_NEAR(density, 16.0f, 0.16f) << "rho " << rho << " angle " << angle;
        }
    constexpr int size = 64;
    EXPECT_FLOAT_EQ(sphereMapTexelSolidAngle(size / 2, size / 2, size) * size * size, 16.0f);
}

TEST(RoughLayer, ConstantStaysConstant)
{
    const glm::vec3 colour(0.3f, 0.5f, 0.7f);
    const Image map = bakeSphereMap([&](glm::vec3) { return colour; }, 64);
    for (const Image& rough : {bakeRoughMap([&](glm::vec3) { return colour; }, 14.0f, 64), roughFromSphereMap(map, 14.0f, 64)}) {
        ASSERT_EQ(rough.width, 64);
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x)
                for (int c = 0; c < 4; ++c)
                    ASSERT_NEAR(rough.pixel(x, y)[c], map.pixel(x, y)[c], 1) << x << "," << y << " ch " << c;
    }
}

// A light at +x spreads into the same profile whichever way one leaves it: up, down,
// towards the viewer (the map's centre) or away (its rim, where a 2D blur would be
// squeezed), and falls to exp(-1/2) of its peak at sigma, as the lobe exp((cos a - 1) /
// sigma^2) does. From the world and from its baked sphere map alike.
TEST(RoughLayer, SpreadsOverSigmaAlikeInEveryDirection)
{
    constexpr float sigma = 0.25f;  // radians
    const glm::vec3 light(1, 0, 0);
    const World world = spotWorld(light, 0.05f);
    const Image fromWorld = bakeRoughMap(world, glm::degrees(sigma), 128);
    const Image fromMap = roughFromSphereMap(bakeSphereMap(world, 256), glm::degrees(sigma), 128);
    for (const Image* rough : {&fromWorld, &fromMap}) {
        SCOPED_TRACE(rough == &fromWorld ? "from the world" : "from the sphere map");
        const float peak = linearAt(*rough, light).x;
        ASSERT_GT(peak, 0.01f);
        for (float angle : {0.1f, 0.2f, 0.3f, 0.4f}) {
            const float up = linearAt(*rough, rotated(light, {0, 1, 0}, angle)).x;
            for (glm::vec3 towards : {glm::vec3(0, -1, 0), glm::vec3(0, 0, 1), glm::vec3(0, 0, -1)})
                EXPECT_NEAR(linearAt(*rough, rotated(light, towards, angle)).x, up, 0.03f * peak + 0.001f)
                    << "angle " << angle << " towards " << towards.x << "," << towards.y << "," << towards.z;
        }
        const float atSigma = linearAt(*rough, rotated(light, {0, 1, 0}, sigma)).x / peak;
        EXPECT_GT(atSigma, 0.55f);  // exp(-1/2) = 0.61 for a point light, a little more for a disc
        EXPECT_LT(atSigma, 0.70f);
        EXPECT_LT(linearAt(*rough, rotated(light, {0, 0, -1}, 3 * sigma)).x, 0.02f * peak);
        EXPECT_LT(linearAt(*rough, {0, 0, 1}).x, 0.005f * peak + 0.001f);
    }
}

// A light just behind the object (near -z, off to the +x side) shows as a sliver at the
// right rim. Over directions it is also close to the left rim, two map widths away in 2D.
TEST(RoughLayer, WrapsAcrossTheBack)
{
    constexpr int size = 128;
    const glm::vec3 light = rotated({0, 0, -1}, {1, 0, 0}, 0.35f);
    const Image rough = roughFromSphereMap(bakeSphereMap(spotWorld(light, 0.15f), 256), glm::degrees(0.3f), size);
    const int mid = size / 2;
    ASSERT_TRUE(insideDisc(texelCentre(0, mid, size)));
    ASSERT_TRUE(insideDisc(texelCentre(mid, size - 1, size)));
    const float right = linearAt(rough, size - 1, mid).x;
    const float left = linearAt(rough, 0, mid).x;
    const float top = linearAt(rough, mid, size - 1).x;
    const float bottom = linearAt(rough, mid, 0).x;
    const float plusX = linearAt(rough, glm::vec3(1, 0, 0)).x;  // near the sliver in 2D, far in 3D
    EXPECT_GT(right, 0.02f);
    EXPECT_GT(left, 0.008f);
    EXPECT_GT(left, 10 * plusX + 0.002f);
    EXPECT_GT(top, left);
    EXPECT_NEAR(top, bottom, 0.02f * right + 0.001f);
    EXPECT_GT(linearAt(rough, 0, 0).x, left);  // corners: the rough layer's -z colour
}

// The baked rough layer (from the world) and the one made at load time (from the baked
// sharp map) are the same convolution: for worlds within 0..1, which the 8-bit sharp map
// holds unclipped, they agree within a few levels away from the back direction (the sharp
// map has only its thin rim for that; within ~37 degrees of -z they may differ more).
// (The default worlds' lights and sun go above 1: baked from the world, their rough layers
// keep that energy.)
TEST(RoughLayer, FromTheMapMatchesFromTheWorld)
{
    const World directions = [](glm::vec3 d) { return d * 0.5f + 0.5f; };
    for (const World& world : {directions, matteWorld()}) {
        const Image fromWorld = bakeRoughMap(world, 10.0f, 64);
        const Image fromMap = roughFromSphereMap(bakeSphereMap(world, 256), 10.0f, 64);
        double sum = 0;
        int worst = 0, count = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x)
                for (int c = 0; c < 3; ++c) {
                    if (glm::length(texelCentre(x, y, 64) * 2.0f - 1.0f) > 0.95f) continue;
                    const int d = std::abs(int(fromWorld.pixel(x, y)[c]) - int(fromMap.pixel(x, y)[c]));
                    sum += d, worst = std::max(worst, d), ++count;
                }
        ASSERT_GT(count, 64 * 64);
        EXPECT_LT(sum / count, 0.3);
        EXPECT_LE(worst, 2);
    }
}

TEST(RoughLayer, SameBytesForAnyThreadCount)
{
    const Image one = bakeRoughMap(lightsWorld(), 10.0f, 64, 1);
    EXPECT_EQ(one.rgba, bakeRoughMap(lightsWorld(), 10.0f, 64, 2).rgba);
    EXPECT_EQ(one.rgba, bakeRoughMap(lightsWorld(), 10.0f, 64, 7).rgba);
    EXPECT_EQ(one.rgba, bakeRoughMap(lightsWorld(), 10.0f, 64).rgba);
    const Image map = bakeSphereMap(lightsWorld(), 128);
    const Image fromMap = roughFromSphereMap(map, 10.0f, 64, 1);
    EXPECT_EQ(fromMap.rgba, roughFromSphereMap(map, 10.0f, 64, 3).rgba);
}

TEST(RoughLayer, RefusesNonsense)
{
    EXPECT_THROW(bakeRoughMap(lightsWorld(), 0.0f, 64), std::invalid_argument);
    EXPECT_THROW(bakeRoughMap(lightsWorld(), 10.0f, 0), std::invalid_argument);
    EXPECT_THROW(roughFromSphereMap(Image{}, 10.0f, 64), std::invalid_argument);
}

TEST(BakeMask, TilesAndHasDarkAndBrightRegions)
{
    for (float t = 0; t <= 1; t += 0.01f) {
        EXPECT_NEAR(maskPattern({0, t}), maskPattern({1, t}), 1e-4f) << "v " << t;
        EXPECT_NEAR(maskPattern({t, 0}), maskPattern({t, 1}), 1e-4f) << "u " << t;
    }
    constexpr int size = 256;
    const Image mask = bakeMask(size);
    ASSERT_EQ(mask.width, size);
    int bright = 0, white = 0, black = 0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const std::uint8_t* p = mask.pixel(x, y);
            ASSERT_EQ(p[0], p[1]);
            ASSERT_EQ(p[0], p[2]);
            ASSERT_EQ(p[3], 255);
            bright += p[0] > 127, white += p[0] > 240, black += p[0] < 15;
        }
    EXPECT_GT(bright, size * size * 35 / 100);
    EXPECT_LT(bright, size * size * 65 / 100);
    EXPECT_GT(white, size * size / 5);
    EXPECT_GT(black, size * size / 5);
    // No seam: wrapping from the last column to the first is no bigger a step than between
    // neighbouring columns inside the image (and likewise for rows).
    const auto step = [&](int x0, int y0, int x1, int y1) {
        return std::abs(mask.pixel(x0, y0)[0] - mask.pixel(x1, y1)[0]);
    };
    long seamU = 0, seamV = 0, inner = 0;
    for (int i = 0; i < size; ++i) {
        seamU += step(size - 1, i, 0, i);
        seamV += step(i, size - 1, i, 0);
        inner += step(size / 2, i, size / 2 + 1, i);
    }
    EXPECT_LE(seamU, 3 * inner + size);
    EXPECT_LE(seamV, 3 * inner + size);
}

TEST(Worlds, AreBrightEnoughAndFinite)
{
    const std::pair<const char*, World> worlds[] = {{"lights", lightsWorld()}, {"matte", matteWorld()},
                                                    {"silver", silverWorld()}, {"mountain", mountainWorld()},
                                                    {"fallback", fallbackWorld()}};
    for (const auto& [name, world] : worlds) {
        float sum = 0, least = 1e9f;
        int n = 0;
        for (float a = 0; a < kPi; a += 0.05f)
            for (float b = 0; b < 2 * kPi; b += 0.05f, ++n) {
                const glm::vec3 d(std::sin(a) * std::cos(b), std::cos(a), std::sin(a) * std::sin(b));
                const glm::vec3 c = world(d);
                for (int i = 0; i < 3; ++i) ASSERT_TRUE(std::isfinite(c[i]) && c[i] >= 0) << name;
                const float luma = 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
                sum += luma, least = std::min(least, luma);
            }
        EXPECT_GT(sum / n, 0.04f) << name << " is too dark on average";
        if (std::string(name) == "fallback") {
            EXPECT_GT(least, 0.1f) << "the fallback must never be black";
        }
    }
}

TEST(Determinism, BakingTwiceGivesTheSameBytes)
{
    for (const World& world : {lightsWorld(), matteWorld(), silverWorld(), mountainWorld(), fallbackWorld()})
        EXPECT_EQ(bakeSphereMap(world, 64).rgba, bakeSphereMap(world, 64).rgba);
    EXPECT_EQ(bakeMask(64).rgba, bakeMask(64).rgba);
}

TEST(DefaultAssets, NamesSizesAndOrder)
{
    const std::vector<BakedAsset> assets = bakeDefaultAssets();
    const std::pair<const char*, int> expected[] = {
        {"lights.png", 512}, {"lights-blurred.png", 256}, {"matte.png", 512},
        {"matte-blurred.png", 256}, {"silver.png", 512}, {"silver-blurred.png", 256},
        {"mountain.png", 512}, {"mountain-blurred.png", 256}, {"mask.png", 256}};
    ASSERT_EQ(assets.size(), std::size(expected));
    for (std::size_t i = 0; i < assets.size(); ++i) {
        EXPECT_EQ(assets[i].fileName, expected[i].first);
        EXPECT_EQ(assets[i].image.width, expected[i].second) << assets[i].fileName;
        EXPECT_EQ(assets[i].image.height, expected[i].second) << assets[i].fileName;
    }
    // The rough mountain keeps its sky above its ground: bluer and brighter at the top.
    const Image& rough = assets[7].image;
    const glm::vec3 sky = linearAt(rough, 128, 200), ground = linearAt(rough, 128, 56);
    EXPECT_GT(sky.b, 2 * ground.b);
    EXPECT_GT(sky.b, sky.r);
    EXPECT_GT(ground.g, ground.b);
}

}  // namespace
}  // namespace spheremap
