// The settings schema: one row per key of the settings file, with what it takes (type,
// range or words), its built-in value, one line saying what it is and the command-line
// flag that sets it, if any. The TOML reader checks every key against its row and lists
// the known keys from it; the flags are named, described and range-checked from it; the
// tests hold packaging/spheremap.toml, spheremap.toml(5) and docs/settings.md to it.
// The rows are in settings_keys.cpp.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <glm/glm.hpp>

namespace spheremap {

struct Settings;

enum class SettingKind {
    Number,     // an integer or a float, min to max; with words, one of those instead ("auto")
    Integer,    // an integer, min to max, a multiple of step
    Boolean,
    Text,       // a string; with words, only one of them
    Path,       // a string, relative to the settings file; with words, a word is not a path
    Colour,     // [red, green, blue], each min to max
    TextList,   // an array of strings
    Size,       // "WIDTHxHEIGHT"
    Hours,      // a day's hours: "HH:MM-HH:MM" (on, then off), "on" or "off"
    ActionName, // a button action's name
    InputName,  // KEY_..., BTN_..., gpio:LINE or tty:KEY
};

// Where the reader puts a key's value in Settings, for the keys it sets directly; empty
// for those settings.cpp reads with code of its own (a word that becomes a bool, a value
// of two kinds, the entries of [[environments]] and [[buttons]]).
using SettingField =
    std::variant<std::monostate, double& (*)(Settings&), float& (*)(Settings&), int& (*)(Settings&),
                 bool& (*)(Settings&), std::string& (*)(Settings&), std::filesystem::path& (*)(Settings&),
                 glm::vec3& (*)(Settings&), std::vector<std::string>& (*)(Settings&)>;

struct SettingKey {
    std::string_view key{};  // "kms.render_scale"; a [[buttons]] entry's key is "buttons.hold_time"
    SettingKind kind = SettingKind::Text;
    double min = 0.0, max = 0.0;  // Number, Integer, Colour
    int step = 1;                 // Integer: the value is a multiple of it (rotation: 90)
    std::string_view words{};     // "auto|kms|surfaceless|osmesa"
    // The built-in value as TOML, for a key without a field (with one, it is read from
    // Settings{}); "" when there is none to give (a file that must be named, a name made
    // from the file, a debounce that depends on the input).
    std::string_view builtIn{};
    std::string_view doc{};   // one line, lower case, no full stop
    std::string_view flag{};  // "--tilt"; "" when no flag sets it
    SettingField field{};

    std::string_view section() const;  // "kms"; "" for a top-level key
    std::string_view name() const;     // "render_scale"
    std::vector<std::string_view> wordList() const;
};

// Every key, in the order the reader lists them: the top-level keys, then each table's.
std::span<const SettingKey> settingKeys();
// The row of "scene.tilt"; a key the schema lacks is a bug here: std::logic_error.
const SettingKey& settingKey(std::string_view key);
// "scene", "kms", ..., "environments", "buttons": the tables, in the order of their keys.
std::vector<std::string_view> settingSections();
// Whether a section is a list of tables ([[environments]], [[buttons]]).
bool isTableList(std::string_view section);

// The built-in value as TOML text ("60.0", "\"auto\"", "[0.055, 0.06, 0.075]"); "" for none.
std::string builtInValue(const SettingKey& key);
// "a number from 5 to 120", "0, 90, 180 or 270", "auto, kms, surfaceless or osmesa".
std::string whatItTakes(const SettingKey& key);
// The range as the man page states it: "5 to 120", "0, 90, 180 or 270"; "" when not a number.
std::string rangeText(const SettingKey& key);
// "expected a number from 1 to 1000" when `value` is outside the key's range (NaN is).
std::optional<std::string> outOfRange(const SettingKey& key, double value);
// 0.25 -> "0.25", 1000 -> "1000": numbers in messages, as the settings file would write them.
std::string formatNumber(double value);

// A flag's value, checked as the settings file's key is: InputError otherwise, naming the
// flag ("--fps 0: expected a number from 1 to 1000", "--camera 'x': expected perspective
// or orthographic").
double flagNumber(std::string_view key, double value);
int flagInteger(std::string_view key, int value);
const std::string& flagWord(std::string_view key, const std::string& value);
// The help line of the flag that sets `key`: its doc, what it takes and its built-in value.
std::string flagHelp(std::string_view key);

// docs/settings.md's table of every key, in Markdown.
std::string settingsReference();
// `markdown` with the text between its settings-reference marker lines replaced by
// settingsReference(); InputError when the markers are not there.
std::string withSettingsReference(const std::string& markdown);

}  // namespace spheremap
