#include "script.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

#include "errors.hpp"

namespace spheremap {

namespace {

const char* const kTouchUsage =
    "tap X Y, double-tap X Y, long-press X Y, drag X1 Y1 X2 Y2 SECONDS, flick X1 Y1 X2 Y2 SECONDS, "
    "pinch X Y FROM TO SECONDS or swipe left|right|up|down";

std::string trimmed(const std::string& text)
{
    const auto first = text.find_first_not_of(" \t");
    if (first == std::string::npos) return "";
    return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

std::string withoutSpaces(std::string text)
{
    std::erase_if(text, [](char c) { return c == ' ' || c == '\t'; });
    return text;
}

std::optional<double> number(std::string text)
{
    double value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
    return value;
}

// One gesture as the frames a panel would report, from `start` on.
class TouchWriter {
public:
    TouchWriter(long start, double fps, std::vector<ScriptedTouch>& out) : frame_(start), fps_(fps), out_(out) {}
    long frames(double seconds) const { return std::max(1L, std::lround(seconds * fps_)); }
    // The fingers at `at` now, then one frame later.
    void report(std::initializer_list<glm::vec2> fingers)
    {
        ScriptedTouch touch{frame_, {}};
        touch.report.time = double(frame_) / fps_;
        int id = 0;
        for (const glm::vec2 at : fingers) touch.report.add({id++, glm::clamp(at, glm::vec2(0.0f), glm::vec2(1.0f)), false});
        out_.push_back(touch);
        ++frame_;
    }
    void hold(std::initializer_list<glm::vec2> fingers, double seconds)
    {
        for (long i = frames(seconds); i > 0; --i) report(fingers);
    }
    void lift() { report({}); }
    void stroke(glm::vec2 from, glm::vec2 to, double seconds)
    {
        const long n = frames(seconds);
        for (long i = 0; i <= n; ++i) report({glm::mix(from, to, float(i) / float(n))});
    }
    void pinch(glm::vec2 centre, float from, float to, double seconds)
    {
        const long n = frames(seconds);
        for (long i = 0; i <= n; ++i) {
            const float half = 0.5f * glm::mix(from, to, float(i) / float(n));
            report({centre - glm::vec2(half, 0.0f), centre + glm::vec2(half, 0.0f)});
        }
    }

private:
    long frame_;
    double fps_;
    std::vector<ScriptedTouch>& out_;
};

// "drag 0.3 0.5 0.7 0.5 0.4": false if `what` is no touch at all.
bool parseTouch(const std::string& what, long frame, double fps, std::vector<ScriptedTouch>& out,
                const std::function<InputError(const std::string&)>& fail)
{
    std::istringstream words(what);
    std::string kind;
    words >> kind;
    std::vector<double> values;
    std::string side;
    for (std::string word; words >> word;) {
        if (kind == "swipe" && side.empty()) {
            side = word;
            continue;
        }
        if (word.size() > 1 && word.back() == 's') word.pop_back();  // "0.4s" reads as 0.4
        const auto value = number(word);
        if (!value) throw fail("'" + word + "' is not a number");
        values.push_back(*value);
    }
    const std::vector<std::pair<std::string, std::size_t>> shapes{{"tap", 2},   {"double-tap", 2}, {"long-press", 2}, {"drag", 5},
                                                                  {"flick", 5}, {"pinch", 5},      {"swipe", 0}};
    const auto shape = std::find_if(shapes.begin(), shapes.end(), [&](const auto& s) { return s.first == kind; });
    if (shape == shapes.end()) return false;
    if (values.size() != shape->second || (kind == "swipe" && side.empty()))
        throw fail("expected " + std::string(kTouchUsage));
    for (std::size_t i = 0; i < values.size(); ++i) {
        const bool seconds = i == 4;
        if (seconds ? !(values[i] > 0.0 && values[i] <= 60.0) : !(values[i] >= 0.0 && values[i] <= 1.0))
            throw fail(seconds ? "a gesture lasts more than 0 and at most 60 seconds"
                               : "positions and spreads are fractions of the screen, from 0 to 1");
    }
    const auto at = [&](std::size_t i) { return glm::vec2(float(values[i]), float(values[i + 1])); };
    TouchWriter write(frame, fps, out);
    if (kind == "tap" || kind == "double-tap") {
        for (int taps = kind == "tap" ? 1 : 2; taps > 0; --taps) {
            write.hold({at(0)}, 0.1);
            write.lift();
            if (taps == 2) write.hold({}, 0.1);
        }
    } else if (kind == "long-press") {
        write.hold({at(0)}, 1.0);
        write.lift();
    } else if (kind == "drag" || kind == "flick") {
        write.stroke(at(0), at(2), values[4]);
        if (kind == "drag") write.hold({at(2)}, 0.2);  // comes to rest before it lifts
        write.lift();
    } else if (kind == "pinch") {
        write.pinch(at(0), float(values[2]), float(values[3]), values[4]);
        write.lift();
    } else {
        const std::vector<std::pair<std::string, std::pair<glm::vec2, glm::vec2>>> sides{
            {"left", {{0.99f, 0.5f}, {0.5f, 0.5f}}},
            {"right", {{0.01f, 0.5f}, {0.5f, 0.5f}}},
            {"up", {{0.5f, 0.99f}, {0.5f, 0.5f}}},
            {"down", {{0.5f, 0.01f}, {0.5f, 0.5f}}}};
        const auto from = std::find_if(sides.begin(), sides.end(), [&](const auto& s) { return s.first == side; });
        if (from == sides.end()) throw fail("swipe left, right, up or down, not '" + side + "'");
        write.stroke(from->second.first, from->second.second, 0.2);
        write.lift();
    }
    return true;
}

void parseEntry(const std::string& entry, double fps, Script& script)
{
    const auto fail = [&](const std::string& why) { return InputError("script entry '" + entry + "': " + why); };
    const auto colon = entry.find(':');
    if (colon == std::string::npos) throw fail("expected FRAME:ACTION or SECONDSs:ACTION, e.g. 10:NextEnvironment");
    std::string when = withoutSpaces(entry.substr(0, colon));
    const bool seconds = !when.empty() && when.back() == 's';
    if (seconds) when.pop_back();
    const auto value = number(when);
    if (!value || *value < 0) throw fail("'" + entry.substr(0, colon) + "' is not a frame number or a time like 1.5s");
    if (!seconds && *value != std::floor(*value)) throw fail("a frame number must be whole (or add s for seconds)");
    const double frame = seconds ? std::round(*value * fps) : *value;
    if (!(frame >= 0.0 && frame < double(std::numeric_limits<long>::max() / 2)))  // else the cast is undefined
        throw fail("'" + entry.substr(0, colon) + "' is out of range for a frame number");
    const std::string what = trimmed(entry.substr(colon + 1));
    if (const auto action = parseAction(withoutSpaces(what))) {  // "Pause Rotation" reads as PauseRotation
        script.actions.push_back({long(frame), *action});
        return;
    }
    const std::size_t before = script.touches.size();
    if (!parseTouch(what, long(frame), fps, script.touches, fail))
        throw fail("unknown action or touch (choose one of " + actionNames() + "; or " + kTouchUsage + ")");
    if (before > 0 && script.touches[before].frame <= script.touches[before - 1].frame)
        throw fail("it starts at frame " + std::to_string(script.touches[before].frame) + ", before the touch ahead of it ends (frame " +
                   std::to_string(script.touches[before - 1].frame) + "): one gesture at a time, in order");
}

}  // namespace

Script parseScript(const std::vector<std::string>& entries, double fps)
{
    Script script;
    for (const auto& element : entries) {
        std::size_t start = 0;
        while (start <= element.size()) {
            const auto comma = std::min(element.find(',', start), element.size());
            const std::string entry = trimmed(element.substr(start, comma - start));
            if (!entry.empty()) parseEntry(entry, fps, script);
            start = comma + 1;
        }
    }
    std::stable_sort(script.actions.begin(), script.actions.end(),
                     [](const ScriptedAction& a, const ScriptedAction& b) { return a.frame < b.frame; });
    return script;
}

}  // namespace spheremap
