// The soak: a long headless run through the real loop, an action every few frames, and the
// scene (every environment, the mask, the mesh) loaded and dropped round after round.
// After a warm-up round, resident memory, open file descriptors and live GL objects must
// stay flat. SPHEREMAP_SOAK_FRAMES sets the length (default 20000 frames at 160x120).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "headless.hpp"
#include "loop.hpp"
#include "stage.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

long residentKilobytes()
{
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
    return -1;
}

long openFds()
{
    long count = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) ++count;
    return count;
}

// Live GL names of every kind the renderer makes. GLES2 hands out small integers, so a
// scan of the first few thousand finds every object a leak would leave behind.
long liveGlObjects(const GlApi& gl)
{
    long count = 0;
    for (GLuint name = 1; name <= 4096; ++name)
        count += gl.IsTexture(name) + gl.IsBuffer(name) + gl.IsProgram(name) + gl.IsShader(name) +
                 gl.IsFramebuffer(name) + gl.IsRenderbuffer(name);
    return count;
}

// An action every 7 frames, cycling through all that change the picture.
std::vector<ScriptedAction> everyFewFrames(long frames)
{
    const Action cycle[] = {Action::NextEnvironment, Action::ToggleRoughness, Action::PreviousEnvironment,
                            Action::PauseRotation, Action::NextEnvironment, Action::PauseRotation};
    std::vector<ScriptedAction> script;
    for (long f = 3, i = 0; f < frames; f += 7, ++i) script.push_back({f, cycle[i % 6]});
    return script;
}

struct Sample {
    long rssKb, fds, glObjects;
};

}  // namespace

TEST(Soak, MemoryDescriptorsAndGlObjectsStayFlat)
{
    Headless headless("surfaceless", {160, 120});
    SPHEREMAP_REQUIRE(headless);
    const char* configured = std::getenv("SPHEREMAP_SOAK_FRAMES");
    const long total = configured ? std::max(1000L, std::atol(configured)) : 20000L;
    constexpr int kRounds = 10;
    const long perRound = total / kRounds;

    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    std::vector<Sample> samples;
    long drawn = 0, warnings = 0;
    for (int round = 0; round < kRounds; ++round) {
        {
            Stage stage(*headless.gl, settings, [&](const std::string&) { ++warnings; });
            Show show(stage.environmentCount(), settings.rotationSpeed, ShowState{});
            LoopOptions options;
            options.maxFrames = perRound;
            options.script.actions = everyFewFrames(perRound);
            Loop loop(*headless.display, stage, show, options);
            // No read-back until the round's last frame: a `render` of many frames reads
            // back only its last one, so nothing else paces the queued GPU work.
            long earlyRssKb = 0, lateRssKb = 0;
            loop.onFrameDone([&](long frame, const ShowState&) {
                if (frame == perRound / 5) earlyRssKb = residentKilobytes();
                if (frame != perRound - 1) return;
                lateRssKb = residentKilobytes();
                EXPECT_EQ(headless.read().width, 160);
            });
            drawn += loop.run();
            if (round > 0) {
                EXPECT_LT(lateRssKb - earlyRssKb, 8 * 1024)
                    << "round " << round << ": resident memory grows within a run, from " << earlyRssKb / 1024 << " MB to "
                    << lateRssKb / 1024 << " MB";
            }
        }  // the stage and everything it loaded is dropped here
        samples.push_back({residentKilobytes(), openFds(), liveGlObjects(*headless.gl)});
        std::printf("soak: round %d: %ld frames, RSS %.1f MB, %ld fds, %ld GL objects\n", round, drawn,
                    samples.back().rssKb / 1024.0, samples.back().fds, samples.back().glObjects);
    }
    EXPECT_EQ(drawn, perRound * kRounds);
    EXPECT_EQ(warnings, 0);
    // Round 0 is the warm-up (driver caches, the JIT, the texture cache); from round 1 on
    // nothing may accumulate. 8 MB over nine rounds is far below one leaked map per round
    // (a 512x512 RGBA map is 1 MB) or 60 KB a frame of queued llvmpipe work (~100 MB).
    const Sample& warm = samples[1];
    const Sample& last = samples.back();
    EXPECT_EQ(last.fds, warm.fds) << "file descriptors leak";
    EXPECT_EQ(last.glObjects, warm.glObjects) << "GL objects leak";
    EXPECT_LT(last.rssKb - warm.rssKb, 8 * 1024) << "resident memory grows: " << warm.rssKb / 1024 << " MB after the warm-up, "
                                                 << last.rssKb / 1024 << " MB at the end";
}
