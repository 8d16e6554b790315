#include "touch.hpp"

#include <algorithm>
#include <cmath>

namespace spheremap {

namespace {

constexpr std::array<std::string_view, kGestureCount> kGestureNames{"tap",        "double_tap",  "long_press", "swipe_left",
                                                                    "swipe_right", "swipe_up", "swipe_down"};

// A drag's velocity is its motion over this last stretch of time; a finger at rest this
// long before it lifts lets go of a still object.
constexpr double kVelocityWindow = 0.1;

bool inwards(Gesture swipe, glm::vec2 travel)
{
    const bool across = std::abs(travel.x) > std::abs(travel.y);
    switch (swipe) {
    case Gesture::SwipeLeft: return across && travel.x < 0.0f;
    case Gesture::SwipeRight: return across && travel.x > 0.0f;
    case Gesture::SwipeUp: return !across && travel.y < 0.0f;
    case Gesture::SwipeDown: return !across && travel.y > 0.0f;
    default: return false;
    }
}

float travelAlong(Gesture swipe, glm::vec2 travel)
{
    return swipe == Gesture::SwipeLeft || swipe == Gesture::SwipeRight ? std::abs(travel.x) : std::abs(travel.y);
}

}  // namespace

std::string_view gestureName(Gesture gesture) { return kGestureNames[std::size_t(gesture)]; }

std::optional<Gesture> parseGesture(std::string_view name)
{
    for (std::size_t i = 0; i < kGestureNames.size(); ++i)
        if (kGestureNames[i] == name) return Gesture(i);
    return std::nullopt;
}

TouchGestures::TouchGestures(GestureActions actions, TouchRules rules) : actions_(actions), rules_(rules)
{
    fingers_.reserve(TouchFrame::kMaxContacts);
}

void TouchGestures::setPicture(float aspect, int rotationDegrees)
{
    aspect_ = aspect > 0.0f ? aspect : 1.0f;
    rotation_ = ((rotationDegrees / 90) % 4 + 4) % 4 * 90;
}

glm::vec2 TouchGestures::toPicture(glm::vec2 panel) const
{
    // The picture is turned clockwise on the panel: where a panel point falls in it.
    glm::vec2 picture = panel;
    switch (rotation_) {
    case 90: picture = {panel.y, 1.0f - panel.x}; break;
    case 180: picture = {1.0f - panel.x, 1.0f - panel.y}; break;
    case 270: picture = {1.0f - panel.y, panel.x}; break;
    default: break;
    }
    return {picture.x * aspect_, picture.y};
}

void TouchGestures::fire(Gesture gesture, TouchOutput& out) const
{
    if (const auto& action = actions_[gesture]) out.actions.push_back(*action);
}

std::optional<Gesture> TouchGestures::edgeSwipe(glm::vec2 start) const
{
    // Only a swipe the settings map takes a stroke from the edge: else it turns the object.
    auto mapped = [&](Gesture g) { return actions_[g] ? std::optional<Gesture>(g) : std::nullopt; };
    if (start.x > aspect_ - rules_.edge) return mapped(Gesture::SwipeLeft);
    if (start.x < rules_.edge) return mapped(Gesture::SwipeRight);
    if (start.y > 1.0f - rules_.edge) return mapped(Gesture::SwipeUp);
    if (start.y < rules_.edge) return mapped(Gesture::SwipeDown);
    return std::nullopt;
}

void TouchGestures::record(double time, glm::vec2 at)
{
    samples_[std::size_t(sampleNext_)] = {time, at};
    sampleNext_ = (sampleNext_ + 1) % int(samples_.size());
    sampleCount_ = std::min(sampleCount_ + 1, int(samples_.size()));
}

glm::vec2 TouchGestures::velocity(double liftTime) const
{
    if (sampleCount_ < 2) return glm::vec2(0);
    const auto at = [&](int back) { return samples_[std::size_t((sampleNext_ - 1 - back + 2 * int(samples_.size())) % int(samples_.size()))]; };
    const Sample& last = at(0);
    if (liftTime - last.time > kVelocityWindow * 0.5) return glm::vec2(0);  // it rested before it lifted
    Sample first = at(1);
    for (int back = 1; back < sampleCount_ && last.time - at(back).time <= kVelocityWindow; ++back) first = at(back);
    const double seconds = last.time - first.time;
    return seconds > 1e-3 ? (last.at - first.at) / float(seconds) : glm::vec2(0);
}

void TouchGestures::frame(const TouchFrame& frame, TouchOutput& out)
{
    advance(frame.time, out);
    // Fingers, without palms; more than two is a hand laid on the panel: nothing it does
    // counts until every contact has lifted.
    std::array<TouchContact, TouchFrame::kMaxContacts> now{};
    int count = 0;
    for (int i = 0; i < frame.count; ++i)
        if (!frame.contacts[std::size_t(i)].palm) now[std::size_t(count++)] = frame.contacts[std::size_t(i)];
    if (phase_ == Phase::Ignoring) {
        if (frame.count == 0) phase_ = Phase::Idle, fingers_.clear();
        return;
    }
    if (count > 2) {
        if (phase_ == Phase::Dragging) out.release = glm::vec2(0);  // stops where it is
        phase_ = Phase::Ignoring;
        fingers_.clear();
        tapPending_.reset();
        return;
    }
    const std::size_t before = fingers_.size();
    // Fingers that lifted go; the ones that stay move.
    std::erase_if(fingers_, [&](const Finger& f) {
        return std::none_of(now.begin(), now.begin() + count, [&](const TouchContact& c) { return c.id == f.id; });
    });
    glm::vec2 moved{0};
    for (int i = 0; i < count; ++i) {
        const TouchContact& c = now[std::size_t(i)];
        const glm::vec2 at = toPicture(c.at);
        auto finger = std::find_if(fingers_.begin(), fingers_.end(), [&](const Finger& f) { return f.id == c.id; });
        if (finger == fingers_.end()) {
            fingers_.push_back({c.id, at, at});
        } else {
            if (fingers_.size() == 1) moved = at - finger->at;
            finger->at = at;
        }
    }
    if (fingers_.empty()) {
        if (before > 0) lifted(frame.time, out);
        return;
    }
    if (fingers_.size() == 2) {
        const float spread = glm::distance(fingers_[0].at, fingers_[1].at);
        if (phase_ == Phase::Pinching && pinchSpread_ > 0.0f && spread > 0.0f) out.zoom *= spread / pinchSpread_;
        // Two fingers are no tap, nor the second of a double tap: a tap before them was one.
        if (phase_ == Phase::Pressing && secondTap_) fire(Gesture::Tap, out), tapPending_.reset(), secondTap_ = false;
        phase_ = Phase::Pinching;
        pinchSpread_ = spread;
        return;
    }
    // One finger.
    const Finger& finger = fingers_[0];
    last_ = finger.at;
    if (before == 0) {
        start_ = finger.at;
        out.began = true;
        phase_ = Phase::Pressing;
        downTime_ = frame.time;
        longPressed_ = false;
        secondTap_ = tapPending_ && frame.time - *tapPending_ <= rules_.doubleTapGap;
        swipe_ = edgeSwipe(finger.start);
        sampleCount_ = 0;
        return;
    }
    if (phase_ == Phase::Pinching) {  // one of two lifted: the other drags on from where it is
        phase_ = Phase::Dragging;
        sampleCount_ = 0;
        record(frame.time, finger.at);
        return;
    }
    if (phase_ == Phase::Pressing && glm::distance(finger.at, finger.start) > rules_.slop) {
        if (secondTap_) fire(Gesture::Tap, out), tapPending_.reset(), secondTap_ = false;  // the first was a tap
        if (swipe_ && inwards(*swipe_, finger.at - finger.start)) {
            phase_ = Phase::Swiping;
        } else {
            phase_ = Phase::Dragging;
            moved = finger.at - finger.start;  // the whole of it: a drag turns by its length
            record(downTime_, finger.start);
        }
    }
    if (phase_ == Phase::Dragging) {
        out.turn += moved;
        record(frame.time, finger.at);
    }
}

void TouchGestures::lifted(double time, TouchOutput& out)
{
    const Phase phase = phase_;
    phase_ = Phase::Idle;
    if (phase == Phase::Pressing && !longPressed_ && time - downTime_ <= rules_.tapSeconds) {
        if (secondTap_) {
            tapPending_.reset();
            fire(Gesture::DoubleTap, out);
        } else if (actions_[Gesture::DoubleTap]) {
            tapPending_ = time;  // a tap, unless a second one follows
        } else {
            fire(Gesture::Tap, out);
        }
    } else if (phase == Phase::Dragging) {
        out.release = velocity(time);
    } else if (phase == Phase::Swiping && swipe_) {
        const glm::vec2 travel = last_ - start_;
        if (inwards(*swipe_, travel) && travelAlong(*swipe_, travel) >= rules_.swipeTravel) fire(*swipe_, out);
    }
    secondTap_ = false;
}

void TouchGestures::advance(double now, TouchOutput& out)
{
    if (tapPending_ && now - *tapPending_ > rules_.doubleTapGap && !(phase_ == Phase::Pressing && secondTap_)) {
        tapPending_.reset();
        fire(Gesture::Tap, out);
    }
    if (phase_ == Phase::Pressing && !longPressed_ && now - downTime_ >= rules_.longPressSeconds) {
        longPressed_ = true;  // also when nothing is mapped: its release is no tap
        if (secondTap_) fire(Gesture::Tap, out), tapPending_.reset(), secondTap_ = false;
        fire(Gesture::LongPress, out);
    }
}

std::optional<double> TouchGestures::nextDeadline() const
{
    std::optional<double> next;
    if (tapPending_) next = *tapPending_ + rules_.doubleTapGap + 1e-6;
    if (phase_ == Phase::Pressing && !longPressed_) {
        const double press = downTime_ + rules_.longPressSeconds;
        next = next ? std::min(*next, press) : press;
    }
    return next;
}

}  // namespace spheremap
