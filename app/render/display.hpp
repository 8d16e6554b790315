// What the app needs of a display: a current GLES2 context, its size, a way to show a
// frame, and what it watches in the main loop. Backends live in platform/.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "errors.hpp"
#include "gl_api.hpp"
#include "reactor.hpp"

namespace spheremap {

class Display {
public:
    virtual ~Display() = default;

    virtual std::string name() const = 0;         // "surfaceless", "osmesa", "kms"
    virtual glm::ivec2 size() const = 0;          // drawable size in pixels
    virtual GetProcAddress procAddress() const = 0;
    // Offscreen displays have no visible framebuffer: the app renders into its own
    // framebuffer object and reads the pixels back.
    virtual bool offscreen() const = 0;

    // Shows the frame just drawn (a page flip on KMS; nothing to do offscreen).
    virtual void present() {}
    // False while a shown frame is still pending (a flip not yet done), or while there
    // is nothing to show on (the cable is out).
    virtual bool readyForFrame() const { return true; }
    // Registers what the display watches (its descriptors: flips, hotplug) and its own
    // timer (re-probing for a cable, feeding the watchdog while waiting for one) with the
    // loop's reactor, for as long as the reactor runs. Offscreen displays watch nothing.
    virtual void attach(Reactor& /*reactor*/) {}
    // Called with the CLOCK_MONOTONIC time (seconds) each presented frame reached the
    // screen: a completed page flip's kernel timestamp. Offscreen displays never call it
    // (the loop counts their frames shown once presented).
    virtual void onShown(std::function<void(double seconds)> /*shown*/) {}
    // Frame-pacing figures, one line; empty where there are none.
    virtual std::string stats() const { return {}; }
    // True when size() is already the render scale's size and the display hardware (a
    // scaling plane) shows it at the screen's size: the app then draws at size() with no
    // upscale pass of its own.
    virtual bool renderScaleApplied() const { return false; }
    // The screen's refresh rate, for the auto render scale; 0 where there is none.
    virtual double refreshHz() const { return 0.0; }

    // Display power (DPMS). Off blanks the panel; the loop draws nothing while it is off.
    // On: the next frame drawn is shown with a full modeset.
    virtual void setPowered(bool /*on*/) {}
    virtual bool powered() const { return true; }
    // The screen lost its picture (a new mode, powered on again) and wants a frame drawn
    // even though nothing in the show changed.
    virtual bool needsFrame() const { return false; }
    // For `ctl status`: what the picture is shown on; empty fields where there is none.
    struct Status {
        std::string connector;  // "HDMI-A-1"
        std::string mode;       // "1920x1080@60"
        bool connected = true;  // false: waiting for something to be plugged in
        long lateFrames = 0;
    };
    virtual Status status() const { return {}; }
};

struct Settings;
// Opens the display the settings name ("auto": the kiosk display if there is one, else
// headless, saying so through the Warn); main() gives the app platform/'s.
using OpenDisplay = std::function<std::unique_ptr<Display>(const Settings& settings, const Warn& note)>;
// For `check`: the settings' [kms] card, connector and mode against the cards this machine
// has, without taking a display. `problem`: asked for and not there (the show would stop,
// or fall back); `note`: it will work, but wait or differ (nothing plugged in yet, a mode
// not offered). main() gives the app platform/'s.
using CheckDisplay = std::function<void(const Settings& settings, const Warn& problem, const Warn& note)>;

}  // namespace spheremap
