// A scripted headless run through the real loop: timed actions give the expected
// sequence of states, and each frame is exactly the picture of its state.
#include <cstring>
#include <vector>

#include <unistd.h>

#include "fake_screen.hpp"
#include "headless.hpp"
#include "loop.hpp"
#include "stage.hpp"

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

// A visitor's drag through the real loop, from a script: the object turned by the angle
// the drag's length says (180 degrees per picture height) about the camera's vertical is
// the picture of the same object turned by that much about its own (upright: no tilt).
TEST(ScriptedRun, ADragTurnsTheObjectByTheAngleItsLengthSays)
{
    constexpr int kSide = 96;
    Headless headless("surfaceless", {kSide, kSide});
    SPHEREMAP_REQUIRE(headless);
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    settings.camera.tiltDegrees = 0.0f;
    settings.rotationSpeed = 0.0;
    Stage stage(*headless.gl, settings, [](const std::string&) {});
    Show show(stage.environmentCount(), settings.rotationSpeed, ShowState{2});
    LoopOptions options;
    options.maxFrames = 40;
    options.script = parseScript({"1:drag 0.3 0.5 0.55 0.5 0.2"}, settings.fps);  // a quarter of the height: 45 degrees
    Loop loop(*headless.display, stage, show, options);
    Image last;
    ShowState lastState;
    loop.onFrameDone([&](long frame, const ShowState& state) {
        if (frame == options.maxFrames - 1) last = headless.read(), lastState = state;
    });
    EXPECT_EQ(loop.run(), 40);
    EXPECT_NE(lastState.handTurn, glm::quat(1, 0, 0, 0)) << "the drag did not turn it";

    stage.draw(ShowState{2, false, false, 45.0}, {kSide, kSide});
    const Image turnedItsOwnWay = headless.read();
    stage.draw(ShowState{2, false, false, 0.0}, {kSide, kSide});
    const Image unturned = headless.read();
    EXPECT_LT(compareImages(last, turnedItsOwnWay, 2).overFraction(), 0.002);
    EXPECT_GT(compareImages(last, unturned, 2).overFraction(), 0.05) << "the turn shows";
}

// From a touch's event to the flip that shows it: each frame a drag moved counts once,
// measured to the screen's flip (the fake screen's comes 10 ms after the present).
TEST(ScriptedRun, TouchToScreenLatencyIsMeasuredToTheFlip)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    Stage stage(*headless.gl, settings, [](const std::string&) {});
    FakeScreen screen(headless);
    Show show(stage.environmentCount(), settings.rotationSpeed);
    LoopOptions options;
    options.maxFrames = 30;
    options.script = parseScript({"2:drag 0.2 0.5 0.8 0.5 0.1"}, settings.fps);  // 6 frames of motion
    Loop loop(screen, stage, show, options);
    loop.run();
    const LatencyStats& latency = loop.touchLatency();
    EXPECT_EQ(latency.total(), 6);
    ASSERT_TRUE(latency.percentile(0.5));
    EXPECT_GE(*latency.percentile(0.5), 0.010);
    EXPECT_LT(*latency.percentile(0.99), 1.0);
}

// Rotation for portrait kiosks is done in rendering: the picture turned 90 degrees
// clockwise in a landscape framebuffer is the upright portrait picture, transposed.
TEST(Rotation, NinetyDegreesIsTheUprightPictureTurnedClockwise)
{
    constexpr int kLong = 160, kShort = 120;
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    std::vector<Image> pictures;
    for (const int rotation : {0, 90}) {
        const glm::ivec2 size = rotation ? glm::ivec2(kLong, kShort) : glm::ivec2(kShort, kLong);
        Headless headless("surfaceless", size);
        SPHEREMAP_REQUIRE(headless);
        settings.rotation = rotation;
        Stage stage(*headless.gl, settings, [](const std::string&) {});
        stage.draw(ShowState{0, false, false, 25.0}, size);
        pictures.push_back(headless.read());
    }
    const Image& upright = pictures[0];  // kShort x kLong
    const Image& turned = pictures[1];   // kLong x kShort
    // Turned clockwise: the upright picture's top-left corner lands at the top-right.
    long compared = 0, off = 0;
    for (int y = 0; y < kLong; ++y)
        for (int x = 0; x < kShort; ++x) {
            const std::uint8_t* a = upright.pixel(x, y);
            const std::uint8_t* b = turned.pixel(y, kShort - 1 - x);
            int worst = 0;
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a[c] - b[c]));
            off += worst > 2;
            ++compared;
        }
    // Edge pixels may fall the other way under the rasteriser's fill rule.
    EXPECT_LT(double(off) / compared, 0.01) << off << " of " << compared << " differ";
}

namespace {

// An input source fed through a pipe: each byte written is one edge of "KEY_E"
// ('1' pressed, '0' released).
class PipeSource final : public InputSource {
public:
    PipeSource() { EXPECT_EQ(pipe(fds_), 0); }
    ~PipeSource() override
    {
        close(fds_[0]);
        close(fds_[1]);
    }
    void send(const char* bytes) { EXPECT_GT(write(fds_[1], bytes, std::strlen(bytes)), 0); }
    std::string name() const override { return "pipe"; }
    std::vector<int> pollFds() const override { return {fds_[0]}; }
    void handleReadable(int fd, double now, InputEvents& events) override
    {
        std::vector<ButtonEdge>& edges = events.edges;
        char byte = 0;
        if (read(fd, &byte, 1) == 1) edges.push_back({"KEY_E", byte == '1', now});
    }

private:
    int fds_[2] = {-1, -1};
};

}  // namespace

// Edges from a source become actions through the buttons, with the debounce timer
// running as the loop's poll timeout.
TEST(ScriptedRun, InputEdgesBecomeActions)
{
    Headless headless("surfaceless", {32, 32});
    SPHEREMAP_REQUIRE(headless);
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    Stage stage(*headless.gl, settings, [](const std::string&) {});
    Show show(stage.environmentCount(), 0.0);
    LoopOptions options;
    options.fixedTimestep = false;
    options.maxFrames = 40;
    Loop loop(*headless.display, stage, show, options, settings.input.buttons);
    PipeSource source;
    loop.addSource(source);
    std::vector<Action> actions;
    loop.onAction([&](Action action, long) { actions.push_back(action); });
    long frames = 0;
    loop.onFrameDone([&](long frame, const ShowState&) {
        frames = frame;
        if (frame == 2) source.send("1");
        if (frame == 30) source.send("0");
        usleep(2000);  // 40 frames take ~80 ms: longer than the 20 ms debounce
    });
    loop.run();
    ASSERT_EQ(actions.size(), 1u);
    EXPECT_EQ(actions[0], Action::NextEnvironment);
    EXPECT_EQ(show.state().environment, 1);
}
