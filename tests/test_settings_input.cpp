// The keymap and input settings: [[buttons]], [gpio], [evdev], [input], [kms], rotation.
#include <gtest/gtest.h>

#include "errors.hpp"
#include "settings.hpp"

using namespace spheremap;

namespace {

Settings load(const std::string& text)
{
    Settings settings;
    loadSettingsText(text, "/etc/kiosk.toml", settings);
    return settings;
}

std::string errorFor(const std::string& text)
{
    try {
        load(text);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST(InputSettings, DefaultKeymapIsTheSeedsKeys)
{
    const Settings settings;
    ASSERT_EQ(settings.input.buttons.size(), 4u);
    EXPECT_EQ(settings.input.buttons[0].input, "KEY_E");
    EXPECT_EQ(settings.input.buttons[0].press, Action::NextEnvironment);
    EXPECT_EQ(settings.input.buttons[1].input, "KEY_D");
    EXPECT_EQ(settings.input.buttons[1].press, Action::ToggleRoughness);
    EXPECT_EQ(settings.input.buttons[2].input, "tty:e");
    EXPECT_EQ(settings.input.buttons[0].debounce, 0.0);  // evdev keys come debounced
    EXPECT_EQ(settings.input.buttons[2].debounce, 0.0);  // terminals do not bounce
    EXPECT_EQ(settings.input.attractAfter, 0.0);         // attract mode off by default
}

TEST(InputSettings, ButtonsReplaceTheDefaults)
{
    const Settings settings = load(R"(
[[buttons]]
input = "gpio:17"
press = "next-environment"
hold = "PreviousEnvironment"
hold_time = 1.5
repeat = 0.5
debounce = 0.03

[[buttons]]
input = "KEY_SPACE"
press = "Screenshot"

[gpio]
chip = "pinctrl-bcm2711"
active_low = false
bias = "pull-down"

[evdev]
devices = ["/dev/input/event3", "My Keypad"]
grab = true

[input]
attract_after = 60
attract_interval = 5
)");
    ASSERT_EQ(settings.input.buttons.size(), 2u);
    const ButtonConfig& gpio = settings.input.buttons[0];
    EXPECT_EQ(gpio.input, "gpio:17");
    EXPECT_EQ(gpio.press, Action::NextEnvironment);
    EXPECT_EQ(gpio.hold, Action::PreviousEnvironment);
    EXPECT_DOUBLE_EQ(gpio.holdTime, 1.5);
    EXPECT_DOUBLE_EQ(gpio.repeat, 0.5);
    EXPECT_DOUBLE_EQ(gpio.debounce, 0.03);
    EXPECT_EQ(settings.input.buttons[1].press, Action::Screenshot);
    EXPECT_EQ(settings.input.buttons[1].debounce, 0.0);  // evdev keys come debounced
    EXPECT_FALSE(settings.input.buttons[1].hold);
    EXPECT_EQ(settings.input.gpioChip, "pinctrl-bcm2711");
    EXPECT_FALSE(settings.input.gpioActiveLow);
    EXPECT_EQ(settings.input.gpioBias, "pull-down");
    EXPECT_EQ(settings.input.evdevDevices, (std::vector<std::string>{"/dev/input/event3", "My Keypad"}));
    EXPECT_TRUE(settings.input.evdevGrab);
    EXPECT_DOUBLE_EQ(settings.input.attractAfter, 60.0);
    EXPECT_DOUBLE_EQ(settings.input.attractInterval, 5.0);
}

TEST(InputSettings, KmsAndRotation)
{
    const Settings settings = load("rotation = 270\n[kms]\ncard = \"vc4\"\nconnector = \"HDMI-A-2\"\nmode = \"1280x720@60\"\nsamples = 0\nstats_interval = 10\n");
    EXPECT_EQ(settings.rotation, 270);
    EXPECT_EQ(settings.kms.card, "vc4");
    EXPECT_EQ(settings.kms.connector, "HDMI-A-2");
    EXPECT_EQ(settings.kms.mode, "1280x720@60");
    EXPECT_EQ(settings.kms.samples, 0);
    EXPECT_DOUBLE_EQ(settings.kms.statsInterval, 10.0);
}

TEST(InputSettings, MistakesNameTheLineAndKey)
{
    EXPECT_EQ(errorFor("[[buttons]]\ninput = \"E\"\npress = \"NextEnvironment\"\n"),
              "/etc/kiosk.toml:2: buttons[0].input: expected KEY_... (evdev), gpio:LINE or tty:KEY, got 'E'");
    EXPECT_EQ(errorFor("[[buttons]]\ninput = \"KEY_E\"\npress = \"Explode\"\n"),
              "/etc/kiosk.toml:3: buttons[0].press: unknown action 'Explode' (choose NextEnvironment, PreviousEnvironment, "
              "ToggleRoughness, PauseRotation, Screenshot, Reload)");
    EXPECT_EQ(errorFor("[[buttons]]\ninput = \"KEY_E\"\n"), "/etc/kiosk.toml:1: buttons[0].press: missing (give press, hold or both)");
    EXPECT_EQ(errorFor("[[buttons]]\ninput = \"KEY_E\"\npress = \"Screenshot\"\nrepeat = 0.001\n"),
              "/etc/kiosk.toml:4: buttons[0].repeat: expected 0 (no repeat) or at least 0.01 seconds");
    // The key's own line, also in a later table of the array.
    EXPECT_EQ(errorFor("[[buttons]]\ninput = \"KEY_E\"\npress = \"Screenshot\"\n\n[[buttons]]\npress = \"Screenshot\"\ninput = \"F\"\n"),
              "/etc/kiosk.toml:7: buttons[1].input: expected KEY_... (evdev), gpio:LINE or tty:KEY, got 'F'");
    EXPECT_EQ(errorFor("[gpio]\nbias = \"strong\"\n"), "/etc/kiosk.toml:2: gpio.bias: expected one of pull-up, pull-down, none, as-is, got 'strong'");
    EXPECT_EQ(errorFor("[evdev]\ndevices = \"event3\"\n"), "/etc/kiosk.toml:2: evdev.devices: expected an array of strings");
    EXPECT_EQ(errorFor("rotation = 45\n"), "/etc/kiosk.toml:1: rotation: expected 0, 90, 180 or 270, got 45");
    EXPECT_EQ(errorFor("[kms]\nconector = \"HDMI-A-1\"\n").rfind("/etc/kiosk.toml:2: kms.conector: unknown key", 0), 0u);
}
