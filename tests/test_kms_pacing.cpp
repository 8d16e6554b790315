// Frame pacing counts on synthetic flip timelines.
#include <gtest/gtest.h>

#include "kms_pacing.hpp"

using spheremap::FramePacing;

TEST(FramePacing, EveryRefreshIsOnTime)
{
    FramePacing pacing;
    pacing.setRefresh(60);
    for (int i = 0; i < 120; ++i) pacing.flipped(10.0 + i / 60.0);
    EXPECT_EQ(pacing.frames(), 120);
    EXPECT_EQ(pacing.late(), 0);
    EXPECT_EQ(pacing.missed(), 0);
    EXPECT_NE(pacing.describe().find("mean interval 16.7 ms"), std::string::npos) << pacing.describe();
}

TEST(FramePacing, SkippedRefreshesAreCountedAsLateAndMissed)
{
    FramePacing pacing;
    pacing.setRefresh(50);  // 20 ms
    double t = 0.0;
    pacing.flipped(t);
    pacing.flipped(t += 0.020);
    pacing.flipped(t += 0.040);  // one refresh missed
    pacing.flipped(t += 0.020);
    pacing.flipped(t += 0.080);  // three missed
    pacing.flipped(t += 0.021);  // jitter within half a refresh: on time
    EXPECT_EQ(pacing.frames(), 6);
    EXPECT_EQ(pacing.late(), 2);
    EXPECT_EQ(pacing.missed(), 4);
}

TEST(FramePacing, AModesetRestartsTheTimeline)
{
    FramePacing pacing;
    pacing.setRefresh(60);
    pacing.flipped(1.0);
    pacing.shown(std::chrono::steady_clock::now());  // a blocking modeset, e.g. after a replug
    pacing.flipped(5.0);                             // long after: not a late frame
    pacing.flipped(5.0 + 1 / 60.0);
    EXPECT_EQ(pacing.frames(), 4);
    EXPECT_EQ(pacing.late(), 0);
    EXPECT_EQ(pacing.missed(), 0);
}
