// The show's first frame does not wait for a model's decoder: it draws the built-in torus
// knot, says so in one line, and the model takes its place when the decoder's worker
// reports through the fd the loop polls, with no empty frame between. A decoder that
// crashes meanwhile is one warning line naming the file, and the built-in mesh stays.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <pthread.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include "decoder.hpp"
#include "decoder_misbehaviour.hpp"
#include "display.hpp"
#include "headless.hpp"
#include "loop.hpp"
#include "stage.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

const glm::ivec2 kSize{96, 72};

// Pixels the object covers: those unlike the corner, which is background.
long objectPixels(const Image& image)
{
    const std::uint8_t* corner = image.pixel(0, 0);
    long count = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const std::uint8_t* p = image.pixel(x, y);
            int worst = 0;
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(p[c]) - int(corner[c])));
            count += worst > 8;
        }
    return count;
}

Settings showSettings(const std::string& mesh)
{
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    settings.mesh = mesh;
    settings.rotationSpeed = 0;  // a still object: each mesh covers the same pixels every frame
    return settings;
}

// The object's cover with `mesh` in place from the start.
long referenceCover(const Headless& headless, const std::string& mesh)
{
    Stage stage(*headless.gl, showSettings(mesh), [](const std::string& w) { ADD_FAILURE() << w; });
    stage.draw(ShowState{}, kSize);
    return objectPixels(headless.read());
}

// An OBJ file the decoder is pointed at (a misbehaving one never reads it).
std::filesystem::path writeModel()
{
    const auto folder = std::filesystem::temp_directory_path() / ("spheremap-startup-" + std::to_string(getpid()));
    std::filesystem::create_directories(folder);
    const auto path = folder / "tetra.obj";
    std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    return path;
}

// The show's loop over `stage` until `stopWhen` says so (a loop that never stops fails
// after 20 s instead of hanging); each frame's object cover.
std::vector<long> runShow(const Headless& headless, Stage& stage, const std::function<bool(long, long)>& stopWhen)
{
    Show show(stage.environmentCount(), 0.0, ShowState{});
    LoopOptions options;
    options.fixedTimestep = false;
    Loop loop(*headless.display, stage, show, options);
    std::vector<long> covers;
    const auto began = std::chrono::steady_clock::now();
    bool stopping = false;
    loop.onFrameDone([&](long frame, const ShowState&) {
        covers.push_back(objectPixels(headless.read()));
        const bool late = std::chrono::steady_clock::now() - began > std::chrono::seconds(20);
        if (!stopping && (late || stopWhen(frame, covers.back()))) {
            stopping = true;
            pthread_kill(pthread_self(), SIGTERM);  // pending until the loop reads it
        }
    });
    loop.run();
    EXPECT_TRUE(loop.stoppedBySignal());
    return covers;
}

void waitForJob(int fd)
{
    pollfd ready{fd, POLLIN, 0};
    ASSERT_EQ(poll(&ready, 1, 20000), 1) << "a start-up job did not end";
}

}  // namespace

TEST(LoopStartup, AWorkerThreadTakesNoSignalsThatAreTheLoops)
{
    BackgroundJob<sigset_t> job([] {
        sigset_t mask;
        pthread_sigmask(SIG_BLOCK, nullptr, &mask);
        return mask;
    });
    waitForJob(job.fd());
    const sigset_t mask = job.take();
    for (const int signal : {SIGTERM, SIGINT, SIGHUP}) EXPECT_TRUE(sigismember(&mask, signal)) << signal;
    sigset_t mine;
    pthread_sigmask(SIG_BLOCK, nullptr, &mine);
    EXPECT_FALSE(sigismember(&mine, SIGTERM)) << "the owner's mask is as it was";
}

TEST(LoopStartup, TheFirstFrameShowsTheBuiltInMeshAndTheModelFollowsWithoutAnEmptyFrame)
{
    Headless headless("surfaceless", kSize);
    SPHEREMAP_REQUIRE(headless);
    const long knot = referenceCover(headless, "torus-knot"), sphere = referenceCover(headless, "sphere");
    ASSERT_GT(std::abs(knot - sphere), knot / 10) << "the two meshes must look different for this test to mean anything";

    // A slow decoder the test controls: the model (a sphere) comes when the gate opens.
    const Settings settings = showSettings(writeModel().string());
    StageStart start = beginStage(showSettings("sphere"), 0);  // the maps, read as the show reads them
    std::promise<void> gate;
    std::shared_future<void> opened = gate.get_future().share();
    start.mesh = std::make_unique<BackgroundJob<StageStart::MeshLoad>>([opened] {
        opened.wait_for(std::chrono::seconds(20));  // a stage that waits for it fails below, it does not hang
        return StageStart::MeshLoad{makeNamedMesh("sphere"), {}};
    });
    std::vector<std::string> warnings;
    ::testing::internal::CaptureStderr();
    Stage stage(*headless.gl, settings, [&](const std::string& w) { warnings.push_back(w); }, std::move(start),
                Arrival::MayFollow);
    const std::string said = ::testing::internal::GetCapturedStderr();
    EXPECT_NE(said.find("still being decoded; showing the built-in torus knot"), std::string::npos) << said;
    ASSERT_GE(stage.pendingMeshFd(), 0);

    long swappedAt = -1;
    const auto covers = runShow(headless, stage, [&](long frame, long cover) {
        if (frame == 2) gate.set_value();  // three frames drawn while the "decoder" ran
        if (swappedAt < 0 && cover != knot) swappedAt = frame;
        return swappedAt >= 0 && frame >= swappedAt + 2;
    });
    ASSERT_GE(covers.size(), 4u);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(covers[i], knot) << "frame " << i;
    EXPECT_GE(swappedAt, 3);
    for (long frame = 0; frame < long(covers.size()); ++frame) EXPECT_GT(covers[std::size_t(frame)], 0) << "frame " << frame;
    EXPECT_EQ(covers.back(), sphere);
    EXPECT_EQ(stage.pendingMeshFd(), -1);
    EXPECT_TRUE(warnings.empty());
    std::filesystem::remove_all(std::filesystem::path(settings.mesh).parent_path());
}

// With the real child decoder: one that sleeps (past any show's patience) and one that crashes,
// as spheremap-faulty's children do when $SPHEREMAP_DECODER_TEST asks (decoder_misbehaviour.hpp).
class LoopStartupDecoder : public ::testing::Test {
protected:
    void SetUp() override
    {
        SPHEREMAP_REQUIRE(headless);
        spheremap::testing::useTestDecoderFaults();
        if (!childDecoderEnabled()) useChildDecoder(SPHEREMAP_FAULTY_BINARY);  // set once: a sleeping job still reads it
        knot = referenceCover(headless, "torus-knot");
    }
    // The stage as the show makes it, its mesh decoded by a child told to `misbehave`.
    // The maps are read first, without it: they must not fall back too.
    std::unique_ptr<Stage> misbehavingStage(const char* misbehave)
    {
        StageStart start = beginStage(showSettings("sphere"), 0);
        waitForJob(start.images->fd());
        setenv("SPHEREMAP_DECODER_TEST", misbehave, 1);
        model = writeModel();
        start.mesh = beginMeshLoad(model.string());
        auto stage = std::make_unique<Stage>(*headless.gl, showSettings(model.string()),
                                             [this](const std::string& w) { warnings.push_back(w); }, std::move(start),
                                             Arrival::MayFollow);
        return stage;
    }
    void TearDown() override
    {
        unsetenv("SPHEREMAP_DECODER_TEST");  // the jobs read it when they began
        unsetenv("SPHEREMAP_CACHE");         // a test that stopped early leaves none set
        if (!model.empty()) std::filesystem::remove_all(model.parent_path());
    }

    Headless headless{"surfaceless", kSize};
    long knot = 0;
    std::filesystem::path model;
    std::vector<std::string> warnings;
};

TEST_F(LoopStartupDecoder, ASleepingDecoderDoesNotHoldBackTheFirstFrame)
{
    const auto began = std::chrono::steady_clock::now();
    const auto stage = misbehavingStage("sleep");
    ASSERT_GE(stage->pendingMeshFd(), 0) << "the sleeping decoder cannot have finished";
    const auto covers = runShow(headless, *stage, [&](long frame, long) { return frame >= 5; });
    // The decoder's wall limit is 30 s; the show was up long before.
    EXPECT_LT(std::chrono::steady_clock::now() - began, std::chrono::seconds(10));
    ASSERT_EQ(covers.size(), 6u);
    for (const long cover : covers) EXPECT_EQ(cover, knot);
    EXPECT_GE(stage->pendingMeshFd(), 0);  // still decoding: the stage lets it end by itself
    EXPECT_TRUE(warnings.empty());
}

TEST_F(LoopStartupDecoder, ADecoderThatCrashesIsOneWarningAndTheBuiltInMeshStays)
{
    const auto stage = misbehavingStage("crash");
    const bool pendingAtFirstFrame = stage->pendingMeshFd() >= 0;
    long reportedAt = -1;
    const auto covers = runShow(headless, *stage, [&](long frame, long) {
        if (reportedAt < 0 && !warnings.empty()) reportedAt = frame;
        return reportedAt >= 0 && frame >= reportedAt + 3;
    });
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find(model.string()), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("showing the built-in torus knot"), std::string::npos) << warnings[0];
    if (pendingAtFirstFrame) {
        EXPECT_GE(reportedAt, 0) << "the crash was reported through the loop";
    }
    ASSERT_GE(covers.size(), 3u);
    for (const long cover : covers) EXPECT_EQ(cover, knot);
    EXPECT_EQ(stage->pendingMeshFd(), -1);
}

// A reload to a new model does not stop the show while it is decoded: the object shown
// before stays, frame after frame, until the model arrives through the loop.
TEST_F(LoopStartupDecoder, AReloadToANewModelKeepsTheShowGoingWhileItIsDecoded)
{
    setenv("SPHEREMAP_CACHE", "off", 1);  // decoded by the child every time, and stored nowhere
    model = writeModel();
    const long tetra = referenceCover(headless, model.string());
    ASSERT_GT(std::abs(knot - tetra), knot / 10) << "the two meshes must look different for this test to mean anything";
    Stage stage(*headless.gl, showSettings("torus-knot"), [this](const std::string& w) { warnings.push_back(w); });
    stage.draw(ShowState{}, kSize);  // the show is on (its maps and mask read) before the reload

    setenv("SPHEREMAP_DECODER_TEST", "busy", 1);  // the child works 2.5 s before it decodes
    const auto began = std::chrono::steady_clock::now();
    stage.reload(showSettings(model.string()));
    EXPECT_LT(std::chrono::steady_clock::now() - began, std::chrono::seconds(1)) << "the reload waited for the decoder";
    ASSERT_GE(stage.pendingMeshFd(), 0);

    long swappedAt = -1;
    const auto covers = runShow(headless, stage, [&](long frame, long cover) {
        if (swappedAt < 0 && cover != knot) swappedAt = frame;
        return swappedAt >= 0 && frame >= swappedAt + 2;
    });
    unsetenv("SPHEREMAP_CACHE");
    ASSERT_GE(swappedAt, 2) << "frames were drawn while the model was decoded";
    for (long frame = 0; frame < swappedAt; ++frame) EXPECT_EQ(covers[std::size_t(frame)], knot) << "frame " << frame;
    EXPECT_EQ(covers.back(), tetra);
    EXPECT_EQ(stage.pendingMeshFd(), -1);
    EXPECT_TRUE(warnings.empty());
}

// A reload to a model that is refused keeps the object on screen: one line says why, and
// the built-in one does not stand in for the model that was there.
TEST_F(LoopStartupDecoder, AReloadToARefusedModelKeepsTheObjectOnScreen)
{
    setenv("SPHEREMAP_CACHE", "off", 1);  // decoded by the child every time, and stored nowhere
    model = writeModel();
    const long tetra = referenceCover(headless, model.string());
    ASSERT_GT(std::abs(knot - tetra), knot / 10) << "the two meshes must look different for this test to mean anything";
    Stage stage(*headless.gl, showSettings(model.string()), [this](const std::string& w) { warnings.push_back(w); });
    stage.draw(ShowState{}, kSize);
    ASSERT_EQ(objectPixels(headless.read()), tetra);

    const auto refused = model.parent_path() / "points.obj";  // vertices, no faces: nothing to draw
    std::ofstream(refused) << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    stage.reload(showSettings(refused.string()));
    long reportedAt = -1;
    const auto covers = runShow(headless, stage, [&](long frame, long) {
        if (reportedAt < 0 && !warnings.empty()) reportedAt = frame;
        return reportedAt >= 0 && frame >= reportedAt + 2;
    });
    unsetenv("SPHEREMAP_CACHE");
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find(refused.string()), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("keeping the object on screen"), std::string::npos) << warnings[0];
    for (long frame = 0; frame < long(covers.size()); ++frame)
        EXPECT_EQ(covers[std::size_t(frame)], tetra) << "frame " << frame;
    EXPECT_EQ(stage.pendingMeshFd(), -1);
}

// A display that flips as KMS does: after present() it is busy until a timer, standing in
// for the vblank 16 ms later, fires through its fd.
class FlippingScreen final : public Display {
public:
    explicit FlippingScreen(const Headless& headless)
        : headless_(headless), timer_(timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK))
    {
    }
    ~FlippingScreen() override { close(timer_); }
    std::string name() const override { return "flipping"; }
    glm::ivec2 size() const override { return headless_.display->size(); }
    GetProcAddress procAddress() const override { return headless_.display->procAddress(); }
    bool offscreen() const override { return false; }
    void present() override
    {
        itimerspec vblank{};
        vblank.it_value.tv_nsec = 16'000'000;
        timerfd_settime(timer_, 0, &vblank, nullptr);
        pending_ = true;
    }
    bool readyForFrame() const override { return !pending_; }
    void attach(Reactor& reactor) override
    {
        reactor.watchReadable([this] { return timer_; }, [this](int) {
            std::uint64_t expirations = 0;
            if (read(timer_, &expirations, sizeof expirations) == sizeof expirations) pending_ = false;
        });
    }

private:
    const Headless& headless_;
    int timer_;
    bool pending_ = false;
};

// The environments not yet loaded are read on a worker while the show turns: one whose
// decoder takes seconds holds back no flip.
TEST_F(LoopStartupDecoder, ASlowEnvironmentIsReadWhileTheShowTurns)
{
    setenv("SPHEREMAP_CACHE", "off", 1);  // every map decoded by the child
    Settings settings = showSettings("sphere");
    settings.rotationSpeed = 30;  // a frame wanted on every vblank
    StageStart start = beginStage(settings, 0);
    waitForJob(start.images->fd());  // the start environment read as usual
    setenv("SPHEREMAP_DECODER_TEST", "busy", 1);  // each later map: 2.5 s of work, then decoded
    Stage stage(*headless.gl, settings, [this](const std::string& w) { warnings.push_back(w); }, std::move(start));
    ASSERT_GT(stage.environmentCount(), 1);
    FlippingScreen screen(headless);
    Show show(stage.environmentCount(), settings.rotationSpeed, ShowState{});
    LoopOptions options;
    options.fixedTimestep = false;
    Loop loop(screen, stage, show, options);
    std::vector<std::chrono::steady_clock::time_point> frames;
    const pthread_t loopThread = pthread_self();
    loop.onFrameDone([&](long, const ShowState&) { frames.push_back(std::chrono::steady_clock::now()); });
    std::thread stopper([&] {
        std::this_thread::sleep_for(std::chrono::seconds(4));  // past the first slow map's decode
        pthread_kill(loopThread, SIGTERM);
    });
    loop.run();
    stopper.join();
    unsetenv("SPHEREMAP_CACHE");
    ASSERT_GE(frames.size(), 2u);
    std::chrono::steady_clock::duration longest{};
    for (std::size_t i = 1; i < frames.size(); ++i) longest = std::max(longest, frames[i] - frames[i - 1]);
    EXPECT_LT(longest, std::chrono::milliseconds(1000)) << "a frame waited for a map being read";
    EXPECT_GT(frames.size(), 40u) << "the show did not keep turning";
    EXPECT_TRUE(warnings.empty());
    EXPECT_GE(stage.preloadFd(), 0) << "the slow maps cannot all be in yet";
}
