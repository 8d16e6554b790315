// The button state machine (stabilisation debounce, hold, repeat) on synthetic timelines.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "buttons.hpp"

namespace spheremap {
namespace {

constexpr double kDebounce = 0.020;
constexpr double kJustBefore = 1e-9;

ButtonConfig plain(std::string input, Action press, double debounce = kDebounce)
{
    ButtonConfig c;
    c.input = std::move(input);
    c.press = press;
    c.debounce = debounce;
    return c;
}

ButtonConfig withHold(std::string input, std::optional<Action> press, Action hold, double repeat = 0.0)
{
    ButtonConfig c;
    c.input = std::move(input);
    c.press = press;
    c.hold = hold;
    c.debounce = kDebounce;
    c.holdTime = 1.0;
    c.repeat = repeat;
    return c;
}

void press(Buttons& b, const std::string& input, double t) { b.edge({input, true, t}); }
void release(Buttons& b, const std::string& input, double t) { b.edge({input, false, t}); }

using Actions = std::vector<Action>;

// Advancing to just before `at` gives nothing, and to `at` gives `expected`: the actions
// fire at that moment, not earlier and not later.
testing::AssertionResult firesAt(Buttons& b, double at, const Actions& expected)
{
    if (const Actions early = b.advance(at - kJustBefore); !early.empty())
        return testing::AssertionFailure() << early.size() << " action(s) before " << at;
    if (const Actions got = b.advance(at); got != expected)
        return testing::AssertionFailure() << got.size() << " action(s) at " << at << ", expected "
                                           << expected.size();
    return testing::AssertionSuccess();
}

// A bounce burst of `count` edges over `span` seconds from `start`, ending on `level`.
// Gaps widen as the contact settles, as on a scope; all stay below the debounce time.
// Levels alternate back from the last edge, so with an even count the first edge repeats
// the current level, which must change nothing. Returns the time of the last edge.
double bounce(Buttons& b, const std::string& input, bool level, int count, double start, double span)
{
    double t = start;
    for (int i = 0; i < count; ++i) {
        const double f = double(i) / double(count - 1);
        t = start + span * f * f;
        const bool l = ((count - 1 - i) % 2 == 0) ? level : !level;
        b.edge({input, l, t});
        EXPECT_TRUE(b.advance(t).empty()) << "edge " << i << " at " << t;  // the loop advances as edges come
    }
    return t;
}

// --- Clean edges ------------------------------------------------------------------------

TEST(Buttons, ACleanPressFiresAtPressPlusDebounce)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment)});
    press(b, "KEY_E", 1.0);
    EXPECT_TRUE(firesAt(b, 1.0 + kDebounce, {Action::NextEnvironment}));
    release(b, "KEY_E", 1.5);
    EXPECT_TRUE(b.advance(3.0).empty());  // a release of a plain button fires nothing
    EXPECT_FALSE(b.nextDeadline());
}

TEST(Buttons, AGlitchShorterThanDebounceGivesNothing)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment)});
    press(b, "KEY_E", 1.0);
    release(b, "KEY_E", 1.0 + kDebounce - 0.001);
    EXPECT_TRUE(b.advance(5.0).empty());
    EXPECT_FALSE(b.lastPress());
    EXPECT_FALSE(b.nextDeadline());
}

TEST(Buttons, AReleaseGlitchDuringAHoldNeitherEndsItNorPressesAgain)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment), withHold("KEY_D", Action::ToggleRoughness, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    press(b, "KEY_D", 0.0);
    EXPECT_EQ(b.advance(0.5), (Actions{Action::NextEnvironment}));
    release(b, "KEY_E", 0.5);
    release(b, "KEY_D", 0.5);
    press(b, "KEY_E", 0.51);
    press(b, "KEY_D", 0.51);
    EXPECT_TRUE(firesAt(b, 0.0 + kDebounce + 1.0, {Action::Screenshot}));
    EXPECT_DOUBLE_EQ(*b.lastPress(), 0.0 + kDebounce);
}

TEST(Buttons, AnEdgeForAnUnknownInputIsIgnored)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment)});
    EXPECT_TRUE(b.knows("KEY_E"));
    EXPECT_FALSE(b.knows("KEY_D"));
    EXPECT_FALSE(b.knows("gpio:17"));
    press(b, "KEY_D", 1.0);
    press(b, "gpio:17", 1.0);
    EXPECT_FALSE(b.nextDeadline());
    EXPECT_TRUE(b.advance(5.0).empty());
    EXPECT_FALSE(b.lastPress());
}

// --- Bounce bursts ----------------------------------------------------------------------

// (edges in the burst, its length in seconds)
class BounceBurst : public testing::TestWithParam<std::tuple<int, double>> {};

TEST_P(BounceBurst, OnPressGivesOneActionDebounceAfterTheLastBounce)
{
    const auto [count, span] = GetParam();
    Buttons b({plain("gpio:17", Action::NextEnvironment)});
    const double last = bounce(b, "gpio:17", true, count, 2.0, span);
    ASSERT_TRUE(b.nextDeadline());
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), last + kDebounce);
    EXPECT_TRUE(firesAt(b, last + kDebounce, {Action::NextEnvironment}));
    EXPECT_DOUBLE_EQ(*b.lastPress(), last + kDebounce);
    EXPECT_TRUE(b.advance(10.0).empty());
}

TEST_P(BounceBurst, OnReleaseOfAPlainButtonGivesNoFalsePress)
{
    const auto [count, span] = GetParam();
    Buttons b({plain("gpio:17", Action::NextEnvironment)});
    press(b, "gpio:17", 0.0);
    EXPECT_EQ(b.advance(3.0), (Actions{Action::NextEnvironment}));  // a long hold, then let go
    const double last = bounce(b, "gpio:17", false, count, 3.0, span);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), last + kDebounce);
    EXPECT_TRUE(b.advance(10.0).empty());
    EXPECT_DOUBLE_EQ(*b.lastPress(), 0.0 + kDebounce);
}

TEST_P(BounceBurst, OnReleaseOfAShortPressWithAHoldActionGivesOnePressAtTheRelease)
{
    const auto [count, span] = GetParam();
    Buttons b({withHold("gpio:17", Action::NextEnvironment, Action::Screenshot)});
    const double pressed = bounce(b, "gpio:17", true, count, 1.0, span);
    EXPECT_TRUE(b.advance(1.3).empty());  // nothing at the press: it may become a hold
    const double last = bounce(b, "gpio:17", false, count, 1.3, span);
    EXPECT_TRUE(firesAt(b, last + kDebounce, {Action::NextEnvironment}));
    EXPECT_TRUE(b.advance(10.0).empty());
    EXPECT_DOUBLE_EQ(*b.lastPress(), pressed + kDebounce);
}

INSTANTIATE_TEST_SUITE_P(Buttons, BounceBurst,
                         testing::Combine(testing::Values(3, 10, 30), testing::Values(0.001, 0.005, 0.020)),
                         [](const testing::TestParamInfo<BounceBurst::ParamType>& info) {
                             return std::to_string(std::get<0>(info.param)) + "edges_" +
                                    std::to_string(int(std::lround(std::get<1>(info.param) * 1000))) + "ms";
                         });

// --- Hold and repeat --------------------------------------------------------------------

TEST(Buttons, ALongHoldFiresTheHoldOnceAndNothingOnRelease)
{
    Buttons b({withHold("KEY_E", Action::NextEnvironment, Action::PauseRotation)});
    press(b, "KEY_E", 1.0);
    const double pressedAt = 1.0 + kDebounce;
    EXPECT_TRUE(b.advance(pressedAt).empty());
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), pressedAt + 1.0);
    EXPECT_TRUE(firesAt(b, pressedAt + 1.0, {Action::PauseRotation}));
    EXPECT_FALSE(b.nextDeadline());  // no repeat: nothing more while held
    EXPECT_TRUE(b.advance(5.0).empty());
    release(b, "KEY_E", 5.0);
    EXPECT_TRUE(b.advance(10.0).empty());
}

TEST(Buttons, AHoldWithRepeatFiresAtHoldTimeAndEveryRepeatWhileHeld)
{
    const double repeat = 0.25;
    Buttons b({withHold("KEY_E", std::nullopt, Action::NextEnvironment, repeat)});
    press(b, "KEY_E", 0.0);
    EXPECT_TRUE(b.advance(0.0 + kDebounce).empty());  // stable, and no press action
    const double holdAt = 0.0 + kDebounce + 1.0;
    for (int i = 0; i < 5; ++i) {
        const double at = holdAt + i * repeat;
        ASSERT_TRUE(b.nextDeadline());
        EXPECT_NEAR(*b.nextDeadline(), at, 1e-12) << "repeat " << i;
        // nextDeadline is the exact time advance() acts on, so advancing to it fires once.
        EXPECT_TRUE(b.advance(*b.nextDeadline() - kJustBefore).empty()) << "repeat " << i;
        EXPECT_EQ(b.advance(*b.nextDeadline()), (Actions{Action::NextEnvironment})) << "repeat " << i;
    }
    // A late call catches up with every repeat that fell due meanwhile.
    EXPECT_EQ(b.advance(holdAt + 7 * repeat + 0.1).size(), 3u);
    release(b, "KEY_E", holdAt + 7 * repeat + 0.1);
    EXPECT_TRUE(b.advance(20.0).empty());
    EXPECT_FALSE(b.nextDeadline());
}

TEST(Buttons, AReleaseThatStabilisesExactlyAtHoldTimeIsAHold)
{
    // Binary-exact times, so the release and the hold fall on the same instant.
    ButtonConfig c = withHold("KEY_E", Action::NextEnvironment, Action::Screenshot);
    c.debounce = 0.0625;
    Buttons b({c});
    press(b, "KEY_E", 0.0);
    release(b, "KEY_E", 1.0);  // stable at 1.0625 = pressedAt + holdTime: held for holdTime
    EXPECT_TRUE(firesAt(b, 1.0625, {Action::Screenshot}));
    EXPECT_TRUE(b.advance(5.0).empty());
}

TEST(Buttons, APressAfterAHoldStartsAfresh)
{
    Buttons b({withHold("KEY_E", Action::NextEnvironment, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    EXPECT_EQ(b.advance(2.0), (Actions{Action::Screenshot}));
    release(b, "KEY_E", 2.0);
    press(b, "KEY_E", 3.0);  // a short press: the press action, at its release
    release(b, "KEY_E", 3.2);
    EXPECT_TRUE(firesAt(b, 3.2 + kDebounce, {Action::NextEnvironment}));
    press(b, "KEY_E", 4.0);  // a second long hold: the hold again
    EXPECT_TRUE(firesAt(b, 4.0 + kDebounce + 1.0, {Action::Screenshot}));
}

TEST(Buttons, AShortPressOnAButtonWithAHoldActionFiresThePressOnRelease)
{
    Buttons b({withHold("KEY_E", Action::NextEnvironment, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    EXPECT_TRUE(b.advance(0.5).empty());
    release(b, "KEY_E", 0.5);
    EXPECT_TRUE(firesAt(b, 0.5 + kDebounce, {Action::NextEnvironment}));
    EXPECT_TRUE(b.advance(5.0).empty());  // the hold timer ended with the press
    EXPECT_FALSE(b.nextDeadline());
}

TEST(Buttons, AShortPressOnAHoldOnlyButtonFiresNothing)
{
    Buttons b({withHold("KEY_E", std::nullopt, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    release(b, "KEY_E", 0.5);
    EXPECT_TRUE(b.advance(5.0).empty());
    EXPECT_DOUBLE_EQ(*b.lastPress(), 0.0 + kDebounce);  // still a press, for attract mode
}

// --- Several buttons, late calls --------------------------------------------------------

TEST(Buttons, TwoButtonsAtOnceGiveBothActionsInTimeOrder)
{
    // Configured E first, but D settles first: the order is time, not the keymap.
    Buttons b({plain("KEY_E", Action::NextEnvironment), plain("KEY_D", Action::ToggleRoughness)});
    press(b, "KEY_E", 0.000);
    press(b, "KEY_D", 0.001);
    release(b, "KEY_E", 0.002);
    press(b, "KEY_E", 0.006);  // E bounces on until 0.010
    release(b, "KEY_E", 0.008);
    press(b, "KEY_E", 0.010);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 0.001 + kDebounce);
    EXPECT_EQ(b.advance(1.0), (Actions{Action::ToggleRoughness, Action::NextEnvironment}));
    EXPECT_DOUBLE_EQ(*b.lastPress(), 0.010 + kDebounce);
}

TEST(Buttons, EdgesFedBeforeALateAdvanceLoseNothing)
{
    // The loop may read several edges before it next advances: each stable level counts.
    Buttons b({plain("KEY_E", Action::NextEnvironment), withHold("KEY_D", Action::ToggleRoughness, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    release(b, "KEY_E", 0.1);
    press(b, "KEY_D", 0.15);
    release(b, "KEY_D", 0.3);
    press(b, "KEY_E", 0.4);
    release(b, "KEY_E", 0.5);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 0.0 + kDebounce);  // E's first press, settled and waiting
    EXPECT_EQ(b.advance(2.0),
              (Actions{Action::NextEnvironment, Action::ToggleRoughness, Action::NextEnvironment}));
}

TEST(Buttons, AnActionSettledByALaterEdgeWaitsForItsTime)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment)});
    press(b, "KEY_E", 0.0);
    release(b, "KEY_E", 5.0);  // settles the press at 0.02 already
    EXPECT_TRUE(firesAt(b, 0.0 + kDebounce, {Action::NextEnvironment}));
}

// --- Debounce 0, autorepeat --------------------------------------------------------------

TEST(Buttons, WithDebounceZeroEveryEdgeCountsAtOnce)
{
    Buttons b({plain("tty:e", Action::NextEnvironment, 0.0)});
    press(b, "tty:e", 1.0);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0);
    EXPECT_TRUE(firesAt(b, 1.0, {Action::NextEnvironment}));
    release(b, "tty:e", 1.001);
    press(b, "tty:e", 1.002);
    release(b, "tty:e", 1.002);  // the same moment still counts twice
    press(b, "tty:e", 1.002);
    EXPECT_EQ(b.advance(1.002), (Actions{Action::NextEnvironment, Action::NextEnvironment}));
    EXPECT_DOUBLE_EQ(*b.lastPress(), 1.002);
}

TEST(Buttons, ARepeatedPressedEdgeChangesNothing)
{
    // evdev autorepeat (value 2) read as "pressed" again must neither act nor restart timers.
    Buttons b({plain("KEY_E", Action::NextEnvironment), withHold("KEY_D", std::nullopt, Action::Screenshot)});
    press(b, "KEY_E", 0.0);
    press(b, "KEY_D", 0.0);
    press(b, "KEY_E", 0.010);  // within the debounce: does not delay the press
    press(b, "KEY_D", 0.010);
    EXPECT_TRUE(firesAt(b, 0.0 + kDebounce, {Action::NextEnvironment}));
    const double holdAt = 0.0 + kDebounce + 1.0;
    int holds = 0;
    for (int i = 0; i < 80; ++i) {  // a 33 ms autorepeat for 2.6 s
        const double t = 0.5 + i * 0.033;
        press(b, "KEY_E", t);
        press(b, "KEY_D", t);
        if (t < holdAt) {
            EXPECT_DOUBLE_EQ(*b.nextDeadline(), holdAt) << t;
        }
        for (const Action a : b.advance(t)) {
            EXPECT_EQ(a, Action::Screenshot) << t;
            EXPECT_GE(t, holdAt);
            EXPECT_LT(t, holdAt + 0.033);  // on the first call due, not restarted by a repeat
            ++holds;
        }
    }
    EXPECT_EQ(holds, 1);
    release(b, "KEY_E", 3.2);
    release(b, "KEY_D", 3.2);
    release(b, "KEY_E", 3.21);  // a repeated release is the same
    EXPECT_TRUE(b.advance(10.0).empty());
    EXPECT_DOUBLE_EQ(*b.lastPress(), 0.0 + kDebounce);
}

// --- nextDeadline, lastPress -------------------------------------------------------------

TEST(Buttons, NextDeadlineFollowsTheDebounceAndHoldTimers)
{
    Buttons b({withHold("KEY_E", Action::NextEnvironment, Action::Screenshot, 0.5),
               plain("KEY_D", Action::ToggleRoughness)});
    EXPECT_FALSE(b.nextDeadline());
    press(b, "KEY_E", 1.0);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce);
    press(b, "KEY_D", 1.005);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce);  // the earliest of both
    EXPECT_TRUE(b.advance(1.0 + kDebounce).empty());
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.005 + kDebounce);
    EXPECT_EQ(b.advance(1.005 + kDebounce), (Actions{Action::ToggleRoughness}));
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce + 1.0);  // E's hold
    release(b, "KEY_D", 1.5);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.5 + kDebounce);
    EXPECT_TRUE(b.advance(1.6).empty());
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce + 1.0);
    EXPECT_EQ(b.advance(2.1), (Actions{Action::Screenshot}));
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce + 1.0 + 0.5);  // its repeat
    release(b, "KEY_E", 2.2);
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 2.2 + kDebounce);  // the repeat still pending, but later
    EXPECT_TRUE(b.advance(2.3).empty());
    EXPECT_FALSE(b.nextDeadline());
}

TEST(Buttons, NextDeadlineIsDueWhileAnEdgeHasSettledAnActionNotYetReturned)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment)});
    press(b, "KEY_E", 1.0);
    release(b, "KEY_E", 2.0);  // the press settled at 1.02 inside edge()
    ASSERT_TRUE(b.nextDeadline());
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 1.0 + kDebounce);
    EXPECT_EQ(b.advance(2.0), (Actions{Action::NextEnvironment}));
    EXPECT_DOUBLE_EQ(*b.nextDeadline(), 2.0 + kDebounce);
}

TEST(Buttons, LastPressIsTheLastStablePressOfAnyButton)
{
    Buttons b({plain("KEY_E", Action::NextEnvironment), withHold("KEY_D", std::nullopt, Action::Screenshot)});
    EXPECT_FALSE(b.lastPress());
    press(b, "KEY_E", 1.0);
    EXPECT_FALSE(b.lastPress());  // not stable yet
    b.advance(1.1);
    EXPECT_DOUBLE_EQ(*b.lastPress(), 1.0 + kDebounce);
    release(b, "KEY_E", 2.0);
    b.advance(2.1);
    EXPECT_DOUBLE_EQ(*b.lastPress(), 1.0 + kDebounce);  // a release is not a press
    press(b, "KEY_D", 3.0);
    b.advance(3.1);
    EXPECT_DOUBLE_EQ(*b.lastPress(), 3.0 + kDebounce);  // any button, actions or not
}

}  // namespace
}  // namespace spheremap

namespace spheremap {
namespace {

TEST(InputName, EachPrefixReadsAsItsKindAndBackAsWritten)
{
    using Kind = InputName::Kind;
    for (const auto& [text, kind, id] : {std::tuple{"KEY_E", Kind::Evdev, "KEY_E"}, std::tuple{"BTN_0", Kind::Evdev, "BTN_0"},
                                         std::tuple{"gpio:17", Kind::Gpio, "17"}, std::tuple{"gpio:GPIO17", Kind::Gpio, "GPIO17"},
                                         std::tuple{"tty:e", Kind::Terminal, "e"}}) {
        const auto name = InputName::parse(text);
        ASSERT_TRUE(name) << text;
        EXPECT_EQ(name->kind, kind) << text;
        EXPECT_EQ(name->id, id) << text;
        EXPECT_EQ(name->text(), text);
    }
}

TEST(InputName, WhatIsNoInputNameIsRefused)
{
    for (const char* text : {"", "E", "KEY_", "gpio:", "tty:", "tty:ab", "GPIO:17", "key_e", "usb:1"})
        EXPECT_FALSE(InputName::parse(text)) << "'" << text << "'";
}

}  // namespace
}  // namespace spheremap
