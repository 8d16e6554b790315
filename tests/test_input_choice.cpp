// Opening the sources the keymap needs: one that fails is reported in one line and the
// others still open, so the show keeps its other buttons.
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
