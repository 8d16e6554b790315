// spheremap(1) against the command line it documents: every command `spheremap --help`
// lists has its paragraph, every flag of a command is described in that paragraph or in
// an "Options of ..." part that names the command, a flag that takes words lists them all,
// and the actions and the ctl commands are all named. The command line is read from the
// binary's own --help, as a person reads it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "control.hpp"
#include "run_binary.hpp"
#include "settings_schema.hpp"
#include "show.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;
using testing::linesOf;
using testing::readFile;

// Roff as a reader sees it: "\-" is "-", font changes and quotes gone.
std::string plain(std::string text)
{
    text = std::regex_replace(text, std::regex(R"(\\-)"), "-");
    text = std::regex_replace(text, std::regex(R"(\\f[BIRP])"), "");
    text = std::regex_replace(text, std::regex("\""), "");
    return text;
}

// The page in its parts: "COMMANDS run" is run's paragraph, "OPTIONS Options of run,
// render and bench" a part of OPTIONS, "ACTIONS" a section.
std::map<std::string, std::string> partsOf(const std::string& page)
{
    std::map<std::string, std::string> parts;
    std::string section, part;
    bool tagNext = false;
    for (const std::string& line : linesOf(page)) {
        if (line.rfind(".SH ", 0) == 0) {
            section = plain(line.substr(4)), part = section;
        } else if (line.rfind(".SS ", 0) == 0) {
            part = section + " " + plain(line.substr(4));
        } else if (line == ".TP" && section == "COMMANDS") {
            tagNext = true;
            continue;
        } else if (tagNext) {  // ".B run", ".BI ctl \" command\"": the command is the first word
            std::istringstream words(plain(line));
            std::string macro, name;
            words >> macro >> name;
            part = section + " " + name;
        }
        tagNext = false;
        parts[part] += plain(line) + "\n";
    }
    return parts;
}

// Whether `text` has `flag` as a whole word: "--frame" is not in "--frames".
bool mentions(const std::string& text, const std::string& flag)
{
    const std::regex word("(^|[^a-z-])" + std::regex_replace(flag, std::regex("-"), "\\-") + "($|[^a-z-])");
    return std::regex_search(text, word);
}

struct Command {
    std::string name;
    std::vector<std::string> flags;  // "--frames", "-o", ...; not -h and --help
};

// The commands and their flags, as `spheremap --help` and `spheremap NAME --help` list them.
std::vector<Command> commandLine(const fs::path& folder)
{
    std::vector<Command> commands;
    const auto top = testing::runBinary("--help", folder);
    EXPECT_EQ(top.status, 0) << top.err;
    bool listing = false;
    for (const std::string& line : top.outLines()) {
        if (line == "Subcommands:") listing = true;
        std::smatch m;
        if (listing && std::regex_match(line, m, std::regex(R"(  ([a-z-]+)  +.*)"))) commands.push_back({m[1], {}});
    }
    for (Command& command : commands) {
        const auto help = testing::runBinary(command.name + " --help", folder);
        EXPECT_EQ(help.status, 0) << command.name << ": " << help.err;
        const std::regex flag(R"((^|[ ,])(--?[a-z][a-z-]*))");
        for (const std::string& line : help.outLines()) {
            if (line.rfind("  -", 0) != 0) continue;  // an option's line: "  -o,--output TEXT  ..."
            const std::string names = line.substr(0, line.find("  ", 2));
            for (std::sregex_iterator it(names.begin(), names.end(), flag), end; it != end; ++it)
                if ((*it)[2] != "-h" && (*it)[2] != "--help") command.flags.push_back((*it)[2]);
        }
    }
    return commands;
}

class ManPage : public ::testing::Test {
protected:
    void SetUp() override
    {
        folder = fs::temp_directory_path() / ("spheremap-man-page-" + std::to_string(getpid()));
        fs::create_directories(folder);
        parts = partsOf(readFile(fs::path(SPHEREMAP_TESTS) / ".." / "packaging" / "spheremap.1"));
    }
    void TearDown() override { fs::remove_all(folder); }

    // The command's paragraph and every "Options of" part that names it.
    std::string aboutCommand(const std::string& name) const
    {
        std::string text;
        for (const auto& [part, body] : parts) {
            if (part == "COMMANDS " + name) text += body;
            const std::string prefix = "OPTIONS Options of ";
            if (part.rfind(prefix, 0) != 0) continue;
            const std::string named = std::regex_replace(part.substr(prefix.size()), std::regex(" and "), ", ");
            if (mentions(", " + named + ",", name)) text += body;
        }
        return text;
    }

    fs::path folder;
    std::map<std::string, std::string> parts;
};

TEST_F(ManPage, DescribesEveryCommandAndEachOfItsFlags)
{
    const auto commands = commandLine(folder);
    ASSERT_GE(commands.size(), 8u) << "spheremap --help lists fewer commands than it has";
    for (const Command& command : commands) {
        EXPECT_TRUE(parts.count("COMMANDS " + command.name)) << command.name << " has no paragraph under COMMANDS";
        EXPECT_TRUE(mentions(parts["SYNOPSIS"], command.name)) << command.name << " is not in the SYNOPSIS";
        const std::string about = aboutCommand(command.name);
        for (const std::string& flag : command.flags)
            EXPECT_TRUE(mentions(about, flag)) << "spheremap " << command.name << " " << flag
                                               << " is not described in its paragraph or its Options part";
    }
}

TEST_F(ManPage, AFlagThatTakesWordsListsThemAll)
{
    for (const SettingKey& row : settingKeys()) {
        if (row.flag.empty() || row.words.empty()) continue;
        // The flag's own paragraph: from its tag to the next.
        std::string paragraph;
        for (const auto& [part, body] : parts) {
            if (part.rfind("OPTIONS", 0) != 0) continue;
            const std::vector<std::string> lines = linesOf(body);
            for (std::size_t i = 0; i + 1 < lines.size(); ++i)
                if (lines[i] == ".TP" && mentions(lines[i + 1], std::string(row.flag)))
                    for (std::size_t j = i + 1; j < lines.size() && lines[j] != ".TP"; ++j) paragraph += lines[j] + "\n";
        }
        ASSERT_FALSE(paragraph.empty()) << row.flag << " has no paragraph under OPTIONS";
        for (const std::string_view word : row.wordList())
            EXPECT_TRUE(mentions(paragraph, std::string(word))) << row.flag << " does not list " << word;
    }
}

TEST_F(ManPage, NamesEveryActionAndEveryControlCommand)
{
    std::istringstream actions(actionNames());
    for (std::string name; std::getline(actions, name, ',');) {
        name.erase(0, name.find_first_not_of(' '));
        EXPECT_TRUE(mentions(parts["ACTIONS"], name)) << "ACTIONS does not name " << name;
    }
    std::istringstream commands(controlCommandList());
    int count = 0;
    for (std::string usage; std::getline(commands, usage, ',');) {
        std::istringstream words(usage);
        std::string name;
        words >> name;
        ++count;
        EXPECT_TRUE(mentions(parts["COMMANDS ctl"], name)) << "ctl's paragraph does not name the command " << name;
    }
    EXPECT_GE(count, 10);
}

}  // namespace
}  // namespace spheremap
