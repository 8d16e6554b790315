// The KMS display against a fake card, GBM, EGL and virtual console (tests/fake_kms.hpp):
// a whole bring-up (three frames: a modeset and two page flips) and its teardown in the
// reverse order, then every acquisition step of it made to fail in turn. Whatever fails,
// the display either copes (says so) or throws one line naming the step; and either way
// every handle the fake gave out is released, the card and the terminal are closed, the
// screen shows the console's framebuffer again and the console is back in text mode
// with its keyboard mode. Leaks are counted by the fake and, under ./dev.sh sanitize,
// found by LeakSanitizer too (the fake's handles are heap allocations).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include "displays.hpp"
#include "kms_card_wait.hpp"
#include "fake_kms.hpp"

using namespace spheremap;

namespace {

struct BringUp {
    bool opened = false;
    int presented = 0;  // present() calls that returned
    std::string error;  // what the display threw, if it did
    std::string log;    // what it logged (stderr), and its notes
    bool showedOurs = false;  // the screen showed one of our framebuffers before the teardown
    glm::ivec2 size{0, 0};    // what the display said it draws at
    bool scaleApplied = false;  // the display (its plane) applies the render scale itself
};

// Opens the display, presents `frames` frames (completing each flip), tears it down.
BringUp bringUp(fake::Kms& kms, int frames = 3, const KmsSettings& settings = {})
{
    BringUp run;
    std::vector<std::string> notes;
    const Warn note = [&](const std::string& line) { notes.push_back(line); };
    testing::internal::CaptureStderr();
    {
        std::unique_ptr<Display> display;
        try {
            display = openKmsDisplay(settings, note, false);
            Reactor reactor;  // the loop's: the fake card's fd is always readable, so a turn takes the flip
            display->attach(reactor);
            run.opened = true;
            run.size = display->size();
            run.scaleApplied = display->renderScaleApplied();
            for (int frame = 0; frame < frames; ++frame) {
                if (!display->readyForFrame()) reactor.turn(false);
                display->present();
                ++run.presented;
            }
            if (!display->readyForFrame()) reactor.turn(false);
        } catch (const std::exception& e) {
            run.error = e.what();
        }
        run.showedOurs = kms.framebuffers.count(kms.screen) > 0;
        kms.injecting = false;  // releases do not fail
        kms.event("teardown");
        display.reset();
    }
    run.log = testing::internal::GetCapturedStderr();
    for (const auto& line : notes) run.log += "note: " + line + "\n";
    return run;
}

std::string join(const std::vector<std::string>& lines)
{
    std::string text;
    for (const auto& line : lines) text += "  " + line + "\n";
    return text;
}

// Nothing left behind, the screen and the console given back.
void expectCleanTeardown(const fake::Kms& kms)
{
    std::string live;
    for (const auto& [object, kind] : kms.live) live += " " + kind;
    EXPECT_TRUE(kms.live.empty()) << "handles never released:" << live;
    std::string fds;
    for (const auto& [fd, what] : kms.fds) fds += " " + what;
    EXPECT_TRUE(kms.fds.empty()) << "descriptors never closed:" << fds;
    EXPECT_TRUE(kms.framebuffers.empty()) << kms.framebuffers.size() << " framebuffers never removed";
    EXPECT_TRUE(kms.blobs.empty()) << kms.blobs.size() << " property blobs never destroyed";
    EXPECT_TRUE(kms.dumbBuffers.empty()) << kms.dumbBuffers.size() << " dumb buffers never destroyed";
    EXPECT_TRUE(kms.violations.empty()) << "misuses of the API:\n" << join(kms.violations);
#ifdef SPHEREMAP_SANITIZE
    EXPECT_LE(kms.eglInitialized, 1);  // egl_context.cpp skips eglTerminate in sanitizer builds
#else
    EXPECT_EQ(kms.eglInitialized, 0) << "eglTerminate missing";
#endif
    EXPECT_FALSE(kms.pendingFlip.has_value() && kms.framebuffers.count(kms.pendingFlip->fb));
    // Without the saved CRTC there is nothing to put back (the kernel blanks the screen
    // when our framebuffer goes, and fbcon takes over once the card is closed).
    if (kms.failStep != "drmModeGetCrtc") {
        EXPECT_EQ(kms.screen, fake::kConsoleFramebuffer) << "the console's framebuffer is not back";
    }
    EXPECT_EQ(kms.ttyMode, KD_TEXT) << "console left in graphics mode";
    EXPECT_EQ(kms.ttyKeyboard, K_UNICODE) << "console keyboard mode not restored";
    struct sigaction action {};
    sigaction(SIGTERM, nullptr, &action);
    EXPECT_EQ(action.sa_handler, SIG_DFL) << "the console's signal handler is still installed";
}

bool oneLine(const std::string& text) { return !text.empty() && text.find('\n') == std::string::npos; }

TEST(KmsFaults, BringsUpShowsFramesAndTearsDownInReverseOrder)
{
    fake::Kms kms;
    const BringUp run = bringUp(kms);
    ASSERT_TRUE(run.error.empty()) << run.error << "\n" << run.log;
    EXPECT_EQ(run.presented, 3);
    EXPECT_TRUE(run.showedOurs);
    EXPECT_GE(kms.vblanks, 2u) << "both page flips completed";
    EXPECT_NE(run.log.find("kms: card /dev/dri/card0 (fakedrm), connector HDMI-A-1, atomic modesetting, 4x multisampling, "
                           "console: graphics mode, keyboard off"),
              std::string::npos)
        << run.log;
    EXPECT_NE(run.log.find("first frame shown"), std::string::npos) << run.log;
    EXPECT_EQ(kms.ttyCalls, (std::vector<std::string>{"KDSETMODE KD_GRAPHICS", "KDSKBMODE K_OFF", "KDSKBMODE K_UNICODE",
                                                      "KDSETMODE KD_TEXT"}));
    expectCleanTeardown(kms);

    // Acquired in this order, released in the reverse one; the card (DRM master) is read
    // and kept open before all of them, and closed after the GBM device, before the
    // console is given back.
    const auto& events = kms.events;
    const int teardown = fake::indexOf(events, "teardown");
    const int cardOpen = fake::indexOf(events, "open /dev/dri/card0"), cardClose = fake::indexOf(events, "close /dev/dri/card0");
    EXPECT_EQ(std::count(events.begin(), events.end(), std::string("open /dev/dri/card0")), 1) << join(events);
    EXPECT_GE(cardOpen, 0) << join(events);
    EXPECT_LT(cardOpen, fake::indexOf(events, "open tty")) << join(events);
    EXPECT_GT(cardClose, fake::indexOf(events, "gbm_device_destroy", teardown)) << join(events);
    EXPECT_LT(cardClose, fake::indexOf(events, "KDSETMODE KD_TEXT", teardown)) << join(events);
    struct Pair {
        int acquired, released;
        const char* what;
    };
    std::vector<Pair> pairs = {
        {fake::indexOf(events, "open tty"), fake::indexOf(events, "close tty", teardown), "the terminal"},
        {fake::indexOf(events, "KDSETMODE KD_GRAPHICS"), fake::indexOf(events, "KDSETMODE KD_TEXT", teardown), "graphics mode"},
        {fake::indexOf(events, "gbm_create_device"), fake::indexOf(events, "gbm_device_destroy", teardown), "the GBM device"},
#ifndef SPHEREMAP_SANITIZE
        {fake::indexOf(events, "eglInitialize"), fake::indexOf(events, "eglTerminate", teardown), "the EGL display"},
#endif
        {fake::indexOf(events, "eglCreateContext"), fake::indexOf(events, "eglDestroyContext", teardown), "the EGL context"},
        {fake::indexOf(events, "gbm_surface_create"), fake::indexOf(events, "gbm_surface_destroy", teardown), "the GBM surface"},
        {fake::indexOf(events, "eglCreateWindowSurface"), fake::indexOf(events, "eglDestroySurface", teardown), "the EGL surface"},
    };
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        EXPECT_GE(pairs[i].acquired, 0) << pairs[i].what << " never acquired\n" << join(events);
        EXPECT_GT(pairs[i].released, teardown) << pairs[i].what << " never released\n" << join(events);
        if (i == 0) continue;
        EXPECT_GT(pairs[i].acquired, pairs[i - 1].acquired) << pairs[i].what << " acquired before " << pairs[i - 1].what;
        EXPECT_LT(pairs[i].released, pairs[i - 1].released) << pairs[i].what << " released after " << pairs[i - 1].what;
    }
    // The CRTC gets the console's framebuffer back before ours are removed (else the
    // kernel blanks it) and before the card is closed (master dropped).
    const int restored = fake::indexOf(events, "restore crtc", teardown);
    EXPECT_GT(restored, teardown) << join(events);
    EXPECT_LT(restored, fake::indexOf(events, "remove fb", teardown)) << join(events);
    EXPECT_EQ(fake::indexOf(events, "screen blanked"), -1) << join(events);
    EXPECT_LT(fake::indexOf(events, "destroy blob", teardown), fake::indexOf(events, "close /dev/dri/card0", teardown));
}

TEST(KmsFaults, LegacyModesettingWhereTheDriverRefusesAtomic)
{
    fake::Kms kms;
    kms.atomic = false;
    const BringUp run = bringUp(kms);
    ASSERT_TRUE(run.error.empty()) << run.error << "\n" << run.log;
    EXPECT_EQ(run.presented, 3);
    EXPECT_TRUE(run.showedOurs);
    EXPECT_GE(kms.vblanks, 2u);
    EXPECT_NE(run.log.find("legacy modesetting (the driver has no atomic modesetting)"), std::string::npos) << run.log;
    EXPECT_EQ(kms.calls.count("drmModeAtomicCommit"), 0u);
    EXPECT_GE(kms.calls["drmModePageFlip"], 2);
    expectCleanTeardown(kms);
}

// render_scale = 0.5 where the primary plane scales: buffers of half the mode's size each
// way, shown full screen by the plane (SRC_* != CRTC_*), asked first in a TEST_ONLY commit;
// the display applies the scale itself, so the app draws no upscale pass.
TEST(KmsFaults, ARenderScaleIsThePlanesWhereThePlaneScales)
{
    fake::Kms kms;
    kms.planeScales = true;
    KmsSettings settings;
    settings.renderScale.factor = 0.5;
    const BringUp run = bringUp(kms, 3, settings);
    ASSERT_TRUE(run.error.empty()) << run.error << "\n" << run.log;
    EXPECT_EQ(run.presented, 3);
    EXPECT_GE(kms.vblanks, 2u) << "both page flips completed";
    EXPECT_NE(run.log.find("kms: render scale 960x540 to 1920x1080 by the display plane"), std::string::npos) << run.log;
    EXPECT_EQ(kms.testCommits, 1);
    EXPECT_TRUE(run.scaleApplied);
    EXPECT_EQ(run.size, glm::ivec2(960, 540));
    EXPECT_EQ(kms.surfaceWidth, 960u);
    EXPECT_EQ(kms.surfaceHeight, 540u);
    EXPECT_EQ(kms.primaryShown.sourceWidth, 960u);
    EXPECT_EQ(kms.primaryShown.sourceHeight, 540u);
    EXPECT_EQ(kms.primaryShown.crtcWidth, 1920u);
    EXPECT_EQ(kms.primaryShown.crtcHeight, 1080u);
    expectCleanTeardown(kms);
}

// Where the plane refuses (bochs, virtio-gpu), or the test buffer cannot be made: buffers of
// the mode's size, shown 1:1, and the log says the GL pass upscales and why.
TEST(KmsFaults, ARenderScaleIsAGlPassWhereThePlaneCannotScale)
{
    for (const char* failing : {"", "drmModeCreateDumbBuffer"}) {
        SCOPED_TRACE(*failing ? failing : "the plane refuses");
        fake::Kms kms;
        kms.failStep = failing;
        kms.planeScales = *failing != 0;  // the plane would, but the check cannot be made
        KmsSettings settings;
        settings.renderScale.factor = 0.5;
        const BringUp run = bringUp(kms, 3, settings);
        ASSERT_TRUE(run.error.empty()) << run.error << "\n" << run.log;
        EXPECT_EQ(run.presented, 3);
        EXPECT_NE(run.log.find(*failing ? "kms: render scale 960x540 to 1920x1080 by a GL pass: a test buffer"
                                        : "kms: render scale 960x540 to 1920x1080 by a GL pass: the driver refused a "
                                          "scaling primary plane in a TEST_ONLY commit"),
                  std::string::npos)
            << run.log;
        EXPECT_FALSE(run.scaleApplied);
        EXPECT_EQ(run.size, glm::ivec2(1920, 1080));
        EXPECT_EQ(kms.surfaceWidth, 1920u);
        EXPECT_EQ(kms.primaryShown.sourceWidth, 1920u);
        EXPECT_EQ(kms.primaryShown.crtcWidth, 1920u);
        expectCleanTeardown(kms);
    }
}

// Another program is the card's DRM master (a display manager): the card is not ours from
// the moment it is opened, and the display says in one line who has it before it builds
// anything on the card; what it opened is closed again.
TEST(KmsFaults, ACardHeldByAnotherProgramIsSaidInOneLine)
{
    fake::Kms kms;
    kms.heldByAnother = true;
    const BringUp run = bringUp(kms, 1);
    EXPECT_TRUE(oneLine(run.error)) << run.error;
    EXPECT_EQ(run.error.rfind("kms: /dev/dri/card0 is in use by another program: none that this user may see", 0), 0u) << run.error;
    EXPECT_NE(run.error.find("sudo spheremap-kiosk enable"), std::string::npos) << run.error;
    EXPECT_EQ(kms.calls.count("gbm_create_device"), 0u) << "built on a card that is not ours";
    expectCleanTeardown(kms);
}

// The service waits for a held card in place (retryWhileHeld): each try opens the card
// anew, since a descriptor opened while another program was master never becomes master;
// once that program lets go, the next open is ours and the show comes up, with nothing
// left over from the tries before.
TEST(KmsFaults, AHeldCardIsOpenedAnewUntilItIsFree)
{
    fake::Kms kms;
    kms.heldByAnother = true;
    kms.heldForOpens = 2;  // two tries, each opening the card once
    std::unique_ptr<Display> display;
    ServiceNotifier notifier;
    testing::internal::CaptureStderr();
    const int tries = retryWhileHeld([&] { display = openKmsDisplay({}, [](const std::string&) {}, false); }, notifier,
                                     {std::chrono::milliseconds(1), std::chrono::milliseconds(1)});
    const std::string log = testing::internal::GetCapturedStderr();
    EXPECT_EQ(tries, 3) << log;
    ASSERT_TRUE(display);
    const auto opens = std::count(kms.events.begin(), kms.events.end(), std::string("open /dev/dri/card0"));
    EXPECT_EQ(opens, 3) << "not opened anew, once, for each try";
    EXPECT_EQ(std::count(kms.events.begin(), kms.events.end(), std::string("close /dev/dri/card0")), opens - 1)
        << "a try's card left open";
    EXPECT_NE(log.find("kms: /dev/dri/card0 is in use by another program"), std::string::npos) << log;
    EXPECT_NE(log.find("kms: /dev/dri/card0 is free after"), std::string::npos) << log;
    Reactor reactor;
    display->attach(reactor);
    display->present();  // the modeset: ours now
    EXPECT_TRUE(kms.violations.empty()) << join(kms.violations);
    kms.injecting = false;
    display.reset();
    expectCleanTeardown(kms);
}

// The descriptor that read the card is the one that shows on it. One closed and opened
// again loses DRM master to a child spawned meanwhile (the loads' decoder, started on a
// worker thread while the display comes up), whose copy of the first descriptor is master
// until that child execs: the start then took its own card for another program's.
TEST(KmsFaults, TheCardIsOpenedOnceSoASpawnedChildCannotTakeIt)
{
    fake::Kms kms;
    kms.childKeepsClosedMaster = true;
    const BringUp run = bringUp(kms, 1);
    EXPECT_TRUE(run.error.empty()) << run.error;
    EXPECT_EQ(std::count(kms.events.begin(), kms.events.end(), std::string("open /dev/dri/card0")), 1) << join(kms.events);
    expectCleanTeardown(kms);
}

// The service's start (waitForCard): the card its wait read is the one it shows on.
TEST(KmsFaults, TheServiceShowsOnTheDescriptorItsWaitRead)
{
    fake::Kms kms;
    kms.childKeepsClosedMaster = true;
    testing::internal::CaptureStderr();
    std::unique_ptr<Display> display;
    try {
        display = openKmsDisplay({}, [](const std::string&) {}, true);
    } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
    }
    const std::string log = testing::internal::GetCapturedStderr();
    ASSERT_TRUE(display) << log;
    EXPECT_EQ(log.find("in use by another program"), std::string::npos) << log;
    EXPECT_EQ(std::count(kms.events.begin(), kms.events.end(), std::string("open /dev/dri/card0")), 1) << join(kms.events);
    kms.injecting = false;
    display.reset();
    expectCleanTeardown(kms);
}

TEST(KmsFaults, NoVirtualConsoleLeavesTheTerminalAlone)
{
    fake::Kms kms;
    kms.virtualConsole = false;
    const BringUp run = bringUp(kms);
    ASSERT_TRUE(run.error.empty()) << run.error;
    EXPECT_EQ(run.presented, 3);
    EXPECT_NE(run.log.find("no virtual console on stdin"), std::string::npos) << run.log;
    EXPECT_TRUE(kms.ttyCalls.empty()) << join(kms.ttyCalls);
    expectCleanTeardown(kms);
}

// What each step's failure must lead to: `fatal`, an exception whose one line contains
// `said`; else the display copes, shows frames, and `said` is in its log or notes.
struct Expected {
    const char* step;
    int first, last;  // the calls of the step this is for; 0, 0: every call
    bool fatal;
    const char* said;
};

constexpr const char* kNoCard = "no DRM card with connectors (found: /dev/dri/card0 (fakedrm, no connectors))";
constexpr const char* kNoPrimary = "legacy modesetting (no primary plane found for the CRTC)";
constexpr const char* kNoProperty =
    "atomic modesetting failed (the driver lacks a standard atomic property); using legacy modesetting";
constexpr const char* kAtomicRefused = "atomic modesetting failed (drmModeAtomicCommit: Invalid argument); using legacy modesetting";
constexpr const char* kFlipRefused = "HDMI-A-1: page flip refused (drmModeAtomicCommit: Invalid argument); setting the mode again";

const Expected kExpected[] = {
    // The console (first: it comes back last).
    {"ioctl KDGKBMODE stdin", 0, 0, false, "stdin is a terminal but not a virtual console"},
    {"dup stdin", 0, 0, false, "console: untouched"},
    {"ioctl KDGKBMODE", 0, 0, false, "console: keyboard mode unreadable (Invalid argument), left alone"},
    {"ioctl KDSETMODE KD_GRAPHICS", 0, 0, false, "console: graphics mode refused, keyboard off"},
    {"ioctl KDSKBMODE K_OFF", 0, 0, false, "console: graphics mode, keyboard mode refused (Operation not permitted)"},
    // The card, its connector and a CRTC.
    {"opendir /dev/dri", 0, 0, true, "no DRM card with connectors (found: no /dev/dri/card*)"},
    {"open /dev/dri/card0", 1, 1, true, "/dev/dri/card0: Permission denied (add the user to the 'video' group)"},
    {"drmGetVersion", 0, 0, false, "kms: card /dev/dri/card0 (), connector HDMI-A-1"},
    {"drmModeGetResources", 1, 1, true, kNoCard},
    {"drmModeGetConnector", 1, 1, true, kNoCard},
    {"open /dev/dri/card0", 2, 2, true, "/dev/dri/card0: Permission denied"},
    {"drmModeGetResources", 2, 2, true, "/dev/dri/card0: no CRTC can drive HDMI-A-1"},
    {"drmModeGetConnector", 2, 2, true, "/dev/dri/card0: no CRTC can drive HDMI-A-1"},
    {"drmModeGetEncoder", 1, 1, false, "first frame shown"},  // the CRTC is found through the encoder list
    // Atomic: caps, the primary plane, the properties; each falls back to legacy.
    {"drmSetClientCap UNIVERSAL_PLANES", 0, 0, false, "legacy modesetting (the driver has no atomic modesetting)"},
    {"drmSetClientCap ATOMIC", 0, 0, false, "legacy modesetting (the driver has no atomic modesetting)"},
    {"drmModeGetResources", 3, 3, false, kNoPrimary},
    {"drmModeGetPlaneResources", 0, 0, false, kNoPrimary},
    {"drmModeGetPlane", 1, 1, false, "atomic modesetting,"},  // the overlay plane, not wanted anyway
    {"drmModeGetPlane", 2, 2, false, kNoPrimary},
    {"drmModeObjectGetProperties", 1, 1, false, "atomic modesetting,"},
    {"drmModeObjectGetProperties", 2, 2, false, kNoPrimary},
    {"drmModeObjectGetProperties", 3, 5, false, kNoProperty},  // the connector's, the CRTC's, the plane's
    {"drmModeGetProperty", 1, 11, false, "atomic modesetting,"},
    {"drmModeGetProperty", 12, 12, false, kNoPrimary},
    {"drmModeGetProperty", 13, 15, false, kNoProperty},  // the connector's CRTC_ID, the CRTC's MODE_ID and ACTIVE
    {"drmModeGetProperty", 16, 16, false, "atomic modesetting,"},  // the plane's type, not used in commits
    {"drmModeGetProperty", 17, 26, false, kNoProperty},
    // GBM and EGL.
    {"gbm_create_device", 0, 0, true, "/dev/dri/card0: gbm_create_device failed"},
    {"eglGetProcAddress eglGetPlatformDisplayEXT", 0, 0, true, "EGL has no eglGetPlatformDisplayEXT"},
    {"eglGetPlatformDisplayEXT", 0, 0, true, "eglGetPlatformDisplayEXT on GBM failed (EGL error 0x300c)"},
    {"eglInitialize", 0, 0, true, "eglInitialize on GBM failed (EGL error 0x3001)"},
    {"eglBindAPI", 0, 0, true, "eglBindAPI (OpenGL ES) failed (EGL error 0x300c)"},
    {"eglChooseConfig", 0, 0, true, "eglChooseConfig failed (EGL error 0x3004)"},
    {"eglGetConfigAttrib", 1, 1, false, "4x multisampling"},  // the ARGB config, not wanted anyway
    {"eglGetConfigAttrib", 2, 2, false, "no multisampling"},   // then the same without multisampling
    {"eglCreateContext", 0, 0, true, "eglCreateContext (GLES 2) failed (EGL error 0x3003)"},
    {"eglMakeCurrent without a surface", 0, 0, true, "eglMakeCurrent without a surface failed (EGL error 0x3002)"},
    {"drmModeGetCrtc", 0, 0, false, "first frame shown"},  // nothing to restore: the screen is not put back
    {"gbm_surface_create", 0, 0, true, "gbm_surface_create failed"},
    {"eglCreateWindowSurface", 0, 0, true, "eglCreateWindowSurface failed (EGL error 0x3003)"},
    {"eglMakeCurrent", 0, 0, true, "eglMakeCurrent failed (EGL error 0x3002)"},
    // The frames: buffers, framebuffers, the modeset and the flips.
    {"eglSwapBuffers", 0, 0, true, "eglSwapBuffers failed (EGL error 0x3003)"},
    {"gbm_surface_lock_front_buffer", 0, 0, true, "gbm_surface_lock_front_buffer failed"},
    {"drmModeAddFB2", 0, 0, true, "drmModeAddFB2 failed: No space left on device"},
    {"drmModeCreatePropertyBlob", 0, 0, false,
     "atomic modesetting failed (drmModeCreatePropertyBlob: Cannot allocate memory); using legacy modesetting"},
    {"drmModeAtomicAlloc", 1, 1, false, kAtomicRefused},
    {"drmModeAtomicAlloc", 2, 99, false, kFlipRefused},
    {"drmModeAtomicCommit", 1, 1, false, kAtomicRefused},
    {"drmModeAtomicCommit", 2, 99, false, kFlipRefused},
    {"drmModeSetCrtc", 1, 1, true, "/dev/dri/card0: modeset on HDMI-A-1 failed: drmModeSetCrtc: Invalid argument"},
    {"drmModePageFlip", 0, 0, false, "HDMI-A-1: page flip refused (drmModePageFlip: Invalid argument); setting the mode again"},
};

const Expected* expectationFor(const std::string& step, int occurrence)
{
    for (const auto& expected : kExpected)
        if (step == expected.step && (expected.first == 0 || (occurrence >= expected.first && occurrence <= expected.last)))
            return &expected;
    return nullptr;
}

// Every step of a clean bring-up, each call of it, made to fail alone.
void failEachStepInTurn(bool atomic)
{
    std::map<std::string, int> calls;
    std::vector<std::string> steps;
    {
        fake::Kms clean;
        clean.atomic = atomic;
        ASSERT_TRUE(bringUp(clean).error.empty());
        calls = clean.calls;
        steps = clean.steps;
    }
    ASSERT_GE(steps.size(), 30u) << "the fake saw too few steps to be the real bring-up";
    for (const auto& step : steps)
        for (int occurrence = 1; occurrence <= calls[step]; ++occurrence) {
            const std::string name = step + "#" + std::to_string(occurrence);
            SCOPED_TRACE(name);
            fake::Kms kms;
            kms.atomic = atomic;
            kms.failStep = step;
            kms.failOccurrence = occurrence;
            const BringUp run = bringUp(kms);
            EXPECT_TRUE(kms.injected);
            const Expected* expected = expectationFor(step, occurrence);
            if (!expected) {
                ADD_FAILURE() << "no expectation for a failing " << name << "; it led to: "
                              << (run.error.empty() ? "no error" : run.error) << "\n" << run.log;
            } else if (expected->fatal) {
                EXPECT_TRUE(oneLine(run.error)) << "'" << run.error << "'";
                EXPECT_NE(run.error.find(expected->said), std::string::npos) << run.error;
            } else {
                EXPECT_TRUE(run.error.empty()) << run.error;
                EXPECT_GE(run.presented, 1);
                EXPECT_NE(run.log.find(expected->said), std::string::npos) << "expected '" << expected->said << "' in\n" << run.log;
            }
            expectCleanTeardown(kms);
        }
    std::string summary;
    int total = 0;
    for (const auto& step : steps) summary += " " + step + "×" + std::to_string(calls[step]), total += calls[step];
    std::cout << (atomic ? "atomic" : "legacy") << ": " << total << " calls of " << steps.size()
              << " steps each failed alone:" << summary << std::endl;
}

TEST(KmsFaults, EachAtomicBringUpStepFailingAloneLeaksNothingAndRestoresTheConsole) { failEachStepInTurn(true); }

TEST(KmsFaults, EachLegacyBringUpStepFailingAloneLeaksNothingAndRestoresTheConsole) { failEachStepInTurn(false); }

}  // namespace
