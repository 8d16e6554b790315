// The three places the settings keys are written for people, against the schema
// (app/settings/settings_keys.cpp): packaging/spheremap.toml sets every key, and only
// those, at its built-in value; spheremap.toml(5) describes every key, and only those, in
// its table's section, with the built-in value and range the schema has; docs/settings.md
// holds the schema's table of every key as `spheremap settings-reference` makes it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <toml++/toml.h>

#include "errors.hpp"
#include "settings.hpp"
#include "settings_schema.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = fs::path(SPHEREMAP_TESTS) / "..";

std::string readText(const fs::path& path)
{
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), {}};
}

// A value written as TOML ("60.0", "\"auto\"", "[0.1, 0.2, 0.3]") as the table's "value";
// an empty table when it is not TOML.
toml::table parseValue(const std::string& text)
{
    try {
        return toml::parse("value = " + text);
    } catch (const toml::parse_error&) {
        return {};
    }
}

std::string tomlText(const toml::node& node)
{
    std::ostringstream out;
    node.visit([&](const auto& value) { out << value; });
    return out.str();
}

// The same value: numbers by value (60 is 60.0), strings, booleans, arrays item by item.
bool sameValue(const toml::node& a, const toml::node& b)
{
    if (a.is_number() && b.is_number()) return a.value<double>() == b.value<double>();
    if (a.is_array() && b.is_array()) {
        const toml::array &x = *a.as_array(), &y = *b.as_array();
        if (x.size() != y.size()) return false;
        for (std::size_t i = 0; i < x.size(); ++i)
            if (!sameValue(x[i], y[i])) return false;
        return true;
    }
    if (a.type() != b.type()) return false;
    if (a.is_string()) return a.value<std::string>() == b.value<std::string>();
    if (a.is_boolean()) return a.value<bool>() == b.value<bool>();
    return false;
}

// The rows of one section of the file: "" is the top level.
std::vector<const SettingKey*> rowsOf(std::string_view section)
{
    std::vector<const SettingKey*> rows;
    for (const SettingKey& row : settingKeys())
        if (row.section() == section) rows.push_back(&row);
    return rows;
}

// --- packaging/spheremap.toml -----------------------------------------------------------

// The package's paths stand in for the search (the assets folder and the mask in it),
// and screenshots go where the service may write (test_packaged_settings checks those).
const std::set<std::string_view> kPackagedOwnValues = {"scene.assets", "scene.mask", "input.screenshots"};

TEST(SettingsDocs, ThePackagedFileSetsEveryKeyAtItsBuiltInValue)
{
    const fs::path file = kSource / "packaging/spheremap.toml";
    const std::string text = readText(file);
    const toml::table root = toml::parse(text);
    for (const auto& [name, node] : root) {  // only keys the schema has
        const std::string key(name.str());
        if (node.is_table()) {
            for (const auto& [inner, value] : *node.as_table())
                EXPECT_NO_THROW(settingKey(key + "." + std::string(inner.str()))) << file << ": " << key << "." << inner.str();
        } else if (node.is_array() && isTableList(key)) {
            for (const auto& entry : *node.as_array())
                for (const auto& [inner, value] : *entry.as_table())
                    EXPECT_NO_THROW(settingKey(key + "." + std::string(inner.str()))) << file << ": [[" << key << "]] " << inner.str();
        } else {
            EXPECT_NO_THROW(settingKey(key)) << file << ": " << key;
        }
    }
    for (const SettingKey& row : settingKeys()) {  // every key the schema has, at its value
        if (isTableList(row.section())) {
            // In an entry, or in the commented-out example of a panorama.
            bool found = text.find("\n# " + std::string(row.name()) + " = ") != std::string::npos;
            for (const auto& entry : *root[row.section()].as_array()) found = found || entry.as_table()->contains(row.name());
            EXPECT_TRUE(found) << file << " has no [[" << row.section() << "]] " << row.name();
            continue;
        }
        const toml::node* node = root.at_path(row.key).node();
        if (!node) {
            ADD_FAILURE() << file << " has no " << row.key;
            continue;
        }
        if (kPackagedOwnValues.count(row.key)) continue;
        const toml::table builtIn = parseValue(builtInValue(row));
        ASSERT_TRUE(builtIn.contains("value")) << row.key << ": " << builtInValue(row);
        EXPECT_TRUE(sameValue(*node, *builtIn.get("value")))
            << file << ": " << row.key << " = " << tomlText(*node) << ", and its built-in value is " << builtInValue(row);
    }
}

// --- packaging/spheremap.toml.5 ----------------------------------------------------------

// roff to text: \(dq is ", \- is -, \& is nothing, font changes go.
std::string plain(const std::string& roff)
{
    std::string text = std::regex_replace(roff, std::regex(R"(\\\(dq)"), "\"");
    text = std::regex_replace(text, std::regex(R"(\\f[BIRP])"), "");
    text = std::regex_replace(text, std::regex(R"(\\&)"), "");
    return std::regex_replace(text, std::regex(R"(\\-)"), "-");
}

// A macro line's arguments: words, or "quoted strings".
std::vector<std::string> macroArguments(const std::string& line)
{
    std::vector<std::string> args;
    std::size_t at = line.find(' ');
    while (at != std::string::npos && at < line.size()) {
        while (at < line.size() && line[at] == ' ') ++at;
        if (at >= line.size()) break;
        const bool quoted = line[at] == '"';
        const std::size_t end = quoted ? line.find('"', at + 1) : line.find(' ', at);
        args.push_back(line.substr(quoted ? at + 1 : at, (end == std::string::npos ? line.size() : end) - at - (quoted ? 1 : 0)));
        at = end == std::string::npos ? end : end + 1;
    }
    return args;
}

// One .TP paragraph: the keys its first line names, with the values it gives them
// (".BR width " = 1280, " height " = 720""), every bold word in it, and its text.
struct ManParagraph {
    std::vector<std::string> keys;
    std::map<std::string, std::string> builtIn;
    std::set<std::string> bold;
    std::string text;
};

std::vector<ManParagraph> manParagraphs(const std::string& section)
{
    std::vector<ManParagraph> paragraphs;
    std::istringstream in(section);
    bool header = false;
    for (std::string line; std::getline(in, line);) {
        if (line == ".TP") {
            paragraphs.emplace_back();
            header = true;
            continue;
        }
        if (paragraphs.empty()) continue;
        ManParagraph& p = paragraphs.back();
        const bool bold = line.rfind(".B ", 0) == 0, alternating = line.rfind(".BR ", 0) == 0;
        const bool macro = line.rfind('.', 0) == 0;
        const std::vector<std::string> args = macro ? macroArguments(line) : std::vector<std::string>{};
        std::vector<std::string> pending;
        for (std::size_t i = 0; (bold || alternating) && i < args.size(); ++i) {
            const std::string arg = plain(args[i]);
            if (bold || i % 2 == 0) {
                p.bold.insert(arg);
                if (header) pending.push_back(arg), p.keys.push_back(arg);
            } else if (const auto equals = arg.find("= "); header && equals != std::string::npos) {
                std::string value = arg.substr(equals + 2);
                while (!value.empty() && (value.back() == ',' || value.back() == ' ')) value.pop_back();
                for (const std::string& key : pending) p.builtIn[key] = value;
                pending.clear();
            }
        }
        for (const std::string& arg : args) p.text += plain(arg) + " ";
        if (!macro) p.text += plain(line) + " ";
        header = false;
    }
    return paragraphs;
}

std::string manHeading(std::string_view section)
{
    if (section.empty()) return "\"TOP LEVEL\"";
    return isTableList(section) ? "[[" + std::string(section) + "]]" : "[" + std::string(section) + "]";
}

std::string manSection(const std::string& page, const std::string& heading)
{
    const auto start = page.find("\n.SH " + heading + "\n");
    if (start == std::string::npos) return {};
    const auto end = page.find("\n.SH ", start + 1);
    return page.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

// The paragraph that describes `name`: the one whose first line names it, else one that
// names it in bold (the panorama's options, in its paragraph).
const ManParagraph* describing(const std::vector<ManParagraph>& paragraphs, const std::string& name)
{
    for (const ManParagraph& p : paragraphs)
        if (std::find(p.keys.begin(), p.keys.end(), name) != p.keys.end()) return &p;
    for (const ManParagraph& p : paragraphs)
        if (p.bold.count(name)) return &p;
    return nullptr;
}

TEST(SettingsDocs, TheManPageDescribesEveryKeyWithItsValueAndRange)
{
    const std::string page = readText(kSource / "packaging/spheremap.toml.5");
    ASSERT_FALSE(page.empty());
    std::vector<std::string_view> sections = {""};
    for (const std::string_view section : settingSections()) sections.push_back(section);
    for (const std::string_view section : sections) {
        const std::string heading = manHeading(section);
        const std::vector<ManParagraph> paragraphs = manParagraphs(manSection(page, heading));
        ASSERT_FALSE(paragraphs.empty()) << "spheremap.toml.5 has no .SH " << heading;
        const std::vector<const SettingKey*> rows = rowsOf(section);
        for (const ManParagraph& p : paragraphs)  // only keys the schema has
            for (const std::string& key : p.keys)
                EXPECT_TRUE(std::any_of(rows.begin(), rows.end(), [&](const SettingKey* r) { return r->name() == key; }))
                    << "spheremap.toml.5 " << heading << " describes " << key << ", which the schema does not have";
        std::map<const ManParagraph*, std::set<std::string>> rangesOf;
        for (const SettingKey* row : rows) {
            const std::string name(row->name());
            const ManParagraph* p = describing(paragraphs, name);
            if (!p) {
                ADD_FAILURE() << "spheremap.toml.5 " << heading << " does not describe " << name;
                continue;
            }
            const std::string builtIn = builtInValue(*row);
            if (const auto stated = p->builtIn.find(name); stated != p->builtIn.end()) {
                const toml::table man = parseValue(stated->second), schema = parseValue(builtIn);
                EXPECT_TRUE(man.contains("value") && schema.contains("value") &&
                            sameValue(*man.get("value"), *schema.get("value")))
                    << "spheremap.toml.5 says " << row->key << " = " << stated->second << "; the schema says " << builtIn;
            } else if (!builtIn.empty() && !isTableList(section)) {
                ADD_FAILURE() << "spheremap.toml.5 gives no value for " << row->key << " (the schema's: " << builtIn << ")";
            }
            if (const std::string range = rangeText(*row); !range.empty()) {
                EXPECT_NE(p->text.find(range), std::string::npos)
                    << "spheremap.toml.5 does not give " << row->key << "'s range, " << range << ", in: " << p->text;
                rangesOf[p].insert(range);
            }
            for (const std::string_view word : row->wordList())
                EXPECT_NE(p->text.find(std::string(word)), std::string::npos)
                    << "spheremap.toml.5 does not name " << row->key << "'s " << word;
        }
        // A range the page gives must be one of its keys' ("5 to 120", not a stale "1 to 170").
        const std::regex range(R"((-?[0-9]+(\.[0-9]+)?) to (-?[0-9]+(\.[0-9]+)?))");
        for (const ManParagraph& p : paragraphs)
            for (auto m = std::sregex_iterator(p.text.begin(), p.text.end(), range); m != std::sregex_iterator(); ++m)
                EXPECT_TRUE(rangesOf[&p].count(m->str()))
                    << "spheremap.toml.5 " << heading << " gives the range " << m->str()
                    << ", which none of the schema's keys it describes has, in: " << p.text;
    }
}

// --- docs/settings.md --------------------------------------------------------------------

TEST(SettingsDocs, TheManualHoldsTheTableOfEveryKey)
{
    const std::string manual = readText(kSource / "docs/settings.md");
    ASSERT_FALSE(manual.empty());
    std::string remade;
    ASSERT_NO_THROW(remade = withSettingsReference(manual));
    if (manual != remade) {  // the first line that differs, not both files whole
        std::istringstream was(manual), is(remade);
        std::string a, b;
        while (std::getline(was, a) && std::getline(is, b) && a == b) {}
        ADD_FAILURE() << "docs/settings.md's table of every key is not the schema's (run build/bin/spheremap "
                         "settings-reference docs/settings.md):\n  docs: " << a << "\n  schema: " << b;
    }
    for (const SettingKey& row : settingKeys())
        EXPECT_NE(manual.find("`" + std::string(isTableList(row.section()) ? row.name() : row.key) + "`"), std::string::npos)
            << row.key;
}

// The manual's examples are settings files the reader takes whole: no key the schema
// lacks, no value outside its range (every page of docs/, not only settings.md).
TEST(SettingsDocs, TheManualsExamplesReadWithoutMistakes)
{
    int examples = 0;
    for (const auto& entry : fs::directory_iterator(kSource / "docs")) {
        if (entry.path().extension() != ".md") continue;
        const std::string page = readText(entry.path());
        for (std::size_t at = page.find("```toml\n"); at != std::string::npos; at = page.find("```toml\n", at + 1)) {
            const std::size_t start = at + 8, end = page.find("```", start);
            ASSERT_NE(end, std::string::npos) << entry.path();
            Settings settings;
            try {
                for (const auto& mistake : loadSettingsText(page.substr(start, end - start), entry.path(), settings))
                    ADD_FAILURE() << mistake.line();
            } catch (const InputError& e) {
                ADD_FAILURE() << entry.path().filename() << ": " << e.what();
            }
            ++examples;
        }
    }
    EXPECT_GT(examples, 0);
}

}  // namespace
}  // namespace spheremap
