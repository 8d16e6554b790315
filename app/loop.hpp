// The one loop: poll() over the display's descriptors, the input sources and a signal
// fd; it turns edges into actions through the buttons, and readiness into frames. Every
// timer (debounce, hold, attract mode, stats, the display's re-probe) is a poll timeout.
// Nothing else sleeps.
#pragma once

#include <functional>
#include <vector>

#include "attract.hpp"
#include "buttons.hpp"
#include "display.hpp"
#include "input.hpp"
#include "scene.hpp"
#include "script.hpp"
#include "show.hpp"

namespace spheremap {

// Blocks SIGHUP for the rest of the process: a reload asked for while the show starts
// (decoding maps, waiting for a card) waits for the loop, which reads it, instead of
// ending the process. Call it first thing in a command whose loop has onReload.
void holdReloadSignal();

struct LoopOptions {
    long maxFrames = -1;        // stop after this many frames; -1 = until a signal
    bool fixedTimestep = true;  // frame N happens at N / fps: the same picture every run
    double fps = 60.0;
    std::vector<ScriptedAction> script;
    double statsInterval = 0.0;    // seconds between the display's stats lines; 0 = none
    double attractAfter = 0.0;     // attract mode: seconds with no press; 0 = off
    double attractInterval = 8.0;  // seconds between its environment changes
};

class Loop {
public:
    // Called after each frame is drawn, before it is shown: readback goes here.
    using FrameDone = std::function<void(long frame, const ShowState& state)>;
    // Called for every action applied, after the show took it (Screenshot is the
    // caller's to carry out).
    using OnAction = std::function<void(Action action, long frame)>;

    Loop(Display& display, Stage& stage, Show& show, LoopOptions options, std::vector<ButtonConfig> buttons = {});

    void addSource(InputSource& source) { sources_.push_back(&source); }
    void onFrameDone(FrameDone callback) { frameDone_ = std::move(callback); }
    void onAction(OnAction callback) { onAction_ = std::move(callback); }
    // Action::Reload (SIGHUP, a button, `ctl reload`): re-read the settings and apply
    // them. Without this callback SIGHUP stops the loop, as SIGTERM does.
    void onReload(std::function<void()> callback) { onReload_ = std::move(callback); }

    // Runs until maxFrames or SIGINT/SIGTERM (or SIGHUP without onReload); returns the
    // number of frames drawn.
    long run();
    bool stoppedBySignal() const { return stoppedBySignal_; }

private:
    void apply(Action action, long frame);
    void drawFrame(long frame, double now);
    int timeoutMs(double now, double nextStats) const;

    Display& display_;
    Stage& stage_;
    Show& show_;
    LoopOptions options_;
    Buttons buttons_;
    AttractMode attract_;
    std::vector<InputSource*> sources_;
    FrameDone frameDone_;
    OnAction onAction_;
    std::function<void()> onReload_;
    std::size_t nextScripted_ = 0;
    double lastTime_ = 0.0;
    bool stoppedBySignal_ = false;
};

}  // namespace spheremap
