// Attract mode on synthetic timelines.
#include <gtest/gtest.h>

#include "attract.hpp"

using spheremap::AttractMode;

TEST(AttractMode, OffByDefaultNeverSteps)
{
    AttractMode attract(0.0, 5.0);
    EXPECT_FALSE(attract.enabled());
    EXPECT_EQ(attract.advance(1e6, 0.0), 0);
    EXPECT_FALSE(attract.nextDeadline());
}

TEST(AttractMode, CyclesAfterTheIdleTimeAndAPressHandsControlBack)
{
    AttractMode attract(30.0, 5.0);
    EXPECT_EQ(attract.advance(0.0, 0.0), 0);  // started at 0
    EXPECT_DOUBLE_EQ(*attract.nextDeadline(), 30.0);
    EXPECT_EQ(attract.advance(29.9, 0.0), 0);
    EXPECT_EQ(attract.advance(30.0, 0.0), 1);
    EXPECT_EQ(attract.advance(34.0, 0.0), 0);
    EXPECT_EQ(attract.advance(45.0, 0.0), 3);  // 35, 40, 45: a late wake-up catches up
    EXPECT_EQ(attract.advance(46.0, 46.0), 0);  // a press at 46: manual again
    EXPECT_DOUBLE_EQ(*attract.nextDeadline(), 76.0);
    EXPECT_EQ(attract.advance(75.0, 46.0), 0);
    EXPECT_EQ(attract.advance(76.0, 46.0), 1);
}
