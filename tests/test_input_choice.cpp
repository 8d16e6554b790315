// Opening the sources the keymap and [touch] need: one that fails is reported in one line
// and the others still open, so the show keeps its other buttons.
#include <filesystem>

#include <gtest/gtest.h>

#include "inputs.hpp"
#include "settings.hpp"
#include "skip.hpp"

using namespace spheremap;

TEST(InputChoice, AFailingSourceIsReportedAndTheOthersStillOpen)
{
    if (std::filesystem::exists("/dev/gpiochip0")) SPHEREMAP_SKIP("this machine has a gpiochip0: the missing-chip case cannot be made");
    Settings settings;
    ButtonConfig gpio;
    gpio.input = "gpio:17";
    gpio.press = Action::NextEnvironment;
    ButtonConfig key;
    key.input = "KEY_D";
    key.press = Action::ToggleRoughness;
    settings.input.buttons = {gpio, key};
    settings.touch.enabled = false;  // the buttons' sources alone
    std::vector<std::string> lines;
    const Warn keep = [&](const std::string& line) { lines.push_back(line); };
    const auto sources = openInputSources(settings, {keep, keep});
    ASSERT_EQ(sources.size(), 1u);  // evdev, waiting for a device; GPIO failed
    EXPECT_EQ(sources[0]->name().rfind("evdev", 0), 0u) << sources[0]->name();
    ASSERT_FALSE(lines.empty());
    bool reported = false;
    for (const auto& line : lines) {
        EXPECT_EQ(line.find('\n'), std::string::npos) << line;
        reported = reported || (line.find("gpiochip0") != std::string::npos && line.find("GPIO buttons are off") != std::string::npos);
    }
    EXPECT_TRUE(reported) << "no one-line report of the missing GPIO chip";
}

TEST(InputChoice, AKeymapEntryThatIsNoInputNameIsReportedAndTheOthersStillOpen)
{
    Settings settings;
    ButtonConfig nonsense;
    nonsense.input = "button-e";  // a keymap made in code: the settings reader would have left it out
    nonsense.press = Action::NextEnvironment;
    ButtonConfig key;
    key.input = "KEY_D";
    key.press = Action::ToggleRoughness;
    settings.input.buttons = {nonsense, key};
    settings.touch.enabled = false;
    std::vector<std::string> problems, waiting;
    const auto sources = openInputSources(settings, {[&](const std::string& line) { problems.push_back(line); },
                                                     [&](const std::string& line) { waiting.push_back(line); }});
    ASSERT_EQ(sources.size(), 1u);
    EXPECT_EQ(sources[0]->name().rfind("evdev", 0), 0u) << sources[0]->name();
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("'button-e'"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("that button is off"), std::string::npos) << problems[0];
}

// Touch panels are read unless [touch] says not; a named one not there yet is a wait, not a
// problem.
TEST(InputChoice, TouchPanelsAreWaitedForUnlessTouchIsOff)
{
    Settings settings;
    settings.input.buttons = {};
    settings.touch.devices = {"spheremap no such panel"};
    std::vector<std::string> problems, waiting;
    const InputReports reports{[&](const std::string& line) { problems.push_back(line); },
                               [&](const std::string& line) { waiting.push_back(line); }};
    auto sources = openInputSources(settings, reports);
    ASSERT_EQ(sources.size(), 1u);
    EXPECT_EQ(sources[0]->name(), "touch");
    EXPECT_TRUE(problems.empty()) << problems.front();
    EXPECT_EQ(waiting, std::vector<std::string>{"touch: no touch panel 'spheremap no such panel' yet; waiting for one to be plugged in"});

    // Looked for by capability (the default): no panel is a notice of the journal's, not a
    // wait for `check` to warn of; a panel is news. Either way, neither report hears of it.
    waiting.clear();
    settings.touch.devices = {};
    sources = openInputSources(settings, reports);
    ASSERT_EQ(sources.size(), 1u);
    EXPECT_TRUE(waiting.empty()) << waiting.front();
    EXPECT_TRUE(problems.empty()) << problems.front();

    settings.touch.enabled = false;
    EXPECT_TRUE(openInputSources(settings, reports).empty());
}
