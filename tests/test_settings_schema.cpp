// The settings schema (settings_schema.hpp; its rows in app/settings/settings_keys.cpp)
// against what reads it: its built-in values are the Settings defaults, the reader refuses
// each number just outside its row's range and takes its ends, the flags are checked by
// the same rows and are all on the command line. test_settings_docs.cpp holds the
// packaged file, spheremap.toml(5) and docs/settings.md to it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iterator>
#include <set>
#include <sstream>
#include <string>

#include <toml++/toml.h>
#include <unistd.h>

#include "errors.hpp"
#include "session.hpp"
#include "settings.hpp"
#include "settings_schema.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;

const fs::path kOrigin = "/cfg/kiosk.toml";

std::string readText(const fs::path& path)
{
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), {}};
}

// Every field of the settings, so that two can be compared whole.
std::string dump(const Settings& s)
{
    std::ostringstream o;
    o << std::setprecision(17) << s.display << ' ' << s.width << ' ' << s.height << ' ' << s.mesh << ' ' << s.rotationSpeed
      << ' ' << s.camera.orthographic << ' ' << s.camera.fovDegrees << ' ' << s.camera.tiltDegrees << ' ' << s.background.r
      << ' ' << s.background.g << ' ' << s.background.b << ' ' << s.assets << ' ' << s.environments.size() << ' ' << s.mask
      << ' ' << s.startEnvironment << ' ' << s.startRoughness << ' ' << s.rotation << ' ' << s.kms.card << ' '
      << s.kms.connector << ' ' << s.kms.mode << ' ' << s.kms.statsInterval << ' ' << s.kms.samples << ' '
      << s.kms.renderScale.factor << ' ' << s.kms.renderScale.size.x << 'x' << s.kms.renderScale.size.y << ' '
      << s.kms.renderScale.automatic << ' ' << s.input.buttons.size() << ' ' << s.input.evdevGrab << ' ' << s.input.gpioChip
      << ' ' << s.input.gpioActiveLow << ' ' << s.input.gpioBias << ' ' << s.input.attractAfter << ' '
      << s.input.attractInterval << ' ' << s.input.screenshots << ' ' << s.fps << ' ' << s.schedule.enabled << ' '
      << s.schedule.wakeMinutes << ' ' << s.controlSocket << ' ' << s.cacheLimitMb;
    for (const std::string& device : s.input.evdevDevices) o << " device " << device;
    for (const DayWindow& day : s.schedule.days) o << " day " << day.on << '-' << day.off;
    return o.str();
}

std::string dump(const EnvironmentSource& e)
{
    std::ostringstream o;
    o << std::setprecision(17) << e.name << ' ' << e.sharp << ' ' << e.blurred << ' ' << e.panorama << ' '
      << (e.exposure ? std::to_string(*e.exposure) : "auto") << ' ' << e.yaw << ' ' << e.pitch << ' ' << e.roughness;
    return o.str();
}

std::string dump(const ButtonConfig& b)
{
    std::ostringstream o;
    o << std::setprecision(17) << b.input << ' ' << b.press.has_value() << ' ' << b.hold.has_value() << ' ' << b.debounce
      << ' ' << b.holdTime << ' ' << b.repeat;
    return o.str();
}

// The least an entry of a list of tables needs to be kept.
std::string minimalEntry(std::string_view section)
{
    return section == "buttons" ? "input = \"KEY_A\"\npress = \"Reload\"\n" : "image = \"a.png\"\n";
}

// `lines` as a TOML document with each key in its table: "key = value" lines by key.
std::string document(const std::vector<std::pair<const SettingKey*, std::string>>& values)
{
    std::string top, tables;
    for (const std::string_view section : settingSections()) {
        std::string body;
        for (const auto& [row, value] : values)
            if (row->section() == section) body += std::string(row->name()) + " = " + value + "\n";
        if (body.empty()) continue;
        tables += isTableList(section) ? "[[" + std::string(section) + "]]\n" + minimalEntry(section)
                                       : "[" + std::string(section) + "]\n";
        tables += body;
    }
    for (const auto& [row, value] : values)
        if (row->section().empty()) top += std::string(row->key) + " = " + value + "\n";
    return top + tables;
}

std::vector<std::string> lines(const std::vector<SettingsMistake>& mistakes)
{
    std::vector<std::string> out;
    for (const auto& m : mistakes) out.push_back(m.what);
    return out;
}

TEST(SettingsSchema, RowsAreWellFormed)
{
    std::set<std::string_view> keys;
    for (const SettingKey& row : settingKeys()) {
        EXPECT_TRUE(keys.insert(row.key).second) << row.key << " twice";
        EXPECT_FALSE(row.doc.empty()) << row.key;
        EXPECT_NE(row.doc.back(), '.') << row.key << ": a doc line ends without a full stop";
        if (row.kind == SettingKind::Number || row.kind == SettingKind::Integer) {
            EXPECT_LT(row.min, row.max) << row.key;
        }
        if (!row.words.empty()) {
            EXPECT_TRUE(row.kind == SettingKind::Text || row.kind == SettingKind::Number || row.kind == SettingKind::Path)
                << row.key << ": words are choices of a string, or instead of a number or a path";
        }
        if (!row.flag.empty()) {
            EXPECT_EQ(row.flag.rfind("--", 0), 0u) << row.key;
        }
        // A row reads into a field of its own kind (a Number into a double or a float, ...).
        const SettingKind kind = std::visit(
            [&](auto field) {
                using Field = decltype(field);
                if constexpr (std::is_same_v<Field, std::monostate>) return row.kind;
                else {
                    using Value = std::decay_t<decltype(field(std::declval<Settings&>()))>;
                    if constexpr (std::is_same_v<Value, double> || std::is_same_v<Value, float>) return SettingKind::Number;
                    else if constexpr (std::is_same_v<Value, int>) return SettingKind::Integer;
                    else if constexpr (std::is_same_v<Value, bool>) return SettingKind::Boolean;
                    else if constexpr (std::is_same_v<Value, std::string>) return SettingKind::Text;
                    else if constexpr (std::is_same_v<Value, fs::path>) return SettingKind::Path;
                    else if constexpr (std::is_same_v<Value, glm::vec3>) return SettingKind::Colour;
                    else return SettingKind::TextList;
                }
            },
            row.field);
        EXPECT_EQ(kind, row.kind) << row.key << ": its field is of another kind";
        if (isTableList(row.section())) {
            EXPECT_TRUE(std::holds_alternative<std::monostate>(row.field)) << row.key << ": an entry's key is not in Settings";
        }
    }
}

// Loading every key at the schema's built-in value changes nothing: the schema's values
// are the ones in Settings, EnvironmentSource and ButtonConfig.
TEST(SettingsSchema, BuiltInValuesAreTheDefaults)
{
    std::vector<std::pair<const SettingKey*, std::string>> values;
    for (const SettingKey& row : settingKeys())
        if (!builtInValue(row).empty()) values.emplace_back(&row, builtInValue(row));
    Settings loaded;
    const auto mistakes = loadSettingsText(document(values), kOrigin, loaded);
    EXPECT_EQ(lines(mistakes), std::vector<std::string>{}) << document(values);

    Settings minimal;
    std::string entries;
    for (const std::string_view section : {"environments", "buttons"})
        entries += "[[" + std::string(section) + "]]\n" + minimalEntry(section);
    loadSettingsText(entries, kOrigin, minimal);
    ASSERT_EQ(loaded.environments.size(), 1u);
    ASSERT_EQ(loaded.input.buttons.size(), 1u);
    EXPECT_EQ(dump(loaded.environments[0]), dump(minimal.environments[0]));
    EXPECT_EQ(dump(loaded.input.buttons[0]), dump(minimal.input.buttons[0]));
    loaded.environments.clear();
    loaded.input.buttons = InputSettings::defaultButtons();
    EXPECT_EQ(dump(loaded), dump(Settings{}));
}

// The reader takes each number at its row's ends and refuses it just past them, in the
// row's words: the ranges are the schema's, not the reader's own.
TEST(SettingsSchema, TheReaderChecksEveryNumberAgainstItsRow)
{
    for (const SettingKey& row : settingKeys()) {
        if (row.kind != SettingKind::Number && row.kind != SettingKind::Integer) continue;
        for (const double end : {row.min, row.max}) {
            Settings s;
            const std::string text = document({{&row, formatNumber(end)}});
            EXPECT_EQ(lines(loadSettingsText(text, kOrigin, s)), std::vector<std::string>{}) << text;
        }
        const double past = row.max + row.step;
        Settings s;
        const std::string text = document({{&row, formatNumber(past)}});
        const auto mistakes = loadSettingsText(text, kOrigin, s);
        ASSERT_EQ(mistakes.size(), 1u) << text;
        const std::string prefix = isTableList(row.section()) ? std::string(row.section()) + "[0]." + std::string(row.name())
                                                              : std::string(row.key);
        EXPECT_NE(mistakes[0].what.find(": " + prefix + ": " + *outOfRange(row, past) + ", got " + formatNumber(past)),
                  std::string::npos)
            << mistakes[0].what;
    }
}

// Each flag that sets a key refuses what the settings file refuses, naming the flag.
TEST(SettingsSchema, FlagsAreCheckedByTheirRows)
{
    const std::pair<const char*, std::function<void(Overrides&, double)>> flags[] = {
        {"scene.rotation_speed", [](Overrides& o, double v) { o.speed = v; }},
        {"fps", [](Overrides& o, double v) { o.fps = v; }},
        {"scene.tilt", [](Overrides& o, double v) { o.tilt = v; }},
        {"scene.fov", [](Overrides& o, double v) { o.fov = v; }},
        {"kms.stats_interval", [](Overrides& o, double v) { o.statsInterval = v; }},
        {"input.attract_after", [](Overrides& o, double v) { o.attractAfter = v; }},
        {"kms.samples", [](Overrides& o, double v) { o.samples = int(v); }},
        {"rotation", [](Overrides& o, double v) { o.rotation = int(v); }},
    };
    std::vector<SettingsMistake> ignored;
    for (const auto& [key, set] : flags) {
        const SettingKey& row = settingKey(key);
        for (const double good : {row.min, row.max}) {
            Overrides o;
            set(o, good);
            EXPECT_NO_THROW(resolveSettings(o, ignored)) << row.flag << " " << good;
        }
        const double past = row.max + row.step;
        Overrides o;
        set(o, past);
        try {
            resolveSettings(o, ignored);
            ADD_FAILURE() << row.flag << " " << past << " was taken";
        } catch (const InputError& e) {
            EXPECT_EQ(std::string(e.what()), std::string(row.flag) + " " + formatNumber(past) + ": " + *outOfRange(row, past));
        }
    }
    Overrides nan;
    nan.fps = std::nan("");
    EXPECT_THROW(resolveSettings(nan, ignored), InputError);
    Overrides camera;
    camera.camera = "fisheye";
    try {
        resolveSettings(camera, ignored);
        ADD_FAILURE() << "--camera fisheye was taken";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "--camera 'fisheye': expected perspective or orthographic");
    }
}

// Every flag the schema names is one the command line takes (run has them all).
TEST(SettingsSchema, EveryFlagIsOnTheCommandLine)
{
    const fs::path out = fs::temp_directory_path() / ("spheremap-schema-help-" + std::to_string(getpid()));
    ASSERT_EQ(std::system((std::string(SPHEREMAP_BINARY) + " run --help >" + out.string()).c_str()), 0);
    const std::string help = readText(out);
    fs::remove(out);
    for (const SettingKey& row : settingKeys())
        if (!row.flag.empty()) {
            EXPECT_NE(help.find(std::string(row.flag) + " "), std::string::npos) << row.flag << " for " << row.key;
        }
}

}  // namespace
}  // namespace spheremap
