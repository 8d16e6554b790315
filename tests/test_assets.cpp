// assets/ is exactly what `spheremap bake` makes: nothing in it was made by hand.
#include <gtest/gtest.h>

#include "bake.hpp"
#include "decoder.hpp"

using namespace spheremap;

TEST(Assets, BakeReproducesEveryDefaultAssetPixelForPixel)
{
    const std::filesystem::path folder = SPHEREMAP_SOURCE_ASSETS;
    const auto baked = bakeDefaultAssets();
    ASSERT_EQ(baked.size(), 9u);
    for (const BakedAsset& asset : baked) {
        SCOPED_TRACE(asset.fileName);
        const Image committed = loadImage(folder / asset.fileName);
        ASSERT_EQ(committed.width, asset.image.width);
        ASSERT_EQ(committed.height, asset.image.height);
        EXPECT_TRUE(committed.rgba == asset.image.rgba) << "re-run ./dev.sh bake and commit, saying why";
    }
}
