// The settings file's values, checked as they are read: one Reader walks one TOML table,
// checks each key against its row in the schema, and records a mistake (the key keeps
// its default) instead of stopping. Used by settings.cpp only.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <toml++/toml.h>

#include "settings_mistake.hpp"
#include "settings_schema.hpp"

namespace spheremap::settings_file {

inline std::string typeName(const toml::node& node)
{
    switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "true/false";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
    }
}

// Walks one table, checking each key against its row in the schema (settings_schema.hpp);
// remembers which keys it has asked about, so that a key in the schema that no code reads
// is found by the first test that reads its table.
// A mistake is recorded and the key keeps the value it had (its default); reading goes on.
// A path written in the settings file `origin`: relative to the file's folder, made
// absolute, so every message (and the journal) names the folder that was searched.
inline std::filesystem::path pathFromFile(const std::filesystem::path& origin, const std::string& text)
{
    return std::filesystem::absolute(origin.parent_path() / text).lexically_normal();
}

class Reader {
public:
    // `section`: the schema's name for the table ("scene", "buttons"; "" at the top);
    // `prefix`: the key's prefix in messages ("scene.", "buttons[2].").
    Reader(const toml::table& table, std::string section, std::string prefix, const std::filesystem::path& origin,
           std::vector<SettingsMistake>& mistakes)
        : table_(table), section_(std::move(section)), prefix_(std::move(prefix)), origin_(origin), mistakes_(mistakes) {}

    void mistake(const toml::node& node, const std::string& key, const std::string& what,
                 const char* fallback = "using its default")
    {
        mistakes_.push_back({origin_.string() + ":" + std::to_string(node.source().begin.line) + ": " + prefix_ + key +
                                 ": " + what,
                             fallback, int(node.source().begin.line)});
        ++valueMistakes_;
    }
    // Mistakes in values (not unknown keys): a [[buttons]] or [[environments]] entry with
    // one is left out.
    int valueMistakes() const { return valueMistakes_; }

    const toml::node* find(const std::string& key)
    {
        asked_.push_back(key);
        return table_.get(key);
    }

    // Every key of this table that the schema gives a field in Settings.
    void fields(Settings& settings)
    {
        for (const SettingKey& row : settingKeys()) {
            if (row.section() != section_) continue;
            std::visit(
                [&](auto field) {
                    if constexpr (!std::is_same_v<decltype(field), std::monostate>) read(std::string(row.name()), field(settings));
                },
                row.field);
        }
    }

    void number(const std::string& key, double& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_number()) return mistake(*node, key, "expected a number, got " + typeName(*node));
        const double value = node->value<double>().value_or(0.0);
        if (const auto expected = outOfRange(row, value)) return mistake(*node, key, *expected + ", got " + formatNumber(value));
        out = value;
    }
    void number(const std::string& key, float& out)
    {
        double value = out;
        number(key, value);
        out = float(value);
    }
    void integer(const std::string& key, int& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_integer()) return mistake(*node, key, "expected an integer, got " + typeName(*node));
        const auto value = node->value<std::int64_t>().value_or(0);
        if (const auto expected = outOfRange(row, double(value)))
            return mistake(*node, key, *expected + ", got " + std::to_string(value));
        out = int(value);
    }
    void boolean(const std::string& key, bool& out)
    {
        schemaRow(key);  // only keys the schema has: a std::logic_error for any other
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_boolean()) return mistake(*node, key, "expected true or false, got " + typeName(*node));
        out = node->value<bool>().value_or(false);
    }
    // A key with words takes only those, unless it is a path (scene.mesh: a built-in
    // shape's name, or a file).
    void string(const std::string& key, std::string& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_string()) return mistake(*node, key, "expected a string, got " + typeName(*node));
        const std::string value = node->value<std::string>().value_or("");
        const auto words = row.wordList();
        if (row.kind != SettingKind::Path && !words.empty() && std::find(words.begin(), words.end(), value) == words.end()) {
            std::string list;
            for (const std::string_view word : words) list += (list.empty() ? "" : ", ") + std::string(word);
            return mistake(*node, key, "expected one of " + list + ", got '" + value + "'");
        }
        out = value;
    }
    void path(const std::string& key, std::filesystem::path& out)
    {
        std::string text;
        string(key, text);
        if (!text.empty()) out = pathFromFile(origin_, text);
    }
    void colour(const std::string& key, glm::vec3& out)
    {
        const std::string range = rangeText(schemaRow(key));
        const toml::node* node = find(key);
        if (!node) return;
        const toml::array* array = node->as_array();
        if (!array || array->size() != 3 || !allNumbers(*array))
            return mistake(*node, key, "expected [red, green, blue] with numbers from " + range);
        glm::vec3 colour;
        for (int i = 0; i < 3; ++i) {
            const double c = (*array)[std::size_t(i)].value<double>().value_or(-1.0);
            if (outOfRange(schemaRow(key), c)) return mistake(*node, key, "expected colour values from " + range);
            colour[i] = float(c);
        }
        out = colour;
    }
    void strings(const std::string& key, std::vector<std::string>& out)
    {
        schemaRow(key);  // only keys the schema has
        const toml::node* node = find(key);
        if (!node) return;
        const toml::array* array = node->as_array();
        if (!array || (!array->empty() && !array->is_homogeneous(toml::node_type::string)))
            return mistake(*node, key, "expected an array of strings");
        out.clear();
        for (const auto& e : *array) out.push_back(e.value<std::string>().value_or(""));
    }

    // Every key not in the schema's table is a mistake (a typo most likely): say so, with
    // the known ones, and ignore it.
    void rejectUnknown()
    {
        std::vector<std::string> known;
        for (const SettingKey& row : settingKeys())
            if (row.section() == section_) known.emplace_back(row.name());
        if (section_.empty())
            for (const std::string_view section : settingSections()) known.emplace_back(section);
        for (const std::string& key : known)
            if (std::find(asked_.begin(), asked_.end(), key) == asked_.end())
                throw std::logic_error("settings schema: " + prefix_ + key + " is never read (read it in app/settings/settings.cpp)");
        const int before = valueMistakes_;
        for (const auto& [key, node] : table_) {
            const std::string name(key.str());
            if (std::find(known.begin(), known.end(), name) != known.end()) continue;
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            mistake(node, name, "unknown key (known here: " + list + ")", "ignored");
        }
        valueMistakes_ = before;
    }

private:
    const SettingKey& schemaRow(const std::string& key) const
    {
        return settingKey(section_.empty() ? key : section_ + "." + key);
    }
    void read(const std::string& key, double& out) { number(key, out); }
    void read(const std::string& key, float& out) { number(key, out); }
    void read(const std::string& key, int& out) { integer(key, out); }
    void read(const std::string& key, bool& out) { boolean(key, out); }
    void read(const std::string& key, std::string& out) { string(key, out); }
    void read(const std::string& key, std::filesystem::path& out) { path(key, out); }
    void read(const std::string& key, glm::vec3& out) { colour(key, out); }
    void read(const std::string& key, std::vector<std::string>& out) { strings(key, out); }

    static bool allNumbers(const toml::array& array)
    {
        for (const auto& e : array)
            if (!e.is_number()) return false;
        return true;
    }

    const toml::table& table_;
    std::string section_;
    std::string prefix_;
    const std::filesystem::path& origin_;
    std::vector<SettingsMistake>& mistakes_;
    std::vector<std::string> asked_;
    int valueMistakes_ = 0;
};

inline const toml::table* subTable(Reader& reader, const std::string& key)
{
    const toml::node* node = reader.find(key);
    if (!node) return nullptr;
    if (!node->is_table()) {
        reader.mistake(*node, key, "expected a table ([" + key + "]), got " + typeName(*node), "its keys use their defaults");
        return nullptr;
    }
    return node->as_table();
}

}  // namespace spheremap::settings_file
