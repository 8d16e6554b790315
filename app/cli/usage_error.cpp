#include "usage_error.hpp"

#include <algorithm>

namespace spheremap {

namespace {

bool startsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// "NAME: REST" -> {NAME, REST}; NAME empty when there is no ": ".
std::pair<std::string, std::string> nameAndRest(const std::string& text)
{
    const auto colon = text.find(": ");
    if (colon == std::string::npos) return {"", text};
    return {text.substr(0, colon), text.substr(colon + 2)};
}

}  // namespace

std::string usageErrorText(const CLI::ParseError& error, const std::vector<std::string>& args, const std::string& command)
{
    const std::string text = error.what();
    const std::string where = command.empty() ? "spheremap" : "spheremap " + command;
    if (dynamic_cast<const CLI::ExtrasError*>(&error)) {
        // The first word not understood, as typed.
        const auto [unused, listed] = nameAndRest(text);
        std::vector<std::string> extras;
        for (std::size_t at = 0; at < listed.size();) {
            const std::size_t end = std::min(listed.find(' ', at), listed.size());
            extras.push_back(listed.substr(at, end - at));
            at = end + 1;
        }
        const auto first = std::find_if(args.begin(), args.end(), [&](const std::string& arg) {
            return std::find(extras.begin(), extras.end(), arg) != extras.end();
        });
        const std::string word = first != args.end() ? *first : (extras.empty() ? listed : extras.front());
        if (startsWith(word, "-")) return word + ": no such option for " + where;
        if (command.empty()) return word + ": no such command";
        return word + ": " + where + " takes no such argument";
    }
    if (dynamic_cast<const CLI::ValidationError*>(&error)) {
        // CLI::Range's "NAME: Value X not in range A to B", which a word that is no number gets too.
        const auto [name, rest] = nameAndRest(text);
        const std::string value = "Value ", range = " not in range ";
        if (const auto at = rest.find(range); startsWith(rest, value) && at != std::string::npos) {
            // CLI11 2.3 (Debian 12) says "1 to 10", 2.4 (Debian 13) "[1 - 10]".
            std::string bounds = rest.substr(at + range.size());
            if (bounds.size() > 2 && bounds.front() == '[' && bounds.back() == ']') {
                bounds = bounds.substr(1, bounds.size() - 2);
                if (const auto dash = bounds.find(" - "); dash != std::string::npos) bounds.replace(dash, 3, " to ");
            }
            return name + " " + rest.substr(value.size(), at - value.size()) + ": expected a number from " + bounds;
        }
        return text;
    }
    if (dynamic_cast<const CLI::ArgumentMismatch*>(&error)) {
        const auto [name, rest] = nameAndRest(text);
        if (!name.empty() && rest.find("required") != std::string::npos && rest.find("missing") != std::string::npos)
            return name + ": expected a value after it";
        return text;
    }
    if (dynamic_cast<const CLI::RequiredError*>(&error)) {
        const std::string suffix = " is required";
        if (text.size() > suffix.size() && text.ends_with(suffix))
            return where + " needs " + text.substr(0, text.size() - suffix.size());
        return text;
    }
    if (dynamic_cast<const CLI::ConversionError*>(&error)) {
        // "Could not convert: NAME = VALUE"
        const std::string prefix = "Could not convert: ";
        if (startsWith(text, prefix)) {
            const std::string rest = text.substr(prefix.size());
            if (const auto eq = rest.find(" = "); eq != std::string::npos)
                return rest.substr(0, eq) + " " + rest.substr(eq + 3) + ": expected a number";
        }
        return text;
    }
    return text;
}

}  // namespace spheremap
