#include "script.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "image.hpp"

namespace spheremap {

namespace {

ScriptedAction parseEntry(const std::string& entry, double fps)
{
    const auto fail = [&](const std::string& why) {
        return InputError("script entry '" + entry + "': " + why);
    };
    const auto colon = entry.find(':');
    if (colon == std::string::npos) throw fail("expected FRAME:ACTION or SECONDSs:ACTION, e.g. 10:NextEnvironment");
    std::string when = entry.substr(0, colon);
    const bool seconds = !when.empty() && when.back() == 's';
    if (seconds) when.pop_back();
    double value = 0;
    const auto [end, error] = std::from_chars(when.data(), when.data() + when.size(), value);
    if (error != std::errc() || end != when.data() + when.size() || value < 0 || when.empty() ||
        !std::isfinite(value))
        throw fail("'" + entry.substr(0, colon) + "' is not a frame number or a time like 1.5s");
    if (!seconds && value != std::floor(value)) throw fail("a frame number must be whole (or add s for seconds)");
    const auto action = parseAction(entry.substr(colon + 1));
    if (!action) throw fail("unknown action (choose one of " + actionNames() + ")");
    const double frame = seconds ? std::round(value * fps) : value;
    if (!(frame >= 0.0 && frame < double(std::numeric_limits<long>::max())))  // else the cast is undefined
        throw fail("'" + entry.substr(0, colon) + "' is out of range for a frame number");
    return {long(frame), *action};
}

}  // namespace

std::vector<ScriptedAction> parseScript(const std::vector<std::string>& entries, double fps)
{
    std::vector<ScriptedAction> script;
    for (const auto& element : entries) {
        std::size_t start = 0;
        while (start <= element.size()) {
            const auto comma = std::min(element.find(',', start), element.size());
            std::string entry = element.substr(start, comma - start);
            std::erase_if(entry, [](char c) { return c == ' ' || c == '\t'; });
            if (!entry.empty()) script.push_back(parseEntry(entry, fps));
            start = comma + 1;
        }
    }
    std::stable_sort(script.begin(), script.end(),
                     [](const ScriptedAction& a, const ScriptedAction& b) { return a.frame < b.frame; });
    return script;
}

}  // namespace spheremap
