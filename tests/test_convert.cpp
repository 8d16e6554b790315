// spheremap convert's conventions: every input layout, its colours encoding their own
// direction, lands texel by texel where app/world/sphere_map.hpp's formula and its inverse say.
#include <gtest/gtest.h>

#include <cmath>

#include "convert_inputs.hpp"
#include "sphere_map.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

constexpr int kSize = 64;

// Largest distance, in output texels, between each texel inside radius `within` and the
// place sphereMapUV puts the (world -> eye) direction its colour encodes.
float worstTexelError(const LinearMap& map, float within, float yaw = 0.0f, float pitch = 0.0f)
{
    float worst = 0.0f;
    for (int y = 0; y < map.size; ++y)
        for (int x = 0; x < map.size; ++x) {
            const glm::vec2 st((float(x) + 0.5f) / float(map.size), (float(y) + 0.5f) / float(map.size));
            if (glm::length(2.0f * st - 1.0f) > within) continue;
            const glm::vec3 world = colourDirection(map.at(x, y));
            // Back to eye space: the inverse of worldDirection is its transpose.
            const glm::vec3 ex = worldDirection({1, 0, 0}, yaw, pitch), ey = worldDirection({0, 1, 0}, yaw, pitch),
                            ez = worldDirection({0, 0, 1}, yaw, pitch);
            const glm::vec3 eye(glm::dot(world, ex), glm::dot(world, ey), glm::dot(world, ez));
            worst = std::max(worst, glm::length(sphereMapUV(eye) - st) * float(map.size));
        }
    return worst;
}

ConvertOptions small()
{
    ConvertOptions o;
    o.size = kSize;
    o.threads = 2;
    return o;
}

TEST(ConvertConventions, EquirectangularMapping)
{
    EXPECT_NEAR(equirectUV({0, 0, 1}).x, 0.5f, 1e-6f);   // the image centre faces the camera
    EXPECT_NEAR(equirectUV({0, 0, 1}).y, 0.5f, 1e-6f);
    EXPECT_NEAR(equirectUV({-1, 0, 0}).x, 0.75f, 1e-6f);  // to the observer's right
    EXPECT_NEAR(equirectUV({0, 1, 0}).y, 1.0f, 1e-6f);    // up is the top row
    for (float u = 0.05f; u < 1.0f; u += 0.1f)
        for (float v = 0.05f; v < 1.0f; v += 0.1f) {
            const glm::vec2 back = equirectUV(equirectDirection({u, v}));
            EXPECT_NEAR(back.x, u, 1e-5f);
            EXPECT_NEAR(back.y, v, 1e-5f);
        }
}

// The GL spec's major-axis table in cube space q = (-x, y, z): the top-left texel of each
// face file (s = t = 0, sc = tc = -1).
TEST(ConvertConventions, CubeFacesFollowTheGlTable)
{
    const std::array<glm::vec3, 6> topLeftQ{{{1, 1, 1}, {-1, 1, -1}, {-1, 1, -1}, {-1, -1, 1}, {-1, 1, 1}, {1, 1, -1}}};
    for (int f = 0; f < 6; ++f) {
        const glm::vec3 q = glm::normalize(topLeftQ[std::size_t(f)]);
        const glm::vec3 d = cubeFaceDirection(f, {0.0f, 0.0f});
        EXPECT_NEAR(glm::distance(d, glm::vec3(-q.x, q.y, q.z)), 0.0f, 1e-5f) << kFaceNames[std::size_t(f)];
        for (float s = 0.1f; s < 1.0f; s += 0.2f)
            for (float t = 0.1f; t < 1.0f; t += 0.2f) {
                const FaceTexel back = cubeFaceTexel(cubeFaceDirection(f, {s, t}));
                EXPECT_EQ(back.face, f);
                EXPECT_NEAR(glm::distance(back.st, glm::vec2(s, t)), 0.0f, 1e-5f);
            }
    }
    EXPECT_EQ(cubeFaceTexel({0, 0, 1}).face, 4);  // +Z, the front, is what the map centre shows
}

// The tests' layout tables are a true unfolded cube: texels that touch across a cell edge
// show directions a texel apart.
TEST(ConvertConventions, TestLayoutsAreContinuous)
{
    for (PanoramaLayout layout : {PanoramaLayout::CrossHorizontal, PanoramaLayout::CrossVertical}) {
        const int side = 16;
        const FloatImage image = layoutOf(directionColour, layout, side);
        const auto table = cellsOf(layout);
        const auto covered = [&](int x, int yDown) {
            for (const Cell& c : table)
                if (x / side == c.col && yDown / side == c.row) return true;
            return false;
        };
        int edges = 0;
        for (int yDown = 0; yDown < image.height; ++yDown)
            for (int x = 0; x + 1 < image.width; ++x) {
                for (const glm::ivec2 step : {glm::ivec2(1, 0), glm::ivec2(0, 1)}) {
                    const int x2 = x + step.x, y2 = yDown + step.y;
                    if (y2 >= image.height || !covered(x, yDown) || !covered(x2, y2)) continue;
                    if (x / side == x2 / side && yDown / side == y2 / side) continue;  // same cell
                    const glm::vec3 a = colourDirection(image.at(x, image.height - 1 - yDown));
                    const glm::vec3 b = colourDirection(image.at(x2, image.height - 1 - y2));
                    EXPECT_LT(std::acos(std::min(1.0f, glm::dot(a, b))), 2.5f * 1.5708f / side) << layoutName(layout);
                    ++edges;
                }
            }
        EXPECT_GE(edges, 5 * side);  // 3 + 2 shared edges of a cross
    }
}

TEST(ConvertLayouts, EquirectangularLandsWhereTheFormulaSays)
{
    const auto world = equirectEnvironment(equirectOf(directionColour, 512));
    const LinearMap map = renderSharpMap(*world, small());
    EXPECT_LT(worstTexelError(map, 0.9f), 1.0f);
}

TEST(ConvertLayouts, CrossesAndStripsLandWhereTheFormulaSays)
{
    for (PanoramaLayout layout : {PanoramaLayout::CrossHorizontal, PanoramaLayout::CrossVertical,
                                  PanoramaLayout::StripHorizontal, PanoramaLayout::StripVertical}) {
        const FloatImage image = layoutOf(directionColour, layout, 96);
        ASSERT_EQ(layoutFromShape(image.width, image.height), layout) << layoutName(layout);
        const auto world = cubeEnvironment(facesFromLayout(image, layout));
        EXPECT_LT(worstTexelError(renderSharpMap(*world, small()), 0.9f), 1.0f) << layoutName(layout);
    }
}

TEST(ConvertLayouts, SixFacesLandWhereTheFormulaSays)
{
    std::array<FloatImage, 6> faces;
    for (int f = 0; f < 6; ++f) faces[std::size_t(f)] = faceOf(directionColour, f, 96);
    const auto world = cubeEnvironment(std::move(faces));
    EXPECT_LT(worstTexelError(renderSharpMap(*world, small()), 0.9f), 1.0f);
}

// A ball of radius 60 pixels off-centre in a wider photo; each photo pixel inside the
// circle shows the direction the ball reflects there.
TEST(ConvertLayouts, MirrorBallLandsWhereTheFormulaSays)
{
    FloatImage photo = blankImage(200, 150);
    const BallCircle ball{{90.0f, 70.0f}, 60.0f};
    for (int yDown = 0; yDown < photo.height; ++yDown)
        for (int x = 0; x < photo.width; ++x) {
            const glm::vec2 st(0.5f + (float(x) + 0.5f - ball.centre.x) / (2.0f * ball.radius),
                               0.5f - (float(yDown) + 0.5f - ball.centre.y) / (2.0f * ball.radius));
            put(photo, x, yDown, insideDisc(st) ? directionColour(sphereMapDirection(st)) : glm::vec3(0.5f));
        }
    const auto world = mirrorBallEnvironment(photo, ball);
    EXPECT_LT(worstTexelError(renderSharpMap(*world, small()), 0.9f), 1.0f);
}

// The same ball photographed through a pinhole 4 ball radii from its centre: with
// --ball-distance the directions land where the formula says; read as orthographic they
// are off by more (up to asin(1/4) = 14.5 degrees at the rim).
TEST(ConvertLayouts, PerspectiveMirrorBallWithItsDistance)
{
    constexpr float distance = 4.0f;
    FloatImage photo = blankImage(200, 150);
    const BallCircle ball{{90.0f, 70.0f}, 60.0f};
    const glm::vec3 camera(0.0f, 0.0f, distance);
    const float tanSilhouette = 1.0f / std::sqrt(distance * distance - 1.0f);
    for (int yDown = 0; yDown < photo.height; ++yDown)
        for (int x = 0; x < photo.width; ++x) {
            const float a = (float(x) + 0.5f - ball.centre.x) / ball.radius, b = -(float(yDown) + 0.5f - ball.centre.y) / ball.radius;
            if (a * a + b * b > 1.0f) {
                put(photo, x, yDown, glm::vec3(0.5f));
                continue;
            }
            const glm::vec3 v = glm::normalize(glm::vec3(a * tanSilhouette, b * tanSilhouette, -1.0f));
            const float cv = glm::dot(camera, v);
            const float t = -cv - std::sqrt(std::max(0.0f, cv * cv - (distance * distance - 1.0f)));
            const glm::vec3 n = glm::normalize(camera + t * v);
            put(photo, x, yDown, directionColour(v - 2.0f * glm::dot(v, n) * n));
        }
    const float withDistance = worstTexelError(renderSharpMap(*mirrorBallEnvironment(photo, ball, distance), small()), 0.9f);
    const float orthographic = worstTexelError(renderSharpMap(*mirrorBallEnvironment(photo, ball), small()), 0.9f);
    EXPECT_LT(withDistance, 1.0f);
    EXPECT_GT(orthographic, 1.5f);
    EXPECT_GT(orthographic, 2.0f * withDistance) << withDistance;
}

TEST(ConvertLayouts, YawAndPitchChooseWhatTheCentreShows)
{
    const auto world = equirectEnvironment(equirectOf(directionColour, 512));
    for (const glm::vec2 yp : {glm::vec2(90, 0), glm::vec2(-45, 0), glm::vec2(0, 30), glm::vec2(120, -20)}) {
        ConvertOptions o = small();
        o.yawDegrees = yp.x, o.pitchDegrees = yp.y;
        const LinearMap map = renderSharpMap(*world, o);
        const glm::vec3 centre = colourDirection(0.25f * (map.at(31, 31) + map.at(32, 31) + map.at(31, 32) + map.at(32, 32)));
        const float yaw = glm::radians(yp.x), pitch = glm::radians(yp.y);
        const glm::vec3 expected(-std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
        EXPECT_GT(glm::dot(centre, expected), std::cos(glm::radians(2.0f))) << yp.x << " " << yp.y;
        EXPECT_LT(worstTexelError(map, 0.9f, yp.x, yp.y), 1.0f);
    }
}

TEST(ConvertLayouts, ShapesAreRecognised)
{
    EXPECT_EQ(layoutFromShape(4096, 2048), PanoramaLayout::Equirect);
    EXPECT_EQ(layoutFromShape(1024, 768), PanoramaLayout::CrossHorizontal);
    EXPECT_EQ(layoutFromShape(768, 1024), PanoramaLayout::CrossVertical);
    EXPECT_EQ(layoutFromShape(1536, 256), PanoramaLayout::StripHorizontal);
    EXPECT_EQ(layoutFromShape(256, 1536), PanoramaLayout::StripVertical);
    EXPECT_EQ(layoutFromShape(800, 800), PanoramaLayout::MirrorBall);
    EXPECT_EQ(layoutFromShape(3000, 1000), PanoramaLayout::Auto);
}

// A pixel or two of rounding still fits (a resize; the decoder reduces a 5994x999 strip
// by 2 to 2997x500, rounding up); more than that is another shape.
TEST(ConvertLayouts, ShapesWithinAPixelOfRoundingAreRecognised)
{
    EXPECT_EQ(layoutFromShape(2997, 500), PanoramaLayout::StripHorizontal);
    EXPECT_EQ(layoutFromShape(500, 2997), PanoramaLayout::StripVertical);
    EXPECT_EQ(layoutFromShape(1025, 768), PanoramaLayout::CrossHorizontal);
    EXPECT_EQ(layoutFromShape(1024, 766), PanoramaLayout::CrossHorizontal);
    EXPECT_EQ(layoutFromShape(767, 1024), PanoramaLayout::CrossVertical);
    EXPECT_EQ(layoutFromShape(4097, 2048), PanoramaLayout::Equirect);
    EXPECT_EQ(layoutFromShape(1024, 760), PanoramaLayout::Auto);  // 2.7 pixels of a 256 side off: no
    EXPECT_EQ(layoutFromShape(1560, 256), PanoramaLayout::Auto);
    // Cut from such a picture (drawn as a resize rounds it), the faces still land where the
    // formula says, each cut inside its own cell: faces of 95 from a cross of 383 x 287.
    for (const auto& [layout, size] : {std::pair{PanoramaLayout::CrossHorizontal, glm::ivec2(383, 287)},
                                       std::pair{PanoramaLayout::CrossVertical, glm::ivec2(289, 383)},
                                       std::pair{PanoramaLayout::StripHorizontal, glm::ivec2(575, 96)},
                                       std::pair{PanoramaLayout::StripVertical, glm::ivec2(95, 575)}}) {
        const FloatImage image = layoutOfSize(directionColour, layout, size.x, size.y);
        ASSERT_EQ(layoutFromShape(image.width, image.height), layout) << layoutName(layout);
        const auto faces = facesFromLayout(image, layout);
        EXPECT_EQ(faces[0].width, 95) << layoutName(layout);
        const auto world = cubeEnvironment(faces);
        EXPECT_LT(worstTexelError(renderSharpMap(*world, small()), 0.9f), 1.0f) << layoutName(layout);
    }
    // Drawn at an exact shape, layoutOfSize is the tests' own layout table.
    EXPECT_EQ(layoutOfSize(directionColour, PanoramaLayout::CrossVertical, 48, 64).rgb,
              layoutOf(directionColour, PanoramaLayout::CrossVertical, 16).rgb);
}

}  // namespace
