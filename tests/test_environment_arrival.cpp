// The show never waits for a map (Arrival::MayFollow): a switch to an environment still
// being read, or a reload to new maps or a new mask, keeps the picture on screen until
// they are in, and the loop goes on meanwhile (flips, input, the watchdog's pings).
// Decoded by the real child decoder, told to work 2.5 s first where a test needs it slow
// (spheremap-faulty's children, as $SPHEREMAP_DECODER_TEST asks: decoder_misbehaviour.hpp).
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <pthread.h>
#include <unistd.h>

#include "control.hpp"
#include "decoder.hpp"
#include "decoder_misbehaviour.hpp"
#include "headless.hpp"
#include "loop.hpp"
#include "stage.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

const glm::ivec2 kSize{96, 72};

long differing(const Image& a, const Image& b)
{
    return compareImages(a, b, 0, [](int, int) { return true; }).over;
}

void waitForJob(int fd)
{
    pollfd ready{fd, POLLIN, 0};
    ASSERT_EQ(poll(&ready, 1, 20000), 1) << "a start-up job did not end";
}

// The loop's part, by hand: each worker's end taken in turn until everything is in.
void preloadEverything(Stage& stage)
{
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (stage.preloadStep()) {
        ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the environments did not all arrive";
        pollfd ready{stage.preloadFd(), POLLIN, 0};
        poll(&ready, 1, 1000);
    }
}

class EnvironmentArrival : public ::testing::Test {
protected:
    void SetUp() override
    {
        SPHEREMAP_REQUIRE(headless);
        spheremap::testing::useTestDecoderFaults();
        if (!childDecoderEnabled()) useChildDecoder(SPHEREMAP_FAULTY_BINARY);
        setenv("SPHEREMAP_CACHE", "off", 1);  // every map decoded by the child, every time
        settings.assets = SPHEREMAP_SOURCE_ASSETS;
        settings.mesh = "sphere";
        settings.rotationSpeed = 0;  // a still picture: frames of one environment are alike
    }
    void TearDown() override
    {
        unsetenv("SPHEREMAP_DECODER_TEST");
        unsetenv("SPHEREMAP_CACHE");
        if (!folder.empty()) std::filesystem::remove_all(folder);
    }
    // What a one-shot render of `state` with `of` shows.
    Image reference(const Settings& of, ShowState state)
    {
        Stage stage(*headless.gl, of, [](const std::string& w) { ADD_FAILURE() << w; });
        stage.draw(state, kSize);
        return headless.read();
    }
    // The stage as the show makes it: the start maps read, later ones slow to decode.
    std::unique_ptr<Stage> showStage()
    {
        StageStart start = beginStage(settings, 0);
        waitForJob(start.images->fd());
        setenv("SPHEREMAP_DECODER_TEST", "busy", 1);
        return std::make_unique<Stage>(*headless.gl, settings, [this](const std::string& w) { warnings.push_back(w); },
                                       std::move(start), Arrival::MayFollow);
    }

    Headless headless{"surfaceless", kSize};
    Settings settings;
    std::filesystem::path folder;
    std::vector<std::string> warnings;
};

}  // namespace

// Attract mode switches while the next environment's maps are still being decoded: that
// frame shows the environment on screen at once, and the new one follows by itself.
TEST_F(EnvironmentArrival, ASwitchToAnEnvironmentStillBeingReadKeepsThePictureAndTheLoopGoing)
{
    const Image lights = reference(settings, ShowState{0}), matte = reference(settings, ShowState{1});
    ASSERT_GT(differing(lights, matte), kSize.x * kSize.y / 20) << "the two environments must look different";
    const auto stage = showStage();
    Show show(stage->environmentCount(), 0.0, ShowState{});
    LoopOptions options;
    options.fixedTimestep = false;
    options.drawOnlyChanges = true;  // the kiosk: a still show draws only what changes
    options.attractAfter = 0.3;      // one switch, early in the first slow decode
    options.attractInterval = 600;
    Loop loop(*headless.display, *stage, show, options);
    struct Frame {
        double at;  // seconds since the loop began
        int environment;
        Image picture;
    };
    std::vector<Frame> frames;
    std::vector<std::string> statusLines;  // systemd's STATUS=, in order
    std::string switchStatus;              // ctl status at the switch's frame
    loop.onStatusLine([&](const std::string& line) { statusLines.push_back(line); });
    const auto began = std::chrono::steady_clock::now();
    bool stopping = false;
    loop.onFrameDone([&](long, const ShowState& state) {
        frames.push_back({std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count(),
                          state.environment, headless.read()});
        if (frames.size() == 2) switchStatus = statusJson(loop.status());
        if (!stopping && state.environment == 1 && differing(frames.back().picture, matte) == 0) {
            stopping = true;
            pthread_kill(pthread_self(), SIGTERM);  // pending until the loop reads it
        }
    });
    std::promise<void> ended;
    std::thread stopper([loopThread = pthread_self(), done = ended.get_future()] {
        if (done.wait_for(std::chrono::seconds(60)) == std::future_status::timeout) pthread_kill(loopThread, SIGTERM);
    });
    ::testing::internal::CaptureStderr();
    loop.run();
    const std::string said = ::testing::internal::GetCapturedStderr();
    ended.set_value();
    stopper.join();

    ASSERT_GE(frames.size(), 3u) << said;
    EXPECT_EQ(frames[0].environment, 0);
    EXPECT_EQ(differing(frames[0].picture, lights), 0);
    EXPECT_EQ(frames[1].environment, 1) << "the switch's frame";
    EXPECT_EQ(differing(frames[1].picture, lights), 0) << "the switch's frame shows the environment on screen";
    // The matte maps take two decodes of 2.5 s each: a loop that waited for them would be late.
    EXPECT_LT(frames[1].at - frames[0].at, 2.0) << "the switch waited for the maps";
    for (std::size_t i = 1; i + 1 < frames.size(); ++i)
        EXPECT_TRUE(differing(frames[i].picture, lights) == 0 || differing(frames[i].picture, matte) == 0) << "frame " << i;
    EXPECT_EQ(differing(frames.back().picture, matte), 0) << "the matte environment never arrived";
    EXPECT_GT(frames.back().at - frames[1].at, 1.0) << "it arrived too soon for this test to mean anything";
    EXPECT_NE(said.find("environment matte: still being read"), std::string::npos) << said;
    EXPECT_TRUE(warnings.empty());
    // What is on screen is said, not what was asked for, until it is so.
    EXPECT_EQ(statusLines, (std::vector<std::string>{"showing lights (roughness off)",
                                                     "showing lights (roughness off); matte next, still being read",
                                                     "showing matte (roughness off)"}));
    EXPECT_NE(switchStatus.find(R"("environment":"matte","environment_index":1,"environment_on_screen":"lights")"),
              std::string::npos) << switchStatus;
}

// The environment a switch asked for is read before the ones it skipped over.
TEST_F(EnvironmentArrival, TheEnvironmentASwitchWaitsForIsReadFirst)
{
    const Image lights = reference(settings, ShowState{0}), silver = reference(settings, ShowState{2}),
                mountain = reference(settings, ShowState{3});
    ASSERT_GT(differing(silver, mountain), kSize.x * kSize.y / 20) << "the two environments must look different";
    unsetenv("SPHEREMAP_DECODER_TEST");  // slow is not needed here: a child takes long enough
    StageStart start = beginStage(settings, 0);
    waitForJob(start.images->fd());
    Stage stage(*headless.gl, settings, [this](const std::string& w) { warnings.push_back(w); }, std::move(start),
                Arrival::MayFollow);
    stage.draw(ShowState{0}, kSize);
    stage.preloadStep();  // the matte maps begin, in order
    stage.draw(ShowState{3}, kSize);
    EXPECT_EQ(differing(headless.read(), lights), 0) << "mountain is not read yet: lights stays";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!stage.takeArrival()) {
        ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "mountain never arrived";
        pollfd ready{stage.preloadFd(), POLLIN, 0};
        poll(&ready, 1, 1000);
        stage.preloadStep();
    }
    stage.draw(ShowState{3}, kSize);  // the loop's frame for the arrival
    EXPECT_EQ(differing(headless.read(), mountain), 0);
    stage.draw(ShowState{2}, kSize);
    EXPECT_EQ(differing(headless.read(), mountain), 0) << "silver was read before mountain, which was asked for";
    EXPECT_TRUE(warnings.empty());
}

// A reload to new maps and a new mask draws the old picture until both are in: no frame
// waits for their decoders.
TEST_F(EnvironmentArrival, AReloadToNewMapsAndANewMaskKeepsThePictureUntilTheyAreIn)
{
    const std::filesystem::path assets = SPHEREMAP_SOURCE_ASSETS;
    folder = std::filesystem::temp_directory_path() / ("spheremap-arrival-" + std::to_string(getpid()));
    std::filesystem::create_directories(folder);
    Image white(64, 64);
    std::fill(white.rgba.begin(), white.rgba.end(), std::uint8_t(255));
    writeImage(folder / "white.png", white);
    settings.environments = {{"lights", assets / "lights.png", assets / "lights-blurred.png"}};
    Settings after = settings;
    after.environments = {{"silver", assets / "silver.png", {}}};  // its rough layer made from the sharp one
    after.mask = folder / "white.png";
    const ShowState rough{0, true};  // the mask shows
    const Image expected = reference(after, rough);

    Stage stage(*headless.gl, settings, [this](const std::string& w) { warnings.push_back(w); }, {}, Arrival::MayFollow);
    stage.draw(rough, kSize);
    const Image before = headless.read();
    ASSERT_GT(differing(before, expected), kSize.x * kSize.y / 20) << "the two settings must look different";
    setenv("SPHEREMAP_DECODER_TEST", "busy", 1);
    const auto began = std::chrono::steady_clock::now();
    stage.reload(after);
    stage.draw(rough, kSize);
    EXPECT_LT(std::chrono::steady_clock::now() - began, std::chrono::seconds(2)) << "the reload's frame waited for a decoder";
    EXPECT_EQ(differing(headless.read(), before), 0) << "the picture before the reload stays";
    preloadEverything(stage);
    stage.draw(rough, kSize);
    EXPECT_EQ(differing(headless.read(), expected), 0) << "the new maps and mask are shown once in";
    EXPECT_TRUE(warnings.empty());
}
