// The show state machine (actions and the passing of time), action names, and timed
// action scripts.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "image.hpp"
#include "script.hpp"
#include "show.hpp"

namespace spheremap {
namespace {

constexpr Action kAllActions[] = {Action::NextEnvironment, Action::PreviousEnvironment, Action::ToggleRoughness,
                                  Action::PauseRotation, Action::Screenshot, Action::Reload};

ShowState stateWith(int environment, double angle = 0.0)
{
    ShowState s;
    s.environment = environment;
    s.angleDegrees = angle;
    return s;
}

// --- Show -----------------------------------------------------------------------------

TEST(Show, StartsFromTheInitialState)
{
    ShowState initial;
    initial.environment = 2;
    initial.roughness = true;
    initial.angleDegrees = 45.0;
    const Show show(4, 10.0, initial);
    EXPECT_EQ(show.state(), initial);
    EXPECT_EQ(show.environmentCount(), 4);
    EXPECT_EQ(Show(3, 10.0).state(), ShowState{});
}

TEST(Show, NextEnvironmentWrapsAround)
{
    Show show(3, 0.0);
    std::vector<int> seen;
    for (int i = 0; i < 7; ++i) {
        show.apply(Action::NextEnvironment);
        seen.push_back(show.state().environment);
    }
    EXPECT_EQ(seen, (std::vector<int>{1, 2, 0, 1, 2, 0, 1}));
}

TEST(Show, PreviousEnvironmentWrapsTheOtherWay)
{
    Show show(3, 0.0);
    std::vector<int> seen;
    for (int i = 0; i < 7; ++i) {
        show.apply(Action::PreviousEnvironment);
        seen.push_back(show.state().environment);
    }
    EXPECT_EQ(seen, (std::vector<int>{2, 1, 0, 2, 1, 0, 2}));

    Show back(4, 0.0, stateWith(1));
    back.apply(Action::NextEnvironment);
    back.apply(Action::NextEnvironment);
    back.apply(Action::PreviousEnvironment);
    EXPECT_EQ(back.state().environment, 2);
}

TEST(Show, OneEnvironmentStaysPut)
{
    Show show(1, 0.0);
    show.apply(Action::NextEnvironment);
    EXPECT_EQ(show.state().environment, 0);
    show.apply(Action::PreviousEnvironment);
    EXPECT_EQ(show.state().environment, 0);
}

TEST(Show, ToggleRoughnessToggles)
{
    Show show(2, 0.0);
    EXPECT_FALSE(show.state().roughness);
    show.apply(Action::ToggleRoughness);
    EXPECT_TRUE(show.state().roughness);
    show.apply(Action::ToggleRoughness);
    EXPECT_FALSE(show.state().roughness);
    // Nothing else moves.
    EXPECT_EQ(show.state().environment, 0);
    EXPECT_FALSE(show.state().paused);
}

TEST(Show, PauseRotationStopsAdvanceAndResumes)
{
    Show show(1, 90.0);
    show.advance(0.5);
    EXPECT_DOUBLE_EQ(show.state().angleDegrees, 45.0);
    show.apply(Action::PauseRotation);
    EXPECT_TRUE(show.state().paused);
    show.advance(1.0);
    show.advance(10.0);
    EXPECT_DOUBLE_EQ(show.state().angleDegrees, 45.0);
    show.apply(Action::PauseRotation);
    EXPECT_FALSE(show.state().paused);
    show.advance(0.5);
    EXPECT_DOUBLE_EQ(show.state().angleDegrees, 90.0);
}

TEST(Show, ScreenshotChangesNothing)
{
    Show show(3, 10.0, stateWith(1, 12.0));
    const ShowState before = show.state();
    show.apply(Action::Screenshot);
    EXPECT_EQ(show.state(), before);
}

TEST(Show, AdvanceAccumulatesDegrees)
{
    Show show(1, 20.0);
    for (int i = 0; i < 60; ++i) show.advance(1.0 / 60.0);
    EXPECT_NEAR(show.state().angleDegrees, 20.0, 1e-9);
    show.advance(2.5);
    EXPECT_NEAR(show.state().angleDegrees, 70.0, 1e-9);

    // No time, or time running backwards, turns nothing.
    show.advance(0.0);
    show.advance(-3.0);
    EXPECT_NEAR(show.state().angleDegrees, 70.0, 1e-9);

    Show still(1, 0.0, stateWith(0, 33.0));
    still.advance(100.0);
    EXPECT_DOUBLE_EQ(still.state().angleDegrees, 33.0);
}

TEST(Show, AngleStaysInZeroTo360)
{
    Show show(1, 100.0);
    show.advance(3.7);  // 370 degrees
    EXPECT_NEAR(show.state().angleDegrees, 10.0, 1e-9);
    show.advance(3.6);  // 360 more: a whole turn lands on 10 again
    EXPECT_NEAR(show.state().angleDegrees, 10.0, 1e-9);

    // 200 days of running, a day per step: still in range and still precise.
    Show kiosk(1, 20.0);
    for (int day = 0; day < 200; ++day) kiosk.advance(86400.0);  // 200 days: 3.456e8 degrees, 960000 turns
    EXPECT_GE(kiosk.state().angleDegrees, 0.0);
    EXPECT_LT(kiosk.state().angleDegrees, 360.0);
    EXPECT_NEAR(std::remainder(kiosk.state().angleDegrees, 360.0), 0.0, 1e-6);
    kiosk.advance(0.5);
    EXPECT_NEAR(kiosk.state().angleDegrees, 10.0, 1e-6);

    for (double speed : {7.3, -7.3, 359.9, -359.9, 1e6, -1e6}) {
        Show s(1, speed);
        for (int i = 0; i < 1000; ++i) {
            s.advance(1.0 / 60.0);
            ASSERT_GE(s.state().angleDegrees, 0.0) << speed << " step " << i;
            ASSERT_LT(s.state().angleDegrees, 360.0) << speed << " step " << i;
        }
    }
}

TEST(Show, NegativeSpeedTurnsBackwards)
{
    Show show(1, -30.0);
    show.advance(1.0);
    EXPECT_NEAR(show.state().angleDegrees, 330.0, 1e-9);
    show.advance(11.0);  // 330 more back: lands on 0
    EXPECT_NEAR(show.state().angleDegrees, 0.0, 1e-9);
    show.advance(0.5);
    EXPECT_NEAR(show.state().angleDegrees, 345.0, 1e-9);

    Show far(1, -400.0);
    far.advance(1.0);
    EXPECT_NEAR(far.state().angleDegrees, 320.0, 1e-9);
}

TEST(Show, TinyBackwardStepFromZeroStaysBelow360)
{
    // -1e-15 + 360 rounds to exactly 360.0 in double: it must come back as 0, not 360.
    Show show(1, -1.0);
    show.advance(1e-15);
    EXPECT_GE(show.state().angleDegrees, 0.0);
    EXPECT_LT(show.state().angleDegrees, 360.0);
    EXPECT_NEAR(std::fmod(show.state().angleDegrees + 1.0, 360.0), 1.0, 1e-9);
}

TEST(Show, EnvironmentCountClampsToAtLeastOne)
{
    EXPECT_EQ(Show(0, 0.0).environmentCount(), 1);
    EXPECT_EQ(Show(-5, 0.0).environmentCount(), 1);
    EXPECT_EQ(Show(1, 0.0).environmentCount(), 1);
    EXPECT_EQ(Show(6, 0.0).environmentCount(), 6);

    Show none(0, 0.0, stateWith(3));
    EXPECT_EQ(none.state().environment, 0);
    none.apply(Action::NextEnvironment);
    EXPECT_EQ(none.state().environment, 0);
    none.apply(Action::PreviousEnvironment);
    EXPECT_EQ(none.state().environment, 0);
}

TEST(Show, InitialEnvironmentIsClamped)
{
    EXPECT_EQ(Show(4, 0.0, stateWith(9)).state().environment, 3);
    EXPECT_EQ(Show(4, 0.0, stateWith(4)).state().environment, 3);
    EXPECT_EQ(Show(4, 0.0, stateWith(-2)).state().environment, 0);
    EXPECT_EQ(Show(4, 0.0, stateWith(3)).state().environment, 3);

    // From the clamped one, switching works as usual.
    Show show(4, 0.0, stateWith(-2));
    show.apply(Action::PreviousEnvironment);
    EXPECT_EQ(show.state().environment, 3);
}

// --- action names ---------------------------------------------------------------------

TEST(Actions, ParseAcceptsEverySpelling)
{
    EXPECT_EQ(parseAction("NextEnvironment"), Action::NextEnvironment);
    EXPECT_EQ(parseAction("next-environment"), Action::NextEnvironment);
    EXPECT_EQ(parseAction("next_environment"), Action::NextEnvironment);
    EXPECT_EQ(parseAction("previous-environment"), Action::PreviousEnvironment);
    EXPECT_EQ(parseAction("toggle_roughness"), Action::ToggleRoughness);
    EXPECT_EQ(parseAction("pause-rotation"), Action::PauseRotation);
    EXPECT_EQ(parseAction("screenshot"), Action::Screenshot);
}

TEST(Actions, ParseRejectsOthers)
{
    for (const char* name : {"Next", "", "-", "NextEnvironments", "Environment", "next environment", "Next1Environment",
                             "Toggle", "Pause"})
        EXPECT_EQ(parseAction(name), std::nullopt) << "'" << name << "'";
}

TEST(Actions, NamesRoundTrip)
{
    std::string joined;
    for (Action a : kAllActions) {
        const std::string_view name = actionName(a);
        EXPECT_NE(name, "?");
        EXPECT_EQ(parseAction(name), a) << name;
        joined += (joined.empty() ? "" : ", ") + std::string(name);
    }
    EXPECT_EQ(actionName(Action::NextEnvironment), "NextEnvironment");
    EXPECT_EQ(actionName(Action::Screenshot), "Screenshot");
    EXPECT_EQ(actionNames(), joined);
    EXPECT_EQ(actionNames(), "NextEnvironment, PreviousEnvironment, ToggleRoughness, PauseRotation, Screenshot, Reload");
}

// --- scripts --------------------------------------------------------------------------

std::vector<std::pair<long, Action>> flat(const std::vector<ScriptedAction>& script)
{
    std::vector<std::pair<long, Action>> out;
    for (const auto& s : script) out.emplace_back(s.frame, s.action);
    return out;
}

using Steps = std::vector<std::pair<long, Action>>;

TEST(Script, CommaSeparatedAndSeparateElementsReadTheSame)
{
    const Steps expected{{10, Action::NextEnvironment}, {20, Action::ToggleRoughness}};
    EXPECT_EQ(flat(parseScript({"10:NextEnvironment,20:ToggleRoughness"}, 60.0).actions), expected);
    EXPECT_EQ(flat(parseScript({"10:NextEnvironment", "20:ToggleRoughness"}, 60.0).actions), expected);
    EXPECT_TRUE(parseScript({}, 60.0).empty());
    EXPECT_TRUE(parseScript({"", " , ,"}, 60.0).empty());
    EXPECT_EQ(flat(parseScript({"10:NextEnvironment,", ",20:ToggleRoughness"}, 60.0).actions), expected);
}

TEST(Script, SecondsBecomeFrames)
{
    EXPECT_EQ(flat(parseScript({"0.5s:ToggleRoughness"}, 60.0).actions), (Steps{{30, Action::ToggleRoughness}}));
    EXPECT_EQ(flat(parseScript({"1.5s:next-environment"}, 24.0).actions), (Steps{{36, Action::NextEnvironment}}));
    EXPECT_EQ(flat(parseScript({"2s:Screenshot"}, 30.0).actions), (Steps{{60, Action::Screenshot}}));
    EXPECT_EQ(flat(parseScript({"0s:Screenshot"}, 30.0).actions), (Steps{{0, Action::Screenshot}}));
    // Rounded to the nearest frame.
    EXPECT_EQ(flat(parseScript({"0.01s:PauseRotation"}, 60.0).actions), (Steps{{1, Action::PauseRotation}}));
    EXPECT_EQ(flat(parseScript({"0.1s:PauseRotation"}, 24.0).actions), (Steps{{2, Action::PauseRotation}}));
}

TEST(Script, SortedByFrameStableForEqualFrames)
{
    EXPECT_EQ(flat(parseScript({"20:ToggleRoughness,5:PauseRotation,5:NextEnvironment", "0:Screenshot,5:Screenshot"},
                               60.0)
                       .actions),
              (Steps{{0, Action::Screenshot},
                     {5, Action::PauseRotation},
                     {5, Action::NextEnvironment},
                     {5, Action::Screenshot},
                     {20, Action::ToggleRoughness}}));

    // Enough entries that an unstable sort would reorder equal frames: frames 2, 1, 0, 2,
    // 1, 0, ... with the actions cycling, so each frame's actions come out in input order.
    std::vector<std::string> entries;
    Steps expected;
    for (int frame = 0; frame < 3; ++frame)
        for (int i = 0; i < 60; ++i)
            if ((2 - i % 3) == frame) expected.emplace_back(frame, kAllActions[i % 5]);
    for (int i = 0; i < 60; ++i)
        entries.push_back(std::to_string(2 - i % 3) + ":" + std::string(actionName(kAllActions[i % 5])));
    EXPECT_EQ(flat(parseScript(entries, 60.0).actions), expected);

    // Seconds and frames that land on the same frame keep their input order too.
    EXPECT_EQ(flat(parseScript({"1s:ToggleRoughness,60:NextEnvironment,0.5s:Screenshot"}, 60.0).actions),
              (Steps{{30, Action::Screenshot}, {60, Action::ToggleRoughness}, {60, Action::NextEnvironment}}));
}

TEST(Script, SpacesAreIgnored)
{
    EXPECT_EQ(flat(parseScript({" 10 : next-environment ,\t20:toggle_roughness ", " 0.5 s : Pause Rotation"}, 60.0).actions),
              (Steps{{10, Action::NextEnvironment}, {20, Action::ToggleRoughness}, {30, Action::PauseRotation}}));
}

// The message of the InputError parseScript throws (fails the test when none).
std::string scriptError(const std::vector<std::string>& entries, double fps = 60.0)
{
    try {
        parseScript(entries, fps);
    } catch (const InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no InputError for '" << (entries.empty() ? "" : entries[0]) << "'";
    return {};
}

bool startsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }
bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(ScriptErrors, MissingColon)
{
    const std::string e = scriptError({"10NextEnvironment"});
    EXPECT_TRUE(startsWith(e, "script entry '10NextEnvironment': expected FRAME:ACTION")) << e;
    // The bad one is named even after good ones in the same element.
    const std::string later = scriptError({"10:NextEnvironment,oops"});
    EXPECT_TRUE(startsWith(later, "script entry 'oops': ")) << later;
}

TEST(ScriptErrors, NegativeFrame)
{
    const std::string e = scriptError({"-5:NextEnvironment"});
    EXPECT_EQ(e, "script entry '-5:NextEnvironment': '-5' is not a frame number or a time like 1.5s");
    EXPECT_TRUE(startsWith(scriptError({"-0.5s:NextEnvironment"}), "script entry '-0.5s:NextEnvironment': '-0.5s' is not"));
}

TEST(ScriptErrors, FractionalFrameWithoutSeconds)
{
    const std::string e = scriptError({"1.5:ToggleRoughness"});
    EXPECT_EQ(e, "script entry '1.5:ToggleRoughness': a frame number must be whole (or add s for seconds)");
}

TEST(ScriptErrors, NotANumber)
{
    for (const char* entry : {":NextEnvironment", "s:NextEnvironment", "abc:NextEnvironment", "10x:NextEnvironment",
                              "1.5ss:NextEnvironment", "+3:NextEnvironment"}) {
        const std::string e = scriptError({entry});
        EXPECT_TRUE(startsWith(e, "script entry '" + std::string(entry) + "': ")) << e;
        EXPECT_TRUE(contains(e, "is not a frame number")) << e;
    }
}

TEST(ScriptErrors, FramesThatAreNotFiniteOrTooLate)
{
    // from_chars reads these as numbers; none is a frame (and casting them to long is undefined).
    for (const char* entry : {"inf:NextEnvironment", "infs:NextEnvironment", "nan:NextEnvironment",
                              "nans:NextEnvironment", "1e300:NextEnvironment", "1e300s:NextEnvironment"}) {
        const std::string e = scriptError({entry});
        EXPECT_TRUE(startsWith(e, "script entry '" + std::string(entry) + "': ")) << e;
    }
    // Late but representable is fine.
    EXPECT_EQ(flat(parseScript({"1e6:Screenshot"}, 60.0).actions), (Steps{{1000000, Action::Screenshot}}));
}

TEST(ScriptErrors, UnknownActionListsTheActions)
{
    const std::string e = scriptError({"10:Next"});
    EXPECT_TRUE(startsWith(e, "script entry '10:Next': unknown action or touch (choose one of " + actionNames() + "; or tap X Y"))
        << e;
    EXPECT_TRUE(contains(e, "NextEnvironment, PreviousEnvironment, ToggleRoughness, PauseRotation, Screenshot"));
    EXPECT_TRUE(startsWith(scriptError({"10:"}), "script entry '10:': unknown action"));
    EXPECT_TRUE(startsWith(scriptError({"10:NextEnvironment:"}), "script entry '10:NextEnvironment:': unknown action"));
}

TEST(ScriptErrors, MessagesAreOneLine)
{
    for (const char* entry : {"10NextEnvironment", "-5:NextEnvironment", "1.5:ToggleRoughness", "10:Next"})
        EXPECT_EQ(scriptError({entry}).find('\n'), std::string::npos) << entry;
}

TEST(Show, SelectAndStill)
{
    Show show(4, 20.0);
    show.select(2);
    EXPECT_EQ(show.state().environment, 2);
    show.select(9);  // clamped
    EXPECT_EQ(show.state().environment, 3);
    EXPECT_FALSE(show.still());
    show.apply(Action::PauseRotation);
    EXPECT_TRUE(show.still());
    EXPECT_TRUE(Show(4, 0.0).still());
    show.apply(Action::Reload);  // the loop's to carry out: the show is unchanged
    EXPECT_EQ(show.state().environment, 3);
}

}  // namespace
}  // namespace spheremap
