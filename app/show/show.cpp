#include "show.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

namespace spheremap {

namespace {

constexpr std::array kActions{
    std::pair{Action::NextEnvironment, std::string_view("NextEnvironment")},
    std::pair{Action::PreviousEnvironment, std::string_view("PreviousEnvironment")},
    std::pair{Action::ToggleRoughness, std::string_view("ToggleRoughness")},
    std::pair{Action::PauseRotation, std::string_view("PauseRotation")},
    std::pair{Action::Screenshot, std::string_view("Screenshot")},
    std::pair{Action::Reload, std::string_view("Reload")},
};

// "next-environment", "next_environment" and "NextEnvironment" all read the same.
std::string fold(std::string_view name)
{
    std::string out;
    for (const char c : name)
        if (c != '-' && c != '_') out += char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

}  // namespace

std::string_view actionName(Action action)
{
    for (const auto& [a, name] : kActions)
        if (a == action) return name;
    return "?";
}

std::optional<Action> parseAction(std::string_view name)
{
    for (const auto& [a, known] : kActions)
        if (fold(known) == fold(name)) return a;
    return std::nullopt;
}

std::string actionNames()
{
    std::string out;
    for (const auto& [a, name] : kActions) out += (out.empty() ? "" : ", ") + std::string(name);
    return out;
}

Show::Show(int environmentCount, double degreesPerSecond, ShowState initial)
    : environmentCount_(std::max(1, environmentCount)), degreesPerSecond_(degreesPerSecond), state_(initial)
{
    state_.environment = std::clamp(state_.environment, 0, environmentCount_ - 1);
}

void Show::apply(Action action)
{
    switch (action) {
    case Action::NextEnvironment:
        state_.environment = (state_.environment + 1) % environmentCount_;
        break;
    case Action::PreviousEnvironment:
        state_.environment = (state_.environment + environmentCount_ - 1) % environmentCount_;
        break;
    case Action::ToggleRoughness: state_.roughness = !state_.roughness; break;
    case Action::PauseRotation: state_.paused = !state_.paused; break;
    case Action::Screenshot:
    case Action::Reload: break;
    }
}

void Show::reconfigure(int environmentCount, double degreesPerSecond, int environment)
{
    environmentCount_ = std::max(1, environmentCount);
    degreesPerSecond_ = degreesPerSecond;
    state_.environment = std::clamp(environment, 0, environmentCount_ - 1);
}

void Show::select(int environment) { state_.environment = std::clamp(environment, 0, environmentCount_ - 1); }

void Show::advance(double seconds)
{
    if (state_.paused || seconds <= 0.0) return;
    // Kept in [0, 360) so a kiosk running for months keeps full float precision.
    state_.angleDegrees = std::fmod(state_.angleDegrees + degreesPerSecond_ * seconds, 360.0);
    if (state_.angleDegrees < 0.0) state_.angleDegrees += 360.0;
    if (state_.angleDegrees >= 360.0) state_.angleDegrees = 0.0;  // -1e-15 + 360 rounds to 360
}

}  // namespace spheremap
