// The display power schedule: windows parsed, the state at a local time, the next
// transition across daylight-saving changes (TZ set to Europe/Berlin), and the ctl
// override and waking press on top of it.
#include <cstdlib>
#include <ctime>

#include <gtest/gtest.h>

#include "errors.hpp"
#include "schedule.hpp"
#include "settings.hpp"

using namespace spheremap;

namespace {

// Sets TZ for one test and puts it back.
class LocalZone {
public:
    explicit LocalZone(const char* zone)
    {
        if (const char* old = std::getenv("TZ")) old_ = old;
        setenv("TZ", zone, 1);
        tzset();
    }
    ~LocalZone()
    {
        if (old_.empty()) unsetenv("TZ");
        else setenv("TZ", old_.c_str(), 1);
        tzset();
    }

private:
    std::string old_;
};

// Seconds since the epoch of a UTC date and time.
std::time_t utc(int year, int month, int day, int hour, int minute, int second = 0)
{
    std::tm t{};
    t.tm_year = year - 1900;
    t.tm_mon = month - 1;
    t.tm_mday = day;
    t.tm_hour = hour;
    t.tm_min = minute;
    t.tm_sec = second;
    return timegm(&t);
}

ScheduleSettings everyDay(DayWindow window)
{
    ScheduleSettings schedule;
    schedule.enabled = true;
    schedule.days.fill(window);
    return schedule;
}

}  // namespace

TEST(Schedule, ParsesWindows)
{
    EXPECT_EQ(parseDayWindow("07:00-22:30"), (DayWindow{7 * 60, 22 * 60 + 30}));
    EXPECT_EQ(parseDayWindow("00:00-24:00"), (DayWindow{0, 24 * 60}));
    EXPECT_EQ(parseDayWindow("on"), (DayWindow{0, 24 * 60}));
    EXPECT_EQ(parseDayWindow("off"), (DayWindow{0, 0}));
    for (const char* bad : {"22:00-07:00", "7:00-22:00", "07:00", "07:60-08:00", "24:01-24:02", "", "07:00-07:00", "ab:cd-ef:gh"})
        EXPECT_FALSE(parseDayWindow(bad)) << bad;
}

TEST(Schedule, StateFollowsLocalTimeAndWeekday)
{
    const LocalZone zone("Europe/Berlin");
    ScheduleSettings schedule = everyDay({7 * 60, 22 * 60});
    schedule.days[0] = {0, 0};  // Sunday: off all day
    // Wednesday 2026-01-14, CET = UTC+1.
    EXPECT_FALSE(scheduledOn(schedule, utc(2026, 1, 14, 5, 59)));  // 06:59 local
    EXPECT_TRUE(scheduledOn(schedule, utc(2026, 1, 14, 6, 0)));    // 07:00
    EXPECT_TRUE(scheduledOn(schedule, utc(2026, 1, 14, 20, 59)));  // 21:59
    EXPECT_FALSE(scheduledOn(schedule, utc(2026, 1, 14, 21, 0)));  // 22:00
    EXPECT_FALSE(scheduledOn(schedule, utc(2026, 1, 18, 12, 0)));  // Sunday noon
    EXPECT_TRUE(scheduledOn(ScheduleSettings{}, utc(2026, 1, 18, 3, 0)));  // no schedule: always on
}

TEST(Schedule, NextTransitionOnAnOrdinaryDay)
{
    const LocalZone zone("Europe/Berlin");
    const ScheduleSettings schedule = everyDay({7 * 60, 22 * 60});
    EXPECT_EQ(nextTransition(schedule, utc(2026, 1, 14, 12, 0, 30)), utc(2026, 1, 14, 21, 0));  // off at 22:00 CET
    EXPECT_EQ(nextTransition(schedule, utc(2026, 1, 14, 21, 0)), utc(2026, 1, 15, 6, 0));       // on at 07:00
    EXPECT_FALSE(nextTransition(everyDay({0, 24 * 60}), utc(2026, 1, 14, 12, 0)));             // never changes
}

// 2026-03-29: at 02:00 CET the clocks go to 03:00 CEST; 02:30 never happens.
TEST(Schedule, SpringForwardIntoTheGapTurnsOnWhenTheClockPassesIt)
{
    const LocalZone zone("Europe/Berlin");
    const ScheduleSettings schedule = everyDay({2 * 60 + 30, 22 * 60});
    const std::time_t saturdayNight = utc(2026, 3, 28, 21, 0);  // 22:00 CET, just off
    EXPECT_FALSE(scheduledOn(schedule, saturdayNight));
    EXPECT_EQ(nextTransition(schedule, saturdayNight), utc(2026, 3, 29, 1, 0));  // 03:00 CEST, not 03:30
    // And that day's off is at 22:00 CEST = 20:00 UTC: an hour earlier in UTC than the day before.
    EXPECT_EQ(nextTransition(schedule, utc(2026, 3, 29, 12, 0)), utc(2026, 3, 29, 20, 0));
}

// 2026-10-25: at 03:00 CEST the clocks go back to 02:00 CET; 02:30 happens twice.
TEST(Schedule, FallBackTurnsOffTheFirstTimeTheClockReadsIt)
{
    const LocalZone zone("Europe/Berlin");
    const ScheduleSettings schedule = everyDay({6 * 60, 24 * 60});  // on 06:00 to midnight
    ScheduleSettings night = schedule;
    night.days.fill({0, 2 * 60 + 30});  // on from midnight to 02:30
    EXPECT_EQ(nextTransition(night, utc(2026, 10, 24, 23, 0)), utc(2026, 10, 25, 0, 30));  // 02:30 CEST
    // Off from 02:30 CEST; the repeated 02:00-02:30 CET reads on again: the clock says so.
    EXPECT_EQ(nextTransition(night, utc(2026, 10, 25, 0, 30)), utc(2026, 10, 25, 1, 0));   // 02:00 CET
    // The morning's 06:00 is CET now: 05:00 UTC, 25 hours after the day before's.
    EXPECT_EQ(nextTransition(schedule, utc(2026, 10, 25, 2, 0)), utc(2026, 10, 25, 5, 0));
    EXPECT_EQ(nextTransition(schedule, utc(2026, 10, 23, 22, 30)), utc(2026, 10, 24, 4, 0));
}

TEST(DisplayPower, ControlOverridesUntilTheNextTransition)
{
    const LocalZone zone("UTC");
    DisplayPower power(everyDay({7 * 60, 22 * 60}));
    const double noon = double(utc(2026, 1, 14, 12, 0));
    EXPECT_TRUE(power.on(noon));
    EXPECT_EQ(power.reason(noon), "schedule");
    power.set(false, noon);
    EXPECT_FALSE(power.on(noon + 1));
    EXPECT_EQ(power.reason(noon + 1), "ctl");
    EXPECT_EQ(power.nextChange(noon + 1), double(utc(2026, 1, 14, 22, 0)));
    // The schedule's off at 22:00 ends the override; its on at 07:00 turns the screen on.
    EXPECT_FALSE(power.on(double(utc(2026, 1, 14, 23, 0))));
    EXPECT_EQ(power.reason(double(utc(2026, 1, 14, 23, 0))), "schedule");
    EXPECT_TRUE(power.on(double(utc(2026, 1, 15, 7, 0))));

    DisplayPower always;  // no schedule: the override holds
    always.set(false, noon);
    EXPECT_FALSE(always.on(noon + 86400.0 * 30));
    EXPECT_FALSE(always.nextChange(noon));
    always.set(true, noon);
    EXPECT_TRUE(always.on(noon + 1));
}

TEST(DisplayPower, APressWakesADarkScreenForWakeMinutes)
{
    const LocalZone zone("UTC");
    ScheduleSettings schedule = everyDay({7 * 60, 22 * 60});
    schedule.wakeMinutes = 5;
    DisplayPower power(schedule);
    const double night = double(utc(2026, 1, 14, 23, 0));
    EXPECT_FALSE(power.on(night));
    EXPECT_TRUE(power.press(night));  // woke it: the press does nothing else
    EXPECT_TRUE(power.on(night + 299));
    EXPECT_EQ(power.reason(night + 1), "wake");
    EXPECT_FALSE(power.press(night + 200));  // awake: a press is a press, and keeps it awake
    EXPECT_TRUE(power.on(night + 480));
    EXPECT_FALSE(power.on(night + 501));
    EXPECT_EQ(power.nextChange(night + 201), night + 500);
    EXPECT_FALSE(power.press(double(utc(2026, 1, 14, 12, 0))));  // lit by the schedule: nothing to wake

    ScheduleSettings noWake = schedule;
    noWake.wakeMinutes = 0;
    DisplayPower dark(noWake);
    EXPECT_FALSE(dark.press(night));
    EXPECT_FALSE(dark.on(night + 1));
}

TEST(ScheduleSettings, ReadFromTheFile)
{
    Settings settings;
    loadSettingsText("[schedule]\nevery_day = \"07:00-22:00\"\nsunday = \"off\"\nsaturday = \"on\"\nwake_minutes = 10\n"
                     "[control]\nsocket = \"/run/x/control\"\n",
                     "/etc/spheremap.toml", settings);
    EXPECT_TRUE(settings.schedule.enabled);
    EXPECT_EQ(settings.schedule.days[0], (DayWindow{0, 0}));
    EXPECT_EQ(settings.schedule.days[3], (DayWindow{7 * 60, 22 * 60}));
    EXPECT_EQ(settings.schedule.days[6], (DayWindow{0, 24 * 60}));
    EXPECT_EQ(settings.schedule.wakeMinutes, 10.0);
    EXPECT_EQ(settings.controlSocket, "/run/x/control");
    Settings none;
    loadSettingsText("", "/etc/spheremap.toml", none);
    EXPECT_FALSE(none.schedule.enabled);
    Settings allOn;  // every day on all day: no schedule
    loadSettingsText("[schedule]\nevery_day = \"on\"\nwake_minutes = 5\n", "/etc/spheremap.toml", allOn);
    EXPECT_FALSE(allOn.schedule.enabled);
    EXPECT_EQ(allOn.schedule.wakeMinutes, 5.0);

    Settings bad;
    const auto mistakes = loadSettingsText("[schedule]\nmonday = \"22:00-07:00\"\n", "/etc/spheremap.toml", bad);
    ASSERT_EQ(mistakes.size(), 1u) << "an off before the on was taken";
    EXPECT_EQ(mistakes[0].what.rfind("/etc/spheremap.toml:2: schedule.monday: expected", 0), 0u) << mistakes[0].line();
    EXPECT_FALSE(bad.schedule.enabled) << "the bad day keeps its default (on all day)";
}
