// Reload through the real loop: a SIGHUP (as `systemctl reload` sends it) re-reads the
// settings file and every file it names and applies them on the same display: the
// environment shown is kept by name, a changed setting and a map changed on disk show on
// the next frame, a file with mistakes changes nothing, and no frame in between is black.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <pthread.h>
#include <unistd.h>

#include "headless.hpp"
#include "loop.hpp"
#include "reload.hpp"
#include "stage.hpp"
#include "session.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

const fs::path kAssets = SPHEREMAP_SOURCE_ASSETS;

class Reload : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() /
              ("spheremap-reload-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
               std::to_string(getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        overrides.config = dir / "kiosk.toml";
    }
    void TearDown() override { fs::remove_all(dir); }

    void writeSettings(const std::string& text) const { std::ofstream(overrides.config) << text; }

    fs::path dir;
    Overrides overrides;
};

// The still object (speed 0), two environments and a background that tells the settings apart.
std::string settingsText(const std::string& environments, const std::string& background)
{
    return "[scene]\nmesh = \"sphere\"\nrotation_speed = 0\nbackground = " + background + "\n" + environments;
}

std::string environment(const std::string& name, const fs::path& image)
{
    return "[[environments]]\nname = \"" + name + "\"\nimage = \"" + image.string() + "\"\n";
}

glm::ivec3 corner(const Image& image) { return {image.pixel(1, 1)[0], image.pixel(1, 1)[1], image.pixel(1, 1)[2]}; }

bool isBlack(const Image& image)
{
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (image.pixel(x, y)[0] + image.pixel(x, y)[1] + image.pixel(x, y)[2] > 0) return false;
    return true;
}

struct ReloadRun {
    std::vector<Image> frames;
    std::vector<int> environments;  // the show's environment at each frame
    std::vector<std::string> names;  // and its name
    bool applied = false;
    std::string log;  // stderr while the loop ran
};

// Runs the kiosk's loop for 8 frames; after frame 3, `change()` and a SIGHUP.
template <typename Change>
ReloadRun runWithReload(const Headless& headless, const Overrides& overrides, Change change)
{
    ReloadRun run;
    Settings running = resolveSettings(overrides, [](const std::string& w) { ADD_FAILURE() << w; });
    Stage stage(*headless.gl, running, [](const std::string& w) { ADD_FAILURE() << w; });
    Show show(stage.environmentCount(), running.rotationSpeed, ShowState{1, false, false, 0.0});
    LoopOptions options;
    options.maxFrames = 8;
    Loop loop(*headless.display, stage, show, options);
    loop.onReload([&] { run.applied = reloadShow(overrides, running, stage, show); });
    loop.onFrameDone([&](long frame, const ShowState& state) {
        run.frames.push_back(headless.read());
        run.environments.push_back(state.environment);
        run.names.push_back(stage.environmentName(state.environment));
        if (frame != 3) return;
        change();
        pthread_kill(pthread_self(), SIGHUP);  // pending until the loop reads it, as systemd's would be
    });
    ::testing::internal::CaptureStderr();
    loop.run();
    run.log = ::testing::internal::GetCapturedStderr();
    EXPECT_FALSE(loop.stoppedBySignal()) << "SIGHUP must reload, not stop";
    return run;
}

}  // namespace

TEST_F(Reload, KeepsTheEnvironmentAppliesTheChangeAndReloadsAChangedMap)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    const fs::path mine = dir / "mine.png";
    fs::copy_file(kAssets / "lights.png", mine);
    writeSettings(settingsText(environment("first", kAssets / "silver.png") + environment("mine", mine), "[0.2, 0.4, 0.6]"));

    const ReloadRun run = runWithReload(headless, overrides, [&] {
        // "mine" moves to the end of a longer list, the background changes, and its map is
        // replaced on disk (a new file under the same name, as an editor or a CMS writes it).
        writeSettings(settingsText(environment("new", kAssets / "matte.png") + environment("first", kAssets / "silver.png") +
                                       environment("mine", mine),
                                   "[0.6, 0.4, 0.2]"));
        fs::remove(mine);
        fs::copy_file(kAssets / "mountain.png", mine);
    });
    ASSERT_EQ(run.frames.size(), 8u);
    EXPECT_TRUE(run.applied) << run.log;
    for (int frame = 0; frame < 8; ++frame) {
        EXPECT_FALSE(isBlack(run.frames[std::size_t(frame)])) << "frame " << frame << " is black";
        EXPECT_EQ(run.names[std::size_t(frame)], "mine") << "frame " << frame;
    }
    EXPECT_EQ(run.environments[3], 1);
    EXPECT_EQ(run.environments[4], 2);  // the same name at its new place
    const glm::ivec3 before = corner(run.frames[3]), after = corner(run.frames[4]);
    EXPECT_NEAR(before.x, 51, 2);  // 0.2 * 255
    EXPECT_NEAR(before.z, 153, 2);
    EXPECT_NEAR(after.x, 153, 2);  // the new background, on the very next frame
    EXPECT_NEAR(after.z, 51, 2);
    // Still object: frames before the reload are alike; the replaced map shows after it.
    EXPECT_EQ(compareImages(run.frames[2], run.frames[3], 0).over, 0);
    EXPECT_GT(compareImages(run.frames[3], run.frames[4], 8, [](int x, int y) { return x > 20 && x < 44 && y > 12 && y < 36; }).over, 20);
    EXPECT_EQ(compareImages(run.frames[4], run.frames[7], 0).over, 0);
    EXPECT_NE(run.log.find("reload: " + overrides.config.string() + " applied; showing mine (as before)"), std::string::npos) << run.log;
}

TEST_F(Reload, AFileWithMistakesKeepsTheRunningSettingsAndReportsEveryOne)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    writeSettings(settingsText(environment("a", kAssets / "silver.png") + environment("b", kAssets / "matte.png"), "[0.2, 0.4, 0.6]"));
    const ReloadRun run = runWithReload(headless, overrides, [&] {
        writeSettings("[scene]\nmesh = \"sphere\"\nrotation_speed = 0\nbackground = [0.9, 0.9, 0.9]\nfov = 500\ntilt = \"up\"\n");
    });
    ASSERT_EQ(run.frames.size(), 8u);
    EXPECT_FALSE(run.applied);
    for (const Image& frame : run.frames) EXPECT_FALSE(isBlack(frame));
    EXPECT_EQ(run.environments.back(), 1);
    EXPECT_EQ(run.names.back(), "b");
    EXPECT_EQ(compareImages(run.frames[3], run.frames[7], 0).over, 0);  // nothing changed, not even the background
    const std::string file = overrides.config.string();
    for (const std::string& line : {file + ":5: scene.fov: expected a number from 5 to 120, got 500",
                                   file + ":6: scene.tilt: expected a number, got a string",
                                   "reload: " + file + " has 2 mistakes; keeping the running settings"})
        EXPECT_NE(run.log.find(line), std::string::npos) << line << " not in:\n" << run.log;
}

// Environments a reload adds are fetched while the show is idle, as at start, so that
// switching to one later shows at once instead of waiting for its decode.
TEST_F(Reload, EnvironmentsItAddsArePreloadedWhileIdle)
{
    Headless headless("surfaceless", {16, 16});
    SPHEREMAP_REQUIRE(headless);
    writeSettings(settingsText(environment("a", kAssets / "silver.png"), "[0.2, 0.4, 0.6]"));
    Settings running = resolveSettings(overrides, [](const std::string& w) { ADD_FAILURE() << w; });
    Stage stage(*headless.gl, running, [](const std::string& w) { ADD_FAILURE() << w; });
    Show show(stage.environmentCount(), 0.0);
    LoopOptions options;
    options.drawOnlyChanges = true;  // the kiosk: idle once the frame is up
    options.fixedTimestep = false;
    Loop loop(*headless.display, stage, show, options);
    bool applied = false;
    loop.onReload([&] { applied = reloadShow(overrides, running, stage, show); });
    const pthread_t loopThread = pthread_self();
    loop.onFrameDone([&](long frame, const ShowState&) {
        if (frame != 0) return;
        writeSettings(settingsText(environment("a", kAssets / "silver.png") + environment("b", kAssets / "matte.png") +
                                       environment("c", kAssets / "lights.png"),
                                   "[0.2, 0.4, 0.6]"));
        pthread_kill(loopThread, SIGHUP);
    });
    std::thread stopper([&] {
        // The reload, its frame and two maps read on the preload's worker while idle: under
        // the sanitizers on a busy machine that took more than 3 s.
        std::this_thread::sleep_for(std::chrono::seconds(10));
        pthread_kill(loopThread, SIGTERM);
    });
    loop.run();
    stopper.join();
    EXPECT_TRUE(applied);
    EXPECT_EQ(stage.environmentCount(), 3);
    EXPECT_FALSE(stage.preloadOne()) << "the loop left an environment the reload added unloaded";
}

TEST_F(Reload, KmsAndInputChangesAreNamedForARestart)
{
    Settings running;
    Settings next = running;
    EXPECT_TRUE(changesNeedingRestart(running, next).empty());
    next.kms.connector = "HDMI-A-2";
    next.input.gpioChip = "gpiochip4";
    next.rotationSpeed = 5;  // applies in place: not named
    next.background = glm::vec3(1.0f);
    EXPECT_EQ(changesNeedingRestart(running, next), (std::vector<std::string>{"[kms]", "[gpio]"}));
    next = running;
    next.input.buttons.pop_back();
    EXPECT_EQ(changesNeedingRestart(running, next), (std::vector<std::string>{"[[buttons]]"}));
    next = running;
    next.touch.gestures[Gesture::Tap].reset();
    EXPECT_EQ(changesNeedingRestart(running, next), (std::vector<std::string>{"[touch]"}));
}

// Without an onReload callback (render), SIGHUP stops the loop as SIGTERM does.
TEST(ReloadSignal, WithoutACallbackSighupStops)
{
    Headless headless("surfaceless", {16, 16});
    SPHEREMAP_REQUIRE(headless);
    Settings settings;
    settings.assets = kAssets;
    settings.mesh = "sphere";
    Stage stage(*headless.gl, settings, [](const std::string&) {});
    Show show(stage.environmentCount(), 0.0);
    LoopOptions options;
    options.maxFrames = 100;
    Loop loop(*headless.display, stage, show, options);
    loop.onFrameDone([&](long frame, const ShowState&) {
        if (frame == 2) pthread_kill(pthread_self(), SIGHUP);
    });
    EXPECT_EQ(loop.run(), 3);
    EXPECT_TRUE(loop.stoppedBySignal());
}

// The mask is read again when its file changed, and kept on the GPU when it did not.
TEST(ReloadMask, AChangedMaskIsReadAgain)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    const fs::path dir = fs::temp_directory_path() / ("spheremap-reload-mask-" + std::to_string(getpid()));
    fs::create_directories(dir);
    auto writeMask = [&](std::uint8_t value) {
        Image mask(8, 8);
        for (std::uint8_t& byte : mask.rgba) byte = value;
        writeImage(dir / "mask.png", mask);
    };
    Settings settings;
    settings.assets = kAssets;
    settings.mesh = "sphere";
    settings.mask = dir / "mask.png";
    ShowState rough;
    rough.roughness = true;
    std::vector<std::string> warnings;
    writeMask(0);
    Stage stage(*headless.gl, settings, [&](const std::string& w) { warnings.push_back(w); });
    auto frame = [&] {
        stage.draw(rough, {64, 48});
        return headless.read().rgba;
    };
    const auto polished = frame();
    stage.reload(settings);  // nothing changed
    EXPECT_EQ(frame(), polished);
    writeMask(255);
    stage.reload(settings);
    EXPECT_NE(frame(), polished) << "the new mask was not read";
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    fs::remove_all(dir);
}
