// A scripted headless run through the real loop: timed actions give the expected
// sequence of states, and each frame is exactly the picture of its state.
#include <vector>

#include "headless.hpp"
#include "loop.hpp"
#include "scene.hpp"

using namespace spheremap;
using namespace spheremap::testing;

TEST(ScriptedRun, ActionsGiveTheExpectedStatesAndPictures)
{
    Headless headless("surfaceless", {160, 120});
    SPHEREMAP_REQUIRE(headless);
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    std::vector<std::string> warnings;
    Stage stage(*headless.gl, settings, [&](const std::string& w) { warnings.push_back(w); });
    ASSERT_EQ(stage.environmentCount(), 4);

    Show show(stage.environmentCount(), settings.rotationSpeed, ShowState{2});  // silver: sharp strips
    LoopOptions options;
    options.maxFrames = 8;
    options.script = parseScript({"2:ToggleRoughness", "4:NextEnvironment,6:PreviousEnvironment"}, settings.fps);
    Loop loop(*headless.display, stage, show, options);
    std::vector<ShowState> states;
    std::vector<Image> pictures;
    loop.onFrameDone([&](long, const ShowState& state) {
        states.push_back(state);
        pictures.push_back(headless.read());
    });
    EXPECT_EQ(loop.run(), 8);
    EXPECT_TRUE(warnings.empty()) << warnings.front();

    const int environment[] = {2, 2, 2, 2, 3, 3, 2, 2};
    const bool roughness[] = {false, false, true, true, true, true, true, true};
    ASSERT_EQ(states.size(), 8u);
    for (int f = 0; f < 8; ++f) {
        SCOPED_TRACE("frame " + std::to_string(f));
        EXPECT_EQ(states[f].environment, environment[f]);
        EXPECT_EQ(states[f].roughness, roughness[f]);
        // Fixed timestep: frame f is at f / fps seconds.
        EXPECT_NEAR(states[f].angleDegrees, settings.rotationSpeed * f / settings.fps, 1e-9);
        // The loop's frame is exactly a direct picture of that state.
        stage.draw(states[f], {160, 120});
        EXPECT_EQ(compareImages(headless.read(), pictures[f], 0).over, 0);
    }
    // A switch changes the picture far more than a frame of turning does.
    const double turning = compareImages(pictures[0], pictures[1], 8).overFraction();
    const double roughening = compareImages(pictures[1], pictures[2], 8).overFraction();
    const double switching = compareImages(pictures[3], pictures[4], 8).overFraction();
    EXPECT_LT(turning, 0.01);
    EXPECT_GT(switching, 0.05);
    EXPECT_GT(roughening, 0.02);
}
