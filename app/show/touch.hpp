// Touch: what a panel's contacts mean. A source (platform/) reports every contact on the
// panel at each report as one TouchFrame; TouchGestures turns a sequence of them into
// turning and zooming the object and into gestures the settings map to actions. Pure: the
// loop passes time in, so every rule is tested on synthetic timelines, and a headless
// script's touches go through the same rules as a real panel's.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "show.hpp"

namespace spheremap {

// One finger on the panel.
struct TouchContact {
    int id = 0;        // the same for as long as the finger stays down
    glm::vec2 at{0};   // where, as fractions of the panel: 0..1, x right, y down
    bool palm = false; // the panel says it is a palm (MT_TOOL_PALM) or it is wider than a finger
};

// Every contact on the panel at one moment. A fixed array: the touch path does not
// allocate per event.
struct TouchFrame {
    static constexpr int kMaxContacts = 10;
    double time = 0.0;        // the loop's clock, seconds
    double kernelTime = 0.0;  // the event's CLOCK_MONOTONIC time, seconds (0: unknown), for latency
    int count = 0;
    std::array<TouchContact, kMaxContacts> contacts{};
    void add(const TouchContact& contact)
    {
        if (count < kMaxContacts) contacts[std::size_t(count++)] = contact;
    }
};

enum class Gesture { Tap, DoubleTap, LongPress, SwipeLeft, SwipeRight, SwipeUp, SwipeDown };
constexpr int kGestureCount = 7;
std::string_view gestureName(Gesture gesture);  // "tap", "double_tap", ..., the settings' keys
std::optional<Gesture> parseGesture(std::string_view name);

// What the settings map each gesture to (none: it does nothing).
struct GestureActions {
    std::array<std::optional<Action>, kGestureCount> actions{};
    std::optional<Action>& operator[](Gesture g) { return actions[std::size_t(g)]; }
    const std::optional<Action>& operator[](Gesture g) const { return actions[std::size_t(g)]; }
    bool operator==(const GestureActions&) const = default;
};

struct TouchRules {
    // Distances are in picture heights, so a rule means the same on every panel size.
    float slop = 0.02f;            // movement under this is jitter, not a drag
    double tapSeconds = 0.35;      // longest touch that is a tap
    double doubleTapGap = 0.30;    // longest wait from a tap's release to the second tap
    double longPressSeconds = 0.6; // held still this long: a long press
    float edge = 0.06f;            // a swipe starts this close to an edge ...
    float swipeTravel = 0.15f;     // ... and moves this far inwards
};

// What a frame or the passing of time did; the loop hands it to the show.
struct TouchOutput {
    glm::vec2 turn{0};                // the drag since the last frame, picture heights (x right, y down)
    float zoom = 1.0f;                // the pinch since the last frame: > 1 spreads (nearer)
    std::optional<glm::vec2> release; // a drag let go: its velocity, picture heights per second
    bool began = false;               // a first finger came down (a press, for attract mode and the schedule)
    std::vector<Action> actions;      // gestures, as the settings map them (capacity kept between turns)
    void clear()
    {
        turn = glm::vec2(0);
        zoom = 1.0f;
        release.reset();
        began = false;
        actions.clear();
    }
};

class TouchGestures {
public:
    TouchGestures(GestureActions actions, TouchRules rules = {});

    // The picture's width over its height, and how it is turned on the panel (the display's
    // rotation, degrees clockwise): a panel's fractions become picture heights.
    void setPicture(float aspect, int rotationDegrees);
    // A panel's report. Times must not go back.
    void frame(const TouchFrame& frame, TouchOutput& out);
    // Timers: a tap waiting to be no double tap, a press long enough to be a long press.
    void advance(double now, TouchOutput& out);
    std::optional<double> nextDeadline() const;
    bool touching() const { return !fingers_.empty(); }

    // A panel's fractions as picture heights (x right, y down): exposed for the tests.
    glm::vec2 toPicture(glm::vec2 panel) const;

private:
    struct Finger {
        int id;
        glm::vec2 at, start;
    };
    enum class Phase { Idle, Pressing, Dragging, Pinching, Swiping, Ignoring };
    void fire(Gesture gesture, TouchOutput& out) const;
    void lifted(double time, TouchOutput& out);
    std::optional<Gesture> edgeSwipe(glm::vec2 start) const;  // the swipe a stroke from here would be
    void record(double time, glm::vec2 at);
    glm::vec2 velocity(double liftTime) const;

    GestureActions actions_;
    TouchRules rules_;
    float aspect_ = 1.0f;
    int rotation_ = 0;
    Phase phase_ = Phase::Idle;
    std::vector<Finger> fingers_;  // reserved once: kMaxContacts
    glm::vec2 start_{0}, last_{0}; // the one finger's, for a swipe
    float pinchSpread_ = 0.0f;     // the two fingers' distance at the last frame
    double downTime_ = 0.0;
    bool longPressed_ = false;
    bool secondTap_ = false;             // this press came soon after a tap: a double tap if it is one
    std::optional<double> tapPending_;   // a tap's release time, while a double tap may follow
    std::optional<Gesture> swipe_;       // what this stroke is, if it goes inwards from an edge
    // The drag's recent motion, for the velocity it is let go with.
    struct Sample {
        double time;
        glm::vec2 at;
    };
    std::array<Sample, 8> samples_{};
    int sampleCount_ = 0, sampleNext_ = 0;
};

}  // namespace spheremap
