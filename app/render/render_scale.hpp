// The render scale: the size the scene is drawn at, and `auto`, which picks a scale from
// the measured frame intervals so a frame fits the display's refresh.
#pragma once

#include <string>

#include <glm/glm.hpp>

namespace spheremap {

// The largest offscreen picture, per side: 8192² RGBA is 256 MB to read back and write,
// about what a 2-core board can afford; larger sizes took minutes and gigabytes and made
// PNGs other readers refuse. The settings file and --size share this limit.
constexpr int kMaxOffscreenSide = 8192;
// The smallest render scale, a fraction of each side; the settings file and
// --render-scale share it (below it the picture is a blur).
constexpr double kMinRenderScale = 0.25;
// How large the scene is drawn before it is shown at the screen's size ([kms]
// render_scale, render_size): a fraction of each side, a fixed size, or auto (from the
// frame times: AutoScale below). Headless `render` and `bench` take it too.
struct RenderScale {
    double factor = 1.0;     // 0.25 to 1 of each side
    glm::ivec2 size{0, 0};   // when set, wins over factor
    bool automatic = false;  // factor chosen at run time
};

// "1920x1080" -> {1920, 1080}; {0, 0} if it is not WIDTHxHEIGHT with sides 1 to 8192.
glm::ivec2 parseRenderSize(const std::string& text);

// The --render-scale flag: a number from 0.25 to 1, "auto", or WIDTHxHEIGHT. Throws
// InputError naming the flag.
RenderScale parseRenderScale(const std::string& text);

// The size to draw at for a screen of `full` pixels: render_size (never larger than the
// screen), else each side times `factor`, rounded, at least 1.
glm::ivec2 renderSizeFor(glm::ivec2 full, const RenderScale& scale, double factor);

// Auto: steps down a ladder of scales when frames miss the refresh, and back up when
// they have fitted for a while. Fed one frame interval at a time (the time from one
// frame's start to the next, which on KMS is paced by the page flips):
// - a frame misses when its interval is over 1.5 refresh periods (a vblank was missed);
// - every 60 frames (a window), more than 6 misses steps the scale down one rung;
// - 5 windows in a row without a miss step it up one rung, unless that rung was left
//   for missing frames: then it is retried only after a hold-off that starts at 30
//   windows and doubles each time it misses again (up to 960), so a scale at the edge
//   settles instead of flickering between two sizes.
class AutoScale {
public:
    static constexpr double kLadder[] = {1.0, 0.75, 0.5, 0.35, 0.25};
    static constexpr int kRungs = int(sizeof kLadder / sizeof kLadder[0]);
    static constexpr int kWindow = 60, kMissesToStepDown = 6, kCleanWindowsToStepUp = 5;

    // Returns true when the factor changed.
    bool frame(double intervalSeconds, double refreshPeriodSeconds);
    double factor() const { return kLadder[rung_]; }

private:
    int rung_ = 0;
    int framesInWindow_ = 0, missesInWindow_ = 0, cleanWindows_ = 0;
    int holdOff_[kRungs] = {};      // windows to wait before stepping up to each rung
    int nextHoldOff_[kRungs] = {};  // the hold-off each rung gets when it misses again
};

}  // namespace spheremap
