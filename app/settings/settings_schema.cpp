#include "settings_schema.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>

#include "errors.hpp"

namespace spheremap {

namespace {

using enum SettingKind;

// "a, b or c".
std::string orList(const std::vector<std::string_view>& words)
{
    std::string list;
    for (std::size_t i = 0; i < words.size(); ++i)
        list += std::string(i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + std::string(words[i]);
    return list;
}

// "0, 90, 180 or 270": every value of a stepped integer.
std::string steps(const SettingKey& key)
{
    std::vector<std::string> values;
    for (double v = key.min; v <= key.max; v += key.step) values.push_back(formatNumber(v));
    return orList({values.begin(), values.end()});
}

}  // namespace

std::string_view SettingKey::section() const
{
    const auto dot = key.find('.');
    return dot == std::string_view::npos ? std::string_view() : key.substr(0, dot);
}

std::string_view SettingKey::name() const
{
    const auto dot = key.find('.');
    return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

std::vector<std::string_view> SettingKey::wordList() const
{
    std::vector<std::string_view> list;
    for (std::size_t at = 0; at < words.size();) {
        const std::size_t end = std::min(words.find('|', at), words.size());
        list.push_back(words.substr(at, end - at));
        at = end + 1;
    }
    return list;
}

const SettingKey& settingKey(std::string_view key)
{
    for (const SettingKey& row : settingKeys())
        if (row.key == key) return row;
    throw std::logic_error("settings schema: no key " + std::string(key) + " (add it to app/settings/settings_keys.cpp)");
}

std::vector<std::string_view> settingSections()
{
    std::vector<std::string_view> sections;
    for (const SettingKey& row : settingKeys())
        if (!row.section().empty() && std::find(sections.begin(), sections.end(), row.section()) == sections.end())
            sections.push_back(row.section());
    return sections;
}

bool isTableList(std::string_view section) { return section == "environments" || section == "buttons"; }

std::string formatNumber(double value)
{
    // A whole number in full (1048576, not 1.04858e+06); others as a stream writes them.
    if (std::abs(value) < 1e15 && value == std::trunc(value)) return std::to_string(std::int64_t(value));
    std::ostringstream out;
    out << value;
    return out.str();
}

std::string rangeText(const SettingKey& key)
{
    if (key.kind == Integer && key.step != 1) return steps(key);
    if (key.kind == Number || key.kind == Integer || key.kind == Colour)
        return formatNumber(key.min) + " to " + formatNumber(key.max);
    return "";
}

std::string whatItTakes(const SettingKey& key)
{
    const auto words = key.wordList();
    switch (key.kind) {
    case Number: return "a number from " + rangeText(key) + (words.empty() ? "" : ", or " + orList(words));
    case Integer: return key.step != 1 ? rangeText(key) : "an integer from " + rangeText(key);
    case Boolean: return "true or false";
    case Text: return words.empty() ? "a string" : orList(words);
    case Path: {
        auto choices = words;
        choices.push_back("a path");
        return orList(choices);
    }
    case Colour: return "[red, green, blue], each from " + rangeText(key);
    case TextList: return "an array of strings";
    case Size: return "WIDTHxHEIGHT";
    case Hours: return "HH:MM-HH:MM (on, then off), on or off";
    case ActionName: return "an action";
    case InputName: return "KEY_..., BTN_..., gpio:LINE or tty:KEY";
    }
    return "";
}

std::optional<std::string> outOfRange(const SettingKey& key, double value)
{
    // Written so that NaN is out of range too.
    if (!(value >= key.min && value <= key.max) || (key.kind == Integer && std::fmod(value, key.step) != 0.0)) {
        if (key.kind == Integer) return "expected " + whatItTakes(key);
        return "expected a number from " + rangeText(key);
    }
    return std::nullopt;
}

namespace {

// The row of a key a flag sets; a flag the schema does not know of is a bug here.
const SettingKey& flagged(std::string_view key)
{
    const SettingKey& row = settingKey(key);
    if (row.flag.empty()) throw std::logic_error("settings schema: " + std::string(key) + " has no flag");
    return row;
}

}  // namespace

double flagNumber(std::string_view key, double value)
{
    const SettingKey& row = flagged(key);
    if (const auto mistake = outOfRange(row, value))
        throw InputError(std::string(row.flag) + " " + formatNumber(value) + ": " + *mistake);
    return value;
}

int flagInteger(std::string_view key, int value)
{
    const SettingKey& row = flagged(key);
    if (const auto mistake = outOfRange(row, value))
        throw InputError(std::string(row.flag) + " " + std::to_string(value) + ": " + *mistake);
    return value;
}

const std::string& flagWord(std::string_view key, const std::string& value)
{
    const SettingKey& row = flagged(key);
    const auto words = row.wordList();
    if (std::find(words.begin(), words.end(), value) == words.end())
        throw InputError(std::string(row.flag) + " '" + value + "': expected " + orList(words));
    return value;
}

std::string flagHelp(std::string_view key)
{
    const SettingKey& row = flagged(key);
    std::string help(row.doc);
    if (!help.empty()) help[0] = char(std::toupper(static_cast<unsigned char>(help[0])));
    // What it takes, unless that is any string; its built-in value, unless that is empty.
    std::vector<std::string> notes;
    if (!((row.kind == Text || row.kind == Path) && row.words.empty())) notes.push_back(whatItTakes(row));
    if (const std::string builtIn = builtInValue(row); !builtIn.empty() && builtIn != "\"\"") notes.push_back("default " + builtIn);
    for (std::size_t i = 0; i < notes.size(); ++i) help += (i == 0 ? " (" : "; ") + notes[i] + (i + 1 == notes.size() ? ")" : "");
    return help;
}

}  // namespace spheremap
