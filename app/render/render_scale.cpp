#include "render_scale.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "errors.hpp"

namespace spheremap {

glm::ivec2 parseRenderSize(const std::string& text)
{
    const auto x = text.find('x');
    int w = 0, h = 0;
    const char* end = text.data() + text.size();
    const bool ok = x != std::string::npos && std::from_chars(text.data(), text.data() + x, w).ptr == text.data() + x &&
                    std::from_chars(text.data() + x + 1, end, h).ptr == end && w > 0 && h > 0 &&
                    w <= kMaxOffscreenSide && h <= kMaxOffscreenSide;
    return ok ? glm::ivec2(w, h) : glm::ivec2(0, 0);
}

RenderScale parseRenderScale(const std::string& text)
{
    RenderScale scale;
    if (text == "auto") {
        scale.automatic = true;
        return scale;
    }
    if (text.find('x') != std::string::npos) {
        scale.size = parseRenderSize(text);
        if (scale.size.x > 0) return scale;
    } else {
        double factor = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), factor);
        if (error == std::errc() && end == text.data() + text.size() && factor >= kMinRenderScale && factor <= 1.0) {
            scale.factor = factor;
            return scale;
        }
    }
    std::ostringstream expected;
    expected << "expected a number from " << kMinRenderScale << " to 1, auto, or WIDTHxHEIGHT";
    throw InputError("--render-scale '" + text + "': " + expected.str());
}

glm::ivec2 renderSizeFor(glm::ivec2 full, const RenderScale& scale, double factor)
{
    if (scale.size.x > 0) return glm::min(scale.size, full);
    return glm::max(glm::ivec2(glm::round(glm::dvec2(full) * factor)), glm::ivec2(1));
}

bool AutoScale::frame(double intervalSeconds, double refreshPeriodSeconds)
{
    if (!(refreshPeriodSeconds > 0)) return false;
    missesInWindow_ += intervalSeconds > 1.5 * refreshPeriodSeconds;
    if (++framesInWindow_ < kWindow) return false;
    const int misses = missesInWindow_;
    framesInWindow_ = missesInWindow_ = 0;
    for (int& windows : holdOff_) windows = std::max(0, windows - 1);
    if (misses > kMissesToStepDown && rung_ + 1 < kRungs) {
        // The rung left gets a hold-off, longer each time it is left again.
        nextHoldOff_[rung_] = std::min(960, nextHoldOff_[rung_] ? nextHoldOff_[rung_] * 2 : 30);
        holdOff_[rung_] = nextHoldOff_[rung_];
        ++rung_;
        cleanWindows_ = 0;
        return true;
    }
    cleanWindows_ = misses == 0 ? cleanWindows_ + 1 : 0;
    if (cleanWindows_ >= kCleanWindowsToStepUp && rung_ > 0 && holdOff_[rung_ - 1] == 0) {
        --rung_;
        cleanWindows_ = 0;
        return true;
    }
    return false;
}

}  // namespace spheremap
