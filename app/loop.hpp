// The one loop: poll() over the display's descriptors, input sources and a signal fd;
// it turns what arrives into actions, and readiness into frames. Nothing else sleeps.
#pragma once

#include <functional>
#include <vector>

#include "display.hpp"
#include "scene.hpp"
#include "script.hpp"
#include "show.hpp"

namespace spheremap {

// Something the loop watches that yields actions (keys, buttons: the input issue adds them).
class ActionSource {
public:
    virtual ~ActionSource() = default;
    virtual int fd() const = 0;
    // Called when fd() is readable; appends what happened at time `now` (seconds).
    virtual void read(double now, std::vector<Action>& actions) = 0;
};

struct LoopOptions {
    long maxFrames = -1;       // stop after this many frames; -1 = until a signal
    bool fixedTimestep = true; // frame N happens at N / fps: the same picture every run
    double fps = 60.0;
    std::vector<ScriptedAction> script;
    double statsInterval = 0.0;  // seconds between the display's stats lines; 0 = none
};

class Loop {
public:
    // Called after each frame is drawn, before it is shown: offscreen readback goes here.
    using FrameDone = std::function<void(long frame, const ShowState& state)>;
    // Called for actions the show does not handle itself (Screenshot).
    using OnAction = std::function<void(Action action, long frame)>;

    Loop(Display& display, Stage& stage, Show& show, LoopOptions options);

    void addSource(ActionSource& source) { sources_.push_back(&source); }
    void onFrameDone(FrameDone callback) { frameDone_ = std::move(callback); }
    void onAction(OnAction callback) { onAction_ = std::move(callback); }

    // Runs until maxFrames or SIGINT/SIGTERM; returns the number of frames drawn.
    long run();
    bool stoppedBySignal() const { return stoppedBySignal_; }

private:
    void apply(Action action, long frame);
    void drawFrame(long frame, double now);

    Display& display_;
    Stage& stage_;
    Show& show_;
    LoopOptions options_;
    std::vector<ActionSource*> sources_;
    FrameDone frameDone_;
    OnAction onAction_;
    std::size_t nextScripted_ = 0;
    double lastTime_ = 0.0;
    bool stoppedBySignal_ = false;
};

}  // namespace spheremap
