// The renderer against the formula: the identity check under the orthographic camera,
// and a perspective frame recomputed pixel by pixel on the CPU.
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "bake.hpp"
#include "camera.hpp"
#include "headless.hpp"
#include "mesh.hpp"
#include "renderer.hpp"
#include "sphere_map.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

// A map whose colour is its own texture coordinate (R = s, G = t) plus a pattern in B:
// any error of space, flip or formula shows up as a wrong colour somewhere.
Image coordinateMap(int size)
{
    Image map(size, size);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            std::uint8_t* p = map.pixel(x, y);
            p[0] = std::uint8_t(255.0f * (x + 0.5f) / size);
            p[1] = std::uint8_t(255.0f * (y + 0.5f) / size);
            p[2] = std::uint8_t(128 + 100 * std::sin(x * 0.05f) * std::cos(y * 0.07f));
            p[3] = 255;
        }
    return map;
}

GpuEnvironment upload(const GlApi& gl, const Image& map)
{
    return {uploadTexture(gl, map, TextureUse::SphereMap), uploadTexture(gl, map, TextureUse::SphereMap)};
}

// A unit sphere seen orthographically along -z, with `shown` as its environment,
// compared with `expected` inside `radius` of the disc (the tessellated silhouette is
// not the true circle).
ImageDiff orthographicSphereAgainst(Headless& headless, Renderer& renderer, const Image& shown, const Image& expected,
                                    float radius, int tolerance)
{
    const int size = headless.display->size().x;
    renderer.setMesh(makeSphere(2 * size, size));
    CameraSettings camera;
    camera.orthographic = true;
    camera.tiltDegrees = 0.0f;
    renderer.draw(makeView(camera, 1.0f, 0.0f), upload(*headless.gl, shown), false, {size, size}, {0, 0, 0});
    return compareImages(headless.read(), expected, tolerance, [&](int x, int y) {
        const float px = 2.0f * (x + 0.5f) / size - 1.0f, py = 2.0f * (y + 0.5f) / size - 1.0f;
        return px * px + py * py < radius * radius;
    });
}

}  // namespace

// A unit sphere seen orthographically along -z shows (s,t) = (x/2 + 1/2, y/2 + 1/2): the
// picture is the environment map itself (docs/platform-notes.md, Formula conventions).
TEST(RenderFormula, OrthographicSphereReproducesTheMap)
{
    constexpr int kSize = 256;
    Headless headless("surfaceless", {kSize, kSize});
    SPHEREMAP_REQUIRE(headless);
    Renderer renderer(*headless.gl);
    const Image map = bakeSphereMap(lightsWorld(), kSize, 2);
    const ImageDiff diff = orthographicSphereAgainst(headless, renderer, map, map, 0.97f, 2);
    // Stated tolerance: per channel <= 2 (bilinear rounding, interpolated normals of a
    // 512x256 tessellation) for all but 0.5 % of the disc.
    EXPECT_GT(diff.compared, 40000);
    EXPECT_LT(diff.overFraction(), 0.005) << "max channel difference " << diff.maxChannel;
    EXPECT_LE(diff.maxChannel, 16);
}

// The renderer's picture of a turning, tilted sphere in perspective against the CPU: a
// ray through each sampled pixel centre, the exact sphere normal, the formula, and a
// bilinear fetch from the same map.
TEST(RenderFormula, PerspectiveFrameMatchesTheCpu)
{
    constexpr int kWidth = 320, kHeight = 240;
    Headless headless("surfaceless", {kWidth, kHeight});
    SPHEREMAP_REQUIRE(headless);
    Renderer renderer(*headless.gl);
    renderer.setMesh(makeSphere(256, 128));
    const Image map = coordinateMap(256);
    const GpuEnvironment environment = upload(*headless.gl, map);
    CameraSettings camera;  // perspective, default tilt
    const View view = makeView(camera, float(kWidth) / kHeight, 37.0f);
    renderer.draw(view, environment, false, {kWidth, kHeight}, {0, 0, 0});
    const Image picture = headless.read();

    const glm::mat4 inverseProjection = glm::inverse(view.projection);
    const glm::vec3 centre = glm::vec3(view.modelView[3]);
    int compared = 0, bad = 0, worst = 0;
    for (int y = 2; y < kHeight; y += 3)
        for (int x = 1; x < kWidth; x += 3) {
            const glm::vec2 ndc(2.0f * (x + 0.5f) / kWidth - 1.0f, 2.0f * (y + 0.5f) / kHeight - 1.0f);
            const glm::vec4 far = inverseProjection * glm::vec4(ndc, 1.0f, 1.0f);
            const glm::vec3 u = glm::normalize(glm::vec3(far) / far.w);
            // Ray from the origin along u against the unit sphere at `centre`.
            const float b = glm::dot(u, centre), c = glm::dot(centre, centre) - 1.0f, disc = b * b - c;
            if (disc < 0.02f) continue;  // misses, or too near the silhouette to compare
            const glm::vec3 hit = u * (b - std::sqrt(disc));
            // The normal in eye space is the same for a sphere whatever its turn; the
            // mesh's object-space normals only agree if the normal matrix is right.
            const glm::vec3 n = glm::normalize(hit - centre);
            const glm::vec4 expected = map.sample(sphereMapUV(reflectEye(u, n))) * 255.0f;
            const std::uint8_t* got = picture.pixel(x, y);
            int d = 0;
            for (int ch = 0; ch < 3; ++ch) d = std::max(d, int(std::abs(got[ch] - expected[ch])));
            worst = std::max(worst, d);
            bad += d > 3;
            ++compared;
        }
    ASSERT_GT(compared, 1500);
    // Stated tolerance: <= 3 per channel (8-bit rounding, tessellation) for 99 % of samples.
    EXPECT_LT(double(bad) / compared, 0.01) << bad << " of " << compared << " off by > 3; worst " << worst;
}

// The identity check can fail: a map given to GL upside down (the row-order mistake)
// does not reproduce the map.
TEST(RenderFormula, FlippedMapIsDetected)
{
    constexpr int kSize = 128;
    Headless headless("surfaceless", {kSize, kSize});
    SPHEREMAP_REQUIRE(headless);
    Renderer renderer(*headless.gl);
    const Image map = bakeSphereMap(mountainWorld(), kSize, 1);
    Image flipped(kSize, kSize);
    for (int y = 0; y < kSize; ++y) std::copy_n(map.pixel(0, y), kSize * 4, flipped.pixel(0, kSize - 1 - y));
    EXPECT_GT(orthographicSphereAgainst(headless, renderer, flipped, map, 0.95f, 2).overFraction(), 0.3);
}

// The singular direction on the GPU: a plane whose normal turns one pixel's eye ray
// into exactly -z. The shader must give the defined rim point, (1/2, 0) — not NaN.
TEST(RenderFormula, SingularDirectionGivesTheRimColour)
{
    constexpr int kSize = 64;
    Headless headless("surfaceless", {kSize, kSize});
    SPHEREMAP_REQUIRE(headless);
    Renderer renderer(*headless.gl);
    View view = makeView(CameraSettings{}, 1.0f, 0.0f);
    view.modelView = glm::mat4(1.0f);  // the plane is given in eye space
    view.normalMatrix = glm::mat3(1.0f);
    const int px = 3 * kSize / 4, py = kSize / 2;
    const glm::vec4 far = glm::inverse(view.projection) *
                          glm::vec4(2.0f * (px + 0.5f) / kSize - 1.0f, 2.0f * (py + 0.5f) / kSize - 1.0f, 1.0f, 1.0f);
    const glm::vec3 u = glm::normalize(glm::vec3(far) / far.w);
    const glm::vec3 n = glm::normalize(u + glm::vec3(0, 0, 1));  // reflect(u, n) = -z
    ASSERT_LT(glm::length(reflectEye(u, n) - glm::vec3(0, 0, -1)), 1e-5f);
    const glm::vec3 centre = u * view.distance;
    const glm::vec3 a = glm::normalize(glm::cross(n, glm::vec3(0, 1, 0))), b = glm::cross(n, a);
    Mesh plane;
    for (const glm::vec2 corner : {glm::vec2(-1, -1), glm::vec2(1, -1), glm::vec2(1, 1), glm::vec2(-1, 1)})
        plane.vertices.push_back({centre + 0.5f * (corner.x * a + corner.y * b), n, {0, 0}});
    plane.indices = {0, 1, 2, 0, 2, 3};
    renderer.setMesh(plane);
    const Image map = bakeSphereMap(lightsWorld(), 64, 1);
    renderer.draw(view, upload(*headless.gl, map), false, {kSize, kSize}, {0, 0, 0});
    const glm::vec4 rim = map.sample(sphereMapUV({0, 0, -1})) * 255.0f;
    const Image picture = headless.read();
    const std::uint8_t* got = picture.pixel(px, py);
    ASSERT_GT(rim.r + rim.g + rim.b, 10.0f);  // the rim colour is not black itself
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], rim[c], 1.0f) << "channel " << c;
}

// The mediump fallback (GPUs without fragment highp) compiles, runs, and still
// reproduces the map, with a looser stated tolerance: per channel <= 4 for 98 %.
TEST(RenderFormula, MediumpFallbackReproducesTheMap)
{
    constexpr int kSize = 128;
    Headless headless("surfaceless", {kSize, kSize});
    SPHEREMAP_REQUIRE(headless);
    Renderer renderer(*headless.gl, /*forceMediump=*/true);
    EXPECT_FALSE(renderer.highPrecision());
    const Image map = bakeSphereMap(mountainWorld(), kSize, 1);
    const ImageDiff diff = orthographicSphereAgainst(headless, renderer, map, map, 0.95f, 4);
    EXPECT_LT(diff.overFraction(), 0.02) << "max channel difference " << diff.maxChannel;
}
