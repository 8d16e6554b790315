// spheremap convert's filtering: footprint integration at the rim, the rough layer's lobe
// (mean, width, error against brute force), exposure and the tone curve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bake.hpp"
#include "convert_inputs.hpp"
#include "sphere_map.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

ConvertOptions options(int size, float roughness = 8.0f)
{
    ConvertOptions o;
    o.size = size;
    o.roughnessDegrees = roughness;
    o.threads = 2;
    return o;
}

// Solid-angle-weighted mean of a map over its disc (texels inside it all weigh the same).
glm::dvec3 discMean(const LinearMap& map, float within = 1.0f)
{
    glm::dvec3 sum(0.0);
    long n = 0;
    for (int y = 0; y < map.size; ++y)
        for (int x = 0; x < map.size; ++x) {
            const glm::vec2 p = 2.0f * glm::vec2((float(x) + 0.5f) / float(map.size), (float(y) + 0.5f) / float(map.size)) - 1.0f;
            if (glm::length(p) > within) continue;
            sum += glm::dvec3(map.at(x, y)), ++n;
        }
    return sum / double(n);
}

// A checker of 4-pixel cells on a 2048 x 1024 panorama: far finer than the map's rim.
TEST(ConvertFilter, RimIsFreeOfAliasing)
{
    FloatImage image = blankImage(2048, 1024);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) put(image, x, y, glm::vec3(((x / 4 + y / 4) & 1) ? 1.0f : 0.0f));
    const auto world = equirectEnvironment(std::move(image));
    const LinearMap map = renderSharpMap(*world, options(128));
    double sum = 0.0, sum2 = 0.0;
    long n = 0;
    for (int y = 0; y < map.size; ++y)
        for (int x = 0; x < map.size; ++x) {
            const float rho = glm::length(2.0f * glm::vec2((x + 0.5f) / 128.0f, (y + 0.5f) / 128.0f) - 1.0f);
            if (rho < 0.93f || rho > 0.99f) continue;
            const double v = map.at(x, y).r;
            sum += v, sum2 += v * v, ++n;
        }
    const double mean = sum / double(n), deviation = std::sqrt(std::max(0.0, sum2 / double(n) - mean * mean));
    std::printf("rim ring of a 4-pixel checker: mean %.3f, deviation %.3f over %ld texels\n", mean, deviation, n);
    EXPECT_NEAR(mean, 0.5, 0.03);
    EXPECT_LT(deviation, 0.06);  // one tap per texel gives ~0.5
}

// A baked sphere map unwrapped to a panorama with the app's own lookup, then converted back.
TEST(ConvertFilter, SphereMapToPanoramaAndBack)
{
    const Image original = bakeSphereMap(mountainWorld(), 128);
    FloatImage panorama = equirectOf(
        [&](glm::vec3 d) { return glm::vec3(original.sample(sphereMapUV(d))); }, 1024);
    panorama.hdr = false;
    decodeSrgb(panorama);
    const Image back = encodeMap(renderSharpMap(*equirectEnvironment(std::move(panorama)), options(128)), false, 0.0f);
    double diff = 0.0;
    long n = 0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) {
            if (glm::length(2.0f * glm::vec2((x + 0.5f) / 128.0f, (y + 0.5f) / 128.0f) - 1.0f) > 0.9f) continue;
            for (int c = 0; c < 3; ++c) diff += std::abs(int(back.pixel(x, y)[c]) - int(original.pixel(x, y)[c]));
            n += 3;
        }
    std::printf("sphere map -> panorama -> sphere map: mean difference %.2f levels of 255\n", diff / double(n));
    EXPECT_LT(diff / double(n), 2.0);
}

// A small bright patch (2 degrees across) at the map centre in a black world, and a grey
// gradient world for the mean.
Radiance pointLight()
{
    return [](glm::vec3 d) { return d.z > std::cos(glm::radians(1.0f)) ? glm::vec3(1000.0f) : glm::vec3(0.0f); };
}
Radiance gradientWorld()
{
    return [](glm::vec3 d) {
        return glm::vec3(0.2f + 0.8f * std::max(d.y, 0.0f), 0.5f + 0.3f * d.x, 2.0f * (d.z > 0.9f) + 0.1f);
    };
}

TEST(ConvertRough, MeanRadianceIsPreserved)
{
    const auto world = equirectEnvironment(equirectOf(gradientWorld(), 512));
    for (float roughness : {4.0f, 10.0f, 30.0f}) {
        const glm::dvec3 sharp = discMean(renderSharpMap(*world, options(128, roughness)));
        const glm::dvec3 rough = discMean(renderRoughMap(*world, options(128, roughness)));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(rough[c] / sharp[c], 1.0, 0.01) << "roughness " << roughness << " channel " << c;
    }
}

TEST(ConvertRough, PointLightSpreadsByTheLobeWidth)
{
    const auto world = equirectEnvironment(equirectOf(pointLight(), 1024));
    for (float roughness : {6.0f, 15.0f}) {
        const LinearMap map = renderRoughMap(*world, options(128, roughness));
        double weight = 0.0, moment = 0.0;
        for (int y = 0; y < 128; ++y)
            for (int x = 0; x < 128; ++x) {
                const glm::vec2 st((x + 0.5f) / 128.0f, (y + 0.5f) / 128.0f);
                if (!insideDisc(st)) continue;
                weight += map.at(x, y).r, moment += map.at(x, y).r * (1.0 - double(sphereMapDirection(st).z));
            }
        // The lobe exp((cos a - 1) / sigma^2) has E[1 - cos a] = sigma^2 (for sigma well
        // below a radian); the 1-degree patch adds 0.5 square degrees / 2.
        const double sigma = std::sqrt(moment / weight - 0.25 * glm::radians(1.0) * glm::radians(1.0));
        std::printf("lobe %.0f degrees: measured %.2f degrees\n", double(roughness), glm::degrees(sigma));
        EXPECT_NEAR(glm::degrees(sigma), roughness, 0.05 * roughness);
    }
}

// The rough layer (small cube) against the convolution done brute force over every texel
// of a sharp map of the same world.
TEST(ConvertRough, CloseToBruteForce)
{
    const auto world = equirectEnvironment(equirectOf(gradientWorld(), 512));
    const float roughness = 10.0f;
    const LinearMap sharp = renderSharpMap(*world, options(96, roughness));
    const LinearMap reference = convolveBruteForce(sharp, roughness, 64);
    const LinearMap fast = renderRoughMap(*world, options(64, roughness));
    double worst = 0.0, sum = 0.0;
    long n = 0;
    glm::ivec3 where(0);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            if (glm::length(2.0f * glm::vec2((x + 0.5f) / 64.0f, (y + 0.5f) / 64.0f) - 1.0f) > 0.95f) continue;
            for (int c = 0; c < 3; ++c) {
                const double e = std::abs(double(fast.at(x, y)[c]) - reference.at(x, y)[c]) / std::max(0.05, double(reference.at(x, y)[c]));
                if (e > worst) where = {x, y, c};
                worst = std::max(worst, e), sum += e, ++n;
            }
        }
    std::printf("worst at %d %d channel %d: %.4f vs %.4f\n", where.x, where.y, where.z, double(fast.at(where.x, where.y)[where.z]), double(reference.at(where.x, where.y)[where.z]));
    std::printf("rough layer vs brute force (10 degrees): mean relative error %.3f %%, worst %.2f %%\n", 100 * sum / double(n), 100 * worst);
    EXPECT_LT(sum / double(n), 0.005);
    EXPECT_LT(worst, 0.03);
}

TEST(ConvertExposure, AutoFromTheLogAverage)
{
    // Half the sphere at 0.5, half at 8: the log average is sqrt(0.5 * 8) = 2, EV log2(0.18 / 2).
    const auto world = equirectEnvironment(equirectOf([](glm::vec3 d) { return glm::vec3(d.y > 0 ? 8.0f : 0.5f); }, 512));
    const float ev = autoExposureEV(renderSharpMap(*world, options(128)));
    EXPECT_NEAR(ev, std::log2(0.18f / 2.0f), 0.05f);
}

// Texels near the float's largest value, infinite or NaN: the exposure comes from sums in
// double that cannot overflow, skips what is not finite, and stays in the range --exposure
// takes (a map of 10^30 everywhere asks for -102 EV).
TEST(ConvertExposure, AutoFromExtremesIsFiniteAndInRange)
{
    LinearMap map;
    map.size = 64;
    map.texels.assign(std::size_t(64) * 64, glm::vec3(0.5f));
    for (int x = 28; x < 36; ++x) map.at(x, 32) = glm::vec3(3.4e38f);  // 3.4e38 weighted sums overflow a float
    const float sunny = autoExposureEV(map);
    EXPECT_TRUE(std::isfinite(sunny)) << sunny;
    EXPECT_GT(sunny, -10.0f);  // eight texels of a sun move the log average, not to -inf
    EXPECT_LT(sunny, std::log2(0.18f / 0.5f));
    for (int x = 28; x < 36; ++x) map.at(x, 32) = glm::vec3(INFINITY, std::nanf(""), 1.0f);
    EXPECT_NEAR(autoExposureEV(map), std::log2(0.18f / 0.5f), 1e-3f);  // what is not finite is not counted
    map.texels.assign(map.texels.size(), glm::vec3(1e30f));
    EXPECT_EQ(autoExposureEV(map), -30.0f);
    map.texels.assign(map.texels.size(), glm::vec3(0.0f));
    EXPECT_NEAR(autoExposureEV(map), std::log2(0.18f / 1e-4f), 1e-3f);
}

// A 3e38 sun in a panorama, read as convert reads HDR (sanitizeHdr): the pyramid's and the
// footprints' sums stay finite, so the sky keeps its colour and the sun is white.
TEST(ConvertExposure, FiniteExtremesMakeAHighlightNotBlack)
{
    FloatImage image = equirectOf(
        [](glm::vec3 d) { return d.z > 0.999f ? glm::vec3(3e38f) : glm::vec3(0.4f, 0.6f, 1.0f); }, 512);
    EXPECT_EQ(sanitizeHdr(image), 0);  // finite and not negative: nothing replaced
    const auto world = equirectEnvironment(std::move(image));
    const LinearMap sharp = renderSharpMap(*world, options(64));
    const LinearMap rough = renderRoughMap(*world, options(64));
    for (const LinearMap* map : {&sharp, &rough})
        for (const glm::vec3& c : map->texels) ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
    const float ev = autoExposureEV(sharp);
    ASSERT_TRUE(std::isfinite(ev));
    const Image picture = encodeMap(sharp, true, ev);
    EXPECT_EQ(picture.pixel(32, 32)[0], 255);  // the sun
    EXPECT_GT(picture.pixel(32, 56)[2], 60);    // the sky above it, not black
    EXPECT_GT(picture.pixel(32, 56)[2], picture.pixel(32, 56)[0]);
    const Image blurred = encodeMap(rough, true, ev);
    EXPECT_EQ(blurred.pixel(32, 32)[0], 255);
}

// The curve saturates at 1 from x = 7.24 on: infinity is white, NaN black, never NaN out.
TEST(ConvertExposure, ToneCurveOfExtremes)
{
    EXPECT_EQ(toneCurve(INFINITY), 1.0f);
    EXPECT_EQ(toneCurve(3e38f), 1.0f);
    EXPECT_EQ(toneCurve(8.0f), 1.0f);
    EXPECT_EQ(toneCurve(std::nanf("")), 0.0f);
    EXPECT_EQ(toneCurve(-INFINITY), 0.0f);
    LinearMap map;
    map.size = 1;
    map.texels = {glm::vec3(1e30f, INFINITY, 0.18f)};
    const Image hdr = encodeMap(map, true, 30.0f);  // 10^30 x 2^30 overflows a float: still white
    EXPECT_EQ(hdr.pixel(0, 0)[0], 255);
    EXPECT_EQ(hdr.pixel(0, 0)[1], 255);
}

TEST(ConvertExposure, ToneCurveAndLdr)
{
    EXPECT_EQ(toneCurve(0.0f), 0.0f);
    EXPECT_NEAR(toneCurve(0.18f), 0.267f, 0.002f);
    EXPECT_GT(toneCurve(10.0f), 0.98f);
    for (float x = 0.0f; x < 20.0f; x += 0.1f) EXPECT_LE(toneCurve(x), toneCurve(x + 0.1f));
    // LDR texels are encoded unchanged: no exposure and no curve.
    LinearMap map;
    map.size = 1;
    map.texels = {glm::vec3(0.0f, 0.2159f, 1.0f)};  // sRGB 128 is linear 0.21586
    const Image ldr = encodeMap(map, false, 3.0f);
    EXPECT_EQ(ldr.pixel(0, 0)[0], 0);
    EXPECT_EQ(ldr.pixel(0, 0)[1], 128);
    EXPECT_EQ(ldr.pixel(0, 0)[2], 255);
    const Image hdr = encodeMap(map, true, 1.0f);
    EXPECT_LT(hdr.pixel(0, 0)[2], 255);  // 2.0 through the curve: a highlight, not clipped white
}

TEST(ConvertInput, BadHdrValuesAreCounted)
{
    FloatImage image = blankImage(4, 2);
    image.rgb[0] = std::nanf("");
    image.rgb[4] = INFINITY;
    image.rgb[8] = -1.0f;
    image.rgb[12] = 0.5f;
    EXPECT_EQ(sanitizeHdr(image), 3);
    EXPECT_EQ(image.rgb[0], 0.0f);
    EXPECT_EQ(image.rgb[12], 0.5f);
}

}  // namespace
