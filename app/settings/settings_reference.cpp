// docs/settings.md's table of every key, made from the schema so it cannot drift from it
// (`spheremap settings-reference docs/settings.md` rewrites it; a test compares).
#include <sstream>

#include "errors.hpp"
#include "settings_schema.hpp"

namespace spheremap {

namespace {

constexpr std::string_view kBegin = "<!-- settings-reference: begin";
constexpr std::string_view kEnd = "<!-- settings-reference: end";

// A table cell: a '|' would end it.
std::string cell(std::string_view text)
{
    std::string out;
    for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
}

std::string code(std::string_view text) { return text.empty() ? std::string() : "`" + std::string(text) + "`"; }

}  // namespace

std::string settingsReference()
{
    std::ostringstream out;
    out << "| Key | Takes | Built in | Flag | What it is |\n|---|---|---|---|---|\n";
    for (const SettingKey& row : settingKeys()) {
        const std::string key = isTableList(row.section())
                                    ? "`[[" + std::string(row.section()) + "]]` " + code(row.name())
                                    : code(row.key);
        out << "| " << key << " | " << cell(whatItTakes(row)) << " | " << cell(code(builtInValue(row))) << " | "
            << code(row.flag) << " | " << cell(row.doc) << " |\n";
    }
    return out.str();
}

std::string withSettingsReference(const std::string& markdown)
{
    const auto begin = markdown.find(kBegin);
    const auto end = markdown.find(kEnd);
    if (begin == std::string::npos || end == std::string::npos || end < begin)
        throw InputError("no settings-reference marker lines (" + std::string(kBegin) + " ... -->, then " +
                         std::string(kEnd) + " -->) to put the table of every key between");
    const auto afterBegin = markdown.find('\n', begin);
    if (afterBegin == std::string::npos || afterBegin > end)
        throw InputError("the settings-reference begin marker must be a line of its own");
    return markdown.substr(0, afterBegin + 1) + settingsReference() + markdown.substr(end);
}

}  // namespace spheremap
