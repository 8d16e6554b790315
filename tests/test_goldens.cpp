// Golden images of the default scene: every environment, roughness off and on, at a
// fixed frame. Exact for the renderer the goldens were made with (tests/golden/
// renderer.txt), fuzzy otherwise (docs/platform-notes.md, Headless Mesa). `./dev.sh goldens` regenerates them.
#include <fstream>

#include "decoder.hpp"
#include "displays.hpp"
#include "gallery.hpp"
#include "headless.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

constexpr glm::ivec2 kSize{320, 240};
constexpr long kFrame = 30;
const std::filesystem::path kGoldens = SPHEREMAP_TESTS "/golden";

Settings goldenSettings(const std::string& display)
{
    Settings settings;
    settings.display = display;
    settings.width = kSize.x;
    settings.height = kSize.y;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    return settings;
}

std::string recordedRenderer()
{
    std::ifstream in(kGoldens / "renderer.txt");
    std::string line;
    std::getline(in, line);
    return line;
}

}  // namespace

TEST(Goldens, DefaultSceneInEveryEnvironment)
{
    Headless probe("surfaceless", {8, 8});
    SPHEREMAP_REQUIRE(probe);
    const auto folder = std::filesystem::temp_directory_path() / "spheremap-goldens";
    std::vector<std::string> warnings;
    Session session(goldenSettings("surfaceless"), openDisplay,
                    [&](const std::string& w) { warnings.push_back(w); }, std::nullopt);
    ASSERT_EQ(session.display->name(), "surfaceless");
    const auto paths = renderGallery(session, folder, kFrame);
    ASSERT_EQ(paths.size(), 8u);
    EXPECT_TRUE(warnings.empty()) << warnings.front();

    const bool exact = recordedRenderer() == session.stage->renderer().describe();
    if (!exact) std::cout << "renderer differs from the goldens' (" << recordedRenderer() << "): fuzzy match\n";
    for (const auto& path : paths) {
        const auto name = std::filesystem::path(path).filename();
        SCOPED_TRACE(name.string());
        const Image golden = loadImage(kGoldens / name);
        const Image picture = loadImage(path);
        ASSERT_EQ(golden.width, picture.width);
        ASSERT_EQ(golden.height, picture.height);
        if (exact) {
            const ImageDiff diff = compareImages(picture, golden, 0);
            EXPECT_EQ(diff.over, 0) << "max difference " << diff.maxChannel << "; see " << path;
        } else {
            // Across Mesa/LLVM versions: per channel <= 3, at most 0.01 % outliers.
            const ImageDiff diff = compareImages(picture, golden, 3);
            EXPECT_LE(diff.overFraction(), 1e-4) << diff.over << " pixels differ by > 3; see " << path;
        }
    }
}

// The optional OSMesa display renders the same picture as EGL surfaceless (both are
// llvmpipe drawing into a framebuffer object).
TEST(Goldens, OsmesaAgreesWithSurfaceless)
{
#ifndef SPHEREMAP_HAVE_OSMESA
    SPHEREMAP_SKIP("this build has no OSMesa display (libosmesa6-dev was not found at configure time)");
#else
    Headless probe("surfaceless", {8, 8});
    SPHEREMAP_REQUIRE(probe);
    const auto folder = std::filesystem::temp_directory_path();
    std::vector<Image> pictures;
    for (const char* display : {"surfaceless", "osmesa"}) {
        Session session(goldenSettings(display), openDisplay, [](const std::string&) {}, std::nullopt);
        ASSERT_EQ(session.display->name(), display);
        const auto paths = renderGallery(session, folder / ("spheremap-" + std::string(display)), kFrame);
        pictures.push_back(loadImage(paths.at(7)));  // mountain, rough: every feature at once
    }
    const ImageDiff diff = compareImages(pictures[0], pictures[1], 0);
    EXPECT_EQ(diff.over, 0) << "max difference " << diff.maxChannel;
#endif
}
