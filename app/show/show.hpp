// The show: what the kiosk is showing, changed only by actions and the passing of time.
// Pure: no clocks, no I/O; the loop passes time in.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace spheremap {

enum class Action {
    NextEnvironment,      // the seed's E key
    PreviousEnvironment,
    ToggleRoughness,      // the seed's D key
    PauseRotation,
    Screenshot,           // handled by the loop: it needs the pixels
    Reload,               // SIGHUP or `ctl reload`: the loop hands it to its onReload callback
};

std::string_view actionName(Action action);
std::optional<Action> parseAction(std::string_view name);  // "NextEnvironment", "next-environment"
std::string actionNames();  // "NextEnvironment, PreviousEnvironment, ..." for error messages

struct ShowState {
    int environment = 0;
    bool roughness = false;
    bool paused = false;
    double angleDegrees = 0.0;  // the object's turn
    bool operator==(const ShowState&) const = default;
};

class Show {
public:
    Show(int environmentCount, double degreesPerSecond, ShowState initial = {});

    void apply(Action action);
    void advance(double seconds);  // turns the object unless paused
    // After a reload: another list of environments and speed; `environment` is shown,
    // roughness, pause and the object's turn stay as they were (no jump on screen).
    void reconfigure(int environmentCount, double degreesPerSecond, int environment);
    void select(int environment);  // clamped to the environments there are
    // Nothing moves: the same picture until an action (the loop then draws nothing).
    bool still() const { return state_.paused || degreesPerSecond_ == 0.0; }
    const ShowState& state() const { return state_; }
    int environmentCount() const { return environmentCount_; }

private:
    int environmentCount_;
    double degreesPerSecond_;
    ShowState state_;
};

}  // namespace spheremap
