// The render scale without a GPU: its flag and settings, the sizes, and auto's stability.
#include <gtest/gtest.h>

#include <vector>

#include "errors.hpp"
#include "render_scale.hpp"
#include "settings.hpp"

namespace spheremap {
namespace {

TEST(RenderScaleFlag, NumbersAutoAndSizes)
{
    EXPECT_DOUBLE_EQ(parseRenderScale("0.5").factor, 0.5);
    EXPECT_DOUBLE_EQ(parseRenderScale("1").factor, 1.0);
    EXPECT_DOUBLE_EQ(parseRenderScale("0.25").factor, 0.25);
    EXPECT_TRUE(parseRenderScale("auto").automatic);
    EXPECT_EQ(parseRenderScale("1920x1080").size, glm::ivec2(1920, 1080));
    for (const char* bad : {"2", "0.1", "0", "-0.5", "half", "0.5x", "x", "0x5", "1920x", "nan", ""})
        EXPECT_THROW(parseRenderScale(bad), InputError) << bad;
}

TEST(RenderScaleSize, FactorRoundsAndSizeNeverExceedsTheScreen)
{
    RenderScale scale;
    EXPECT_EQ(renderSizeFor({3840, 2160}, scale, 0.5), glm::ivec2(1920, 1080));
    EXPECT_EQ(renderSizeFor({1366, 768}, scale, 0.75), glm::ivec2(1025, 576));
    EXPECT_EQ(renderSizeFor({3, 3}, scale, 0.25), glm::ivec2(1, 1));
    scale.size = {2560, 1440};
    EXPECT_EQ(renderSizeFor({3840, 2160}, scale, 1.0), glm::ivec2(2560, 1440));
    EXPECT_EQ(renderSizeFor({1920, 1080}, scale, 1.0), glm::ivec2(1920, 1080));
}

TEST(RenderScaleSettings, KmsKeys)
{
    Settings s;
    loadSettingsText("[kms]\nrender_scale = 0.5\n", "/cfg/k.toml", s);
    EXPECT_DOUBLE_EQ(s.kms.renderScale.factor, 0.5);
    EXPECT_FALSE(s.kms.renderScale.automatic);
    Settings a;
    loadSettingsText("[kms]\nrender_scale = \"auto\"\nrender_size = \"1920x1080\"\n", "/cfg/k.toml", a);
    EXPECT_TRUE(a.kms.renderScale.automatic);
    EXPECT_EQ(a.kms.renderScale.size, glm::ivec2(1920, 1080));
    for (const char* bad : {"render_scale = 2", "render_scale = \"half\"", "render_size = \"big\"", "render_size = 1080"}) {
        Settings b;
        const auto mistakes = loadSettingsText(std::string("[kms]\n") + bad + "\n", "/cfg/k.toml", b);
        ASSERT_EQ(mistakes.size(), 1u) << bad << ": accepted";
        EXPECT_EQ(mistakes[0].what.rfind("/cfg/k.toml:2: kms.render_", 0), 0u) << mistakes[0].line();
        EXPECT_DOUBLE_EQ(b.kms.renderScale.factor, Settings{}.kms.renderScale.factor) << bad << ": its default kept";
        EXPECT_EQ(b.kms.renderScale.size, Settings{}.kms.renderScale.size) << bad << ": its default kept";
    }
}

constexpr double kPeriod = 1.0 / 60.0;

// Frames that miss every other vblank step the scale down one rung per window.
TEST(AutoScale, StepsDownWhenFramesMiss)
{
    AutoScale scale;
    int changes = 0;
    for (int i = 0; i < AutoScale::kWindow; ++i) changes += scale.frame(2 * kPeriod, kPeriod);
    EXPECT_EQ(changes, 1);
    EXPECT_DOUBLE_EQ(scale.factor(), AutoScale::kLadder[1]);
    for (int i = 0; i < 10 * AutoScale::kWindow; ++i) scale.frame(2 * kPeriod, kPeriod);
    EXPECT_DOUBLE_EQ(scale.factor(), AutoScale::kLadder[AutoScale::kRungs - 1]);  // and stays at the bottom
}

// A few misses (under the threshold) change nothing; clean windows step up again.
TEST(AutoScale, IgnoresAFewMissesAndStepsUpWhenFitting)
{
    AutoScale scale;
    for (int i = 0; i < 20 * AutoScale::kWindow; ++i) EXPECT_FALSE(scale.frame(i % 20 == 0 ? 2 * kPeriod : kPeriod, kPeriod));
    EXPECT_DOUBLE_EQ(scale.factor(), 1.0);
    for (int i = 0; i < 3 * AutoScale::kWindow; ++i) scale.frame(3 * kPeriod, kPeriod);
    EXPECT_DOUBLE_EQ(scale.factor(), AutoScale::kLadder[3]);
    for (int i = 0; i < 2000 * AutoScale::kWindow && scale.factor() < 1.0; ++i) scale.frame(kPeriod, kPeriod);
    EXPECT_DOUBLE_EQ(scale.factor(), 1.0);
}

// A GPU where full size just misses and 0.75 fits: the naive rule would flip every few
// windows; the doubling hold-off makes the retries rarer and rarer, then 960 windows
// (16 minutes at 60 Hz) apart.
TEST(AutoScale, SettlesAtTheEdgeInsteadOfOscillating)
{
    AutoScale scale;
    std::vector<int> retries;  // frames at which it stepped back up to the full size
    const int frames = 200 * 60 * 60;  // 200 minutes at 60 Hz
    for (int i = 0; i < frames; ++i) {
        const double interval = scale.factor() > 0.8 ? 2 * kPeriod : kPeriod;
        if (scale.frame(interval, kPeriod) && scale.factor() == 1.0) retries.push_back(i);
    }
    EXPECT_DOUBLE_EQ(scale.factor(), 0.75);
    ASSERT_GE(retries.size(), 3u);  // it does retry the full size
    EXPECT_LE(retries.size(), 5u + std::size_t(frames / (960 * AutoScale::kWindow)) + 1);
    for (std::size_t k = 2; k < retries.size(); ++k)
        EXPECT_GE(retries[k] - retries[k - 1], retries[k - 1] - retries[k - 2] - AutoScale::kWindow) << k;
    EXPECT_GE(retries.back() - retries[retries.size() - 2], 960 * AutoScale::kWindow);
}

TEST(AutoScale, NoRefreshNoChange)
{
    AutoScale scale;
    for (int i = 0; i < 10 * AutoScale::kWindow; ++i) EXPECT_FALSE(scale.frame(1.0, 0.0));
    EXPECT_DOUBLE_EQ(scale.factor(), 1.0);
}

}  // namespace
}  // namespace spheremap
