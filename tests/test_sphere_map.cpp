// The formula on the CPU against hand-computed cases, its inverse, the rim and the
// singular direction.
#include <cmath>

#include <gtest/gtest.h>

#include "sphere_map.hpp"

using namespace spheremap;

namespace {

void expectNear(glm::vec2 a, glm::vec2 b, float tolerance = 1e-6f)
{
    EXPECT_NEAR(a.x, b.x, tolerance);
    EXPECT_NEAR(a.y, b.y, tolerance);
}

}  // namespace

TEST(SphereMapFormula, TowardsTheViewerIsTheCentre) { expectNear(sphereMapUV({0, 0, 1}), {0.5f, 0.5f}); }

TEST(SphereMapFormula, HandComputedCases)
{
    // r = +x: m = 2 sqrt(1 + 1) = 2.828..., s = 1/m + 1/2.
    expectNear(sphereMapUV({1, 0, 0}), {0.5f + 1.0f / (2.0f * std::sqrt(2.0f)), 0.5f});
    expectNear(sphereMapUV({0, 1, 0}), {0.5f, 0.5f + 1.0f / (2.0f * std::sqrt(2.0f))});
    expectNear(sphereMapUV({0, -1, 0}), {0.5f, 0.5f - 1.0f / (2.0f * std::sqrt(2.0f))});
    // r = (0.6, 0, 0.8): m = 2 sqrt(0.36 + 3.24) = 2 * 1.897366..., s = 0.6/m + 0.5.
    expectNear(sphereMapUV({0.6f, 0, 0.8f}), {0.6f / (2.0f * std::sqrt(3.6f)) + 0.5f, 0.5f});
}

TEST(SphereMapFormula, DistanceFromCentreIsSinOfHalfTheAngle)
{
    for (float degrees = 0; degrees < 179.0f; degrees += 7.0f) {
        const float a = glm::radians(degrees);
        const glm::vec2 st = sphereMapUV({std::sin(a), 0, std::cos(a)});
        EXPECT_NEAR(glm::length(2.0f * st - 1.0f), std::sin(a / 2.0f), 1e-5f) << degrees;
    }
}

TEST(SphereMapFormula, ReflectMatchesGlsl)
{
    // Looking straight at a face whose normal faces the camera: the ray comes back.
    const glm::vec3 r = reflectEye({0, 0, -1}, {0, 0, 1});
    EXPECT_EQ(r, glm::vec3(0, 0, 1));
    const glm::vec3 n = glm::normalize(glm::vec3(1, 0, 1));
    const glm::vec3 grazing = reflectEye({0, 0, -1}, n);
    EXPECT_NEAR(grazing.x, 1.0f, 1e-6f);
    EXPECT_NEAR(grazing.z, 0.0f, 1e-6f);
}

TEST(SphereMapFormula, InverseRoundTrips)
{
    for (float s = 0.02f; s < 1.0f; s += 0.037f)
        for (float t = 0.02f; t < 1.0f; t += 0.041f) {
            if (!insideDisc({s, t}) || glm::length(glm::vec2(2 * s - 1, 2 * t - 1)) > 0.999f) continue;
            const glm::vec3 d = sphereMapDirection({s, t});
            EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
            expectNear(sphereMapUV(d), {s, t}, 2e-5f);
        }
}

TEST(SphereMapFormula, RimIsAwayFromTheViewer)
{
    // A direction 1e-3 from -z is already at the rim (docs/platform-notes.md, Formula conventions).
    const glm::vec2 st = sphereMapUV(glm::normalize(glm::vec3(1e-3f, 0, -1)));
    EXPECT_GT(st.x, 0.9999f);
    EXPECT_NEAR(st.y, 0.5f, 1e-6f);
    const glm::vec3 rim = sphereMapDirection({1.0f, 0.5f});
    EXPECT_NEAR(rim.z, -1.0f, 1e-6f);
    // Outside the disc: clamped to the rim's direction.
    EXPECT_NEAR(sphereMapDirection({1.0f, 1.0f}).z, -1.0f, 1e-6f);
}

TEST(SphereMapFormula, SingularDirectionIsDefined)
{
    const glm::vec2 st = sphereMapUV({0, 0, -1});
    EXPECT_FALSE(std::isnan(st.x) || std::isnan(st.y));
    expectNear(st, {0.5f, 0.0f});
    // Within the threshold it is the same point; just outside it, on the rim.
    expectNear(sphereMapUV(glm::normalize(glm::vec3(0, 0, -1) + glm::vec3(0, 5e-5f, 0))), {0.5f, 0.0f});
    EXPECT_NEAR(glm::length(2.0f * sphereMapUV(glm::normalize(glm::vec3(2e-4f, 0, -1))) - 1.0f), 1.0f, 1e-5f);
}
