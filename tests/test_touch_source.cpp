// Touch panels: TouchPanel on made-up events (every machine), and the touch source through
// /dev/uinput where the machine has it (else skipped; vm_kms runs them in its guest). The
// same down / move / up sequences go through both, for each kind of panel: protocol B
// (slots), protocol A (through libmtdev) and single touch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>

#include <sys/stat.h>

#include "input_sources.hpp"
#include "inputs.hpp"
#include "skip.hpp"
#include "touch_panels.hpp"
#include "touch_panel.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

// --- the panels and what they are played ----------------------------------------------

using Write = std::function<void(unsigned type, unsigned code, int value)>;

void report(const Write& write) { write(EV_SYN, SYN_REPORT, 0); }

void slot(const Write& write, int s, std::initializer_list<std::pair<unsigned, int>> values)
{
    write(EV_ABS, ABS_MT_SLOT, s);
    for (const auto& [code, value] : values) write(EV_ABS, code, value);
}

// Two fingers down, one moved, one widened into a palm and lifted, one dragged off the
// panel's edge, a palm by tool type, all lifted: eight reports.
void playSlots(const Write& write)
{
    slot(write, 0, {{ABS_MT_TRACKING_ID, 5}, {ABS_MT_POSITION_X, 600}, {ABS_MT_POSITION_Y, 250}, {ABS_MT_TOUCH_MAJOR, 80}});
    report(write);
    slot(write, 1, {{ABS_MT_TRACKING_ID, 6}, {ABS_MT_POSITION_X, 1600}, {ABS_MT_POSITION_Y, 750}, {ABS_MT_TOUCH_MAJOR, 80}});
    report(write);
    slot(write, 0, {{ABS_MT_POSITION_X, 1100}, {ABS_MT_POSITION_Y, 500}});
    report(write);
    slot(write, 1, {{ABS_MT_TOUCH_MAJOR, 300}});  // 30 mm
    report(write);
    slot(write, 1, {{ABS_MT_TRACKING_ID, -1}});
    report(write);
    slot(write, 0, {{ABS_MT_POSITION_X, 3000}, {ABS_MT_POSITION_Y, -20}});  // past the range: clamped
    report(write);
    slot(write, 1, {{ABS_MT_TRACKING_ID, 7}, {ABS_MT_POSITION_X, 100}, {ABS_MT_POSITION_Y, 0}, {ABS_MT_TOUCH_MAJOR, 50},
                    {ABS_MT_TOOL_TYPE, MT_TOOL_PALM}});
    report(write);
    slot(write, 0, {{ABS_MT_TRACKING_ID, -1}});
    slot(write, 1, {{ABS_MT_TRACKING_ID, -1}});
    report(write);
}

const std::vector<std::string> kSlotsSketch = {
    "a(0.25,0.25)",
    "a(0.25,0.25) b(0.75,0.75)",
    "a(0.50,0.50) b(0.75,0.75)",
    "a(0.50,0.50) b(0.75,0.75)palm",
    "a(0.50,0.50)",
    "a(1.00,0.00)",
    "a(1.00,0.00) c(0.00,0.00)palm",
    "",
};

// Protocol A sends every contact at every report, in any order; mtdev keeps their ids.
void playTypeA(const Write& write)
{
    const auto contact = [&](int x, int y, int major) {
        write(EV_ABS, ABS_MT_POSITION_X, x);
        write(EV_ABS, ABS_MT_POSITION_Y, y);
        write(EV_ABS, ABS_MT_TOUCH_MAJOR, major);
        write(EV_SYN, SYN_MT_REPORT, 0);
    };
    write(EV_KEY, BTN_TOUCH, 1);
    contact(250, 250, 80);
    report(write);
    contact(260, 250, 80);
    contact(750, 750, 80);
    report(write);
    contact(750, 760, 300);  // the second first, and a palm now
    contact(270, 250, 80);
    report(write);
    contact(280, 250, 80);
    report(write);
    write(EV_KEY, BTN_TOUCH, 0);
    write(EV_SYN, SYN_MT_REPORT, 0);
    report(write);
}

const std::vector<std::string> kTypeASketch = {
    "a(0.25,0.25)", "a(0.26,0.25) b(0.75,0.75)", "a(0.27,0.25) b(0.75,0.76)palm", "a(0.28,0.25)", "",
};

void playSingleTouch(const Write& write)
{
    write(EV_ABS, ABS_X, 1000);
    write(EV_ABS, ABS_Y, 300);
    write(EV_KEY, BTN_TOUCH, 1);
    report(write);
    write(EV_ABS, ABS_X, 3000);
    report(write);
    write(EV_KEY, BTN_TOUCH, 0);
    report(write);
}

const std::vector<std::string> kSingleTouchSketch = {"a(0.25,0.10)", "a(0.75,0.10)", ""};

// Frames as text: ids as letters in the order they first appear (a stable id keeps its
// letter; a new contact gets a new one), fractions to two places, "palm" where flagged.
std::vector<std::string> sketch(const std::vector<TouchFrame>& frames)
{
    std::vector<int> seen;
    std::vector<std::string> out;
    for (const TouchFrame& frame : frames) {
        std::string line;
        for (int i = 0; i < frame.count; ++i) {
            const TouchContact& c = frame.contacts[size_t(i)];
            auto at = std::find(seen.begin(), seen.end(), c.id);
            if (at == seen.end()) at = seen.insert(seen.end(), c.id);
            char text[64];
            std::snprintf(text, sizeof text, "%s%c(%.2f,%.2f)%s", i ? " " : "", char('a' + (at - seen.begin())), c.at.x, c.at.y, c.palm ? "palm" : "");
            line += text;
        }
        out.push_back(line);
    }
    return out;
}

// --- TouchPanel on made-up events --------------------------------------------------------

using Description = std::unique_ptr<libevdev, decltype(&libevdev_free)>;

Description own(libevdev* dev) { return Description(dev, &libevdev_free); }

// Feeds a panel events stamped 100.5 s (CLOCK_MONOTONIC, as the kernel would), at now = 7.
struct Feed {
    TouchPanel& panel;
    InputEvents events;
    bool resync = false;
    void operator()(unsigned type, unsigned code, int value)
    {
        input_event ev{};
        ev.input_event_sec = 100;
        ev.input_event_usec = 500000;
        ev.type = uint16_t(type);
        ev.code = uint16_t(code);
        ev.value = value;
        panel.event(ev, resync, 7.0, events);
    }
};

std::unique_ptr<TouchPanel> described(libevdev* dev, PanelOrientation orientation = {})
{
    const Description description = own(dev);
    std::string why;
    auto panel = TouchPanel::describe(description.get(), orientation, true, why);
    EXPECT_NE(panel, nullptr) << why;
    return panel;
}

}  // namespace

TEST(TouchPanel, EachAxisMapsFromItsOwnRangeClampedThenSwappedThenInverted)
{
    const PanelAxis x{100, 2100}, y{-500, 500};
    const auto at = [&](int px, int py, PanelOrientation o = {}) { return panelFraction(px, py, x, y, o); };
    EXPECT_EQ(at(100, -500), glm::vec2(0.0f, 0.0f));
    EXPECT_EQ(at(2100, 500), glm::vec2(1.0f, 1.0f));
    EXPECT_EQ(at(600, 0), glm::vec2(0.25f, 0.5f));
    EXPECT_EQ(at(-4000, 9000), glm::vec2(0.0f, 1.0f));  // past either end: clamped
    EXPECT_EQ(at(600, 250, {true, false, false}), glm::vec2(0.75f, 0.25f));
    EXPECT_EQ(at(600, 250, {false, true, false}), glm::vec2(0.75f, 0.75f));
    EXPECT_EQ(at(600, 250, {false, false, true}), glm::vec2(0.25f, 0.25f));
    // Swapped first: invertX turns what was the panel's Y.
    EXPECT_EQ(at(600, 250, {true, true, false}), glm::vec2(0.25f, 0.25f));
    const PanelAxis wide{-2147483647, 2147483647};  // no overflow at the ends of int
    EXPECT_FLOAT_EQ(panelFraction(0, 2147483647, wide, wide, {}).x, 0.5f);
    EXPECT_FLOAT_EQ(panelFraction(0, 2147483647, wide, wide, {}).y, 1.0f);
}

TEST(TouchPanel, TellsTheThreeProtocolsApart)
{
    EXPECT_EQ(described(slotsPanel("b"))->protocol(), TouchPanel::Protocol::Slots);
    EXPECT_EQ(described(slotsPanel("b"))->description(), "multitouch, 10 slots");
    EXPECT_EQ(described(typeAPanel("a"))->protocol(), TouchPanel::Protocol::TypeA);
    EXPECT_EQ(described(singleTouchPanel("s"))->protocol(), TouchPanel::Protocol::SingleTouch);
}

TEST(TouchPanel, AbsurdRangesAndMissingAxesAreRefused)
{
    std::string why;
    Description flat = own(slotsPanel("flat", axis(5, 5)));
    EXPECT_EQ(TouchPanel::describe(flat.get(), {}, true, why), nullptr);
    EXPECT_EQ(why, "its X axis runs from 5 to 5");
    Description backwards = own(describePanel("backwards", {{ABS_X, axis(0, 100)}, {ABS_Y, axis(10, 3)}}, true));
    EXPECT_EQ(TouchPanel::describe(backwards.get(), {}, true, why), nullptr);
    EXPECT_EQ(why, "its Y axis runs from 10 to 3");
    Description keysOnly = own(describePanel("keys", {}, true));
    EXPECT_EQ(TouchPanel::describe(keysOnly.get(), {}, true, why), nullptr);
    EXPECT_NE(why.find("neither ABS_MT_POSITION_X/Y nor ABS_X/ABS_Y with BTN_TOUCH"), std::string::npos) << why;
}

TEST(TouchPanel, ProtocolBFramesAtEveryReport)
{
    auto panel = described(slotsPanel("b"));
    Feed feed{*panel, {}};
    playSlots(std::ref(feed));
    EXPECT_EQ(sketch(feed.events.touches), kSlotsSketch);
    ASSERT_EQ(feed.events.touches.size(), kSlotsSketch.size());
    const TouchFrame& first = feed.events.touches[0];
    EXPECT_EQ(first.contacts[0].id, 5);  // the panel's tracking id
    EXPECT_EQ(first.time, 7.0);
    EXPECT_EQ(first.kernelTime, 100.5);
}

TEST(TouchPanel, ProtocolAThroughMtdevKeepsIdsWhateverTheOrder)
{
    auto panel = described(typeAPanel("a"));
    Feed feed{*panel, {}};
    playTypeA(std::ref(feed));
    EXPECT_EQ(sketch(feed.events.touches), kTypeASketch);
}

TEST(TouchPanel, SingleTouchIsOneContactWhileBtnTouchIsDown)
{
    auto panel = described(singleTouchPanel("s"));
    Feed feed{*panel, {}};
    playSingleTouch(std::ref(feed));
    EXPECT_EQ(sketch(feed.events.touches), kSingleTouchSketch);
    ASSERT_FALSE(feed.events.touches.empty());
    EXPECT_EQ(feed.events.touches[0].contacts[0].id, 0);
}

TEST(TouchPanel, WidthIsAPalmOnlyWhereTheAxisHasAResolution)
{
    // TOUCH_MAJOR without a resolution: its units say nothing of millimetres.
    auto panel = described(describePanel("no resolution", {{ABS_MT_SLOT, axis(0, 1)}, {ABS_MT_TRACKING_ID, axis(0, 65535)},
                                                            {ABS_MT_POSITION_X, axis(0, 100)}, {ABS_MT_POSITION_Y, axis(0, 100)},
                                                            {ABS_MT_TOUCH_MAJOR, axis(0, 1000)}},
                                         false));
    Feed feed{*panel, {}};
    slot(std::ref(feed), 0, {{ABS_MT_TRACKING_ID, 1}, {ABS_MT_TOUCH_MAJOR, 1000}});
    report(std::ref(feed));
    ASSERT_EQ(feed.events.touches.size(), 1u);
    EXPECT_FALSE(feed.events.touches[0].contacts[0].palm);
}

TEST(TouchPanel, GoneMidDragEndsWithAnEmptyFrameOnce)
{
    auto panel = described(slotsPanel("b"));
    Feed feed{*panel, {}};
    slot(std::ref(feed), 0, {{ABS_MT_TRACKING_ID, 5}, {ABS_MT_POSITION_X, 600}});
    report(std::ref(feed));
    panel->ending(9.0, feed.events);
    ASSERT_EQ(feed.events.touches.size(), 2u);
    EXPECT_EQ(feed.events.touches[1].count, 0);
    EXPECT_EQ(feed.events.touches[1].time, 9.0);
    panel->ending(9.5, feed.events);  // nothing down any more: nothing to end
    EXPECT_EQ(feed.events.touches.size(), 2u);
}

TEST(TouchPanel, ProtocolAResyncEndsContactsLiftedMeanwhile)
{
    auto panel = described(typeAPanel("a"));
    Feed feed{*panel, {}};
    feed(EV_KEY, BTN_TOUCH, 1);
    feed(EV_ABS, ABS_MT_POSITION_X, 500);
    feed(EV_ABS, ABS_MT_POSITION_Y, 500);
    feed(EV_ABS, ABS_MT_TOUCH_MAJOR, 50);
    feed(EV_SYN, SYN_MT_REPORT, 0);
    report(std::ref(feed));
    // libevdev's replay after SYN_DROPPED: still touching, then lifted.
    feed.resync = true;
    report(std::ref(feed));
    feed(EV_KEY, BTN_TOUCH, 0);
    report(std::ref(feed));
    EXPECT_EQ(sketch(feed.events.touches), (std::vector<std::string>{"a(0.50,0.50)", "a(0.50,0.50)", ""}));
}

// --- the source -------------------------------------------------------------------------

namespace {

#define NEED_UINPUT()      \
    if (!haveUinput()) SPHEREMAP_SKIP_COVERED("no /dev/uinput on this machine", "vm_kms (it runs these tests in its VM, which has uinput)")

Write to(UinputDevice& device)
{
    return [&device](unsigned type, unsigned code, int value) { device.write(type, code, value); };
}

// A source for the panel called `name` alone (whatever else the machine has), every line
// it says in `log`.
std::unique_ptr<InputSource> sourceFor(const std::string& name, Log& log, PanelOrientation o = {})
{
    return openTouchSource({{name}, o.swapAxes, o.invertX, o.invertY, log.warn(), log.warn()}, log.warn());
}

// Pumps until the source reads the panel called `name`; whether it did.
bool reads(InputSource& source, Log& log, const std::string& name, std::vector<TouchFrame>& frames)
{
    pump(source, frames, 5.0, [&] { return log.count("reading touch panel \"" + name + "\"") > 0; });
    return log.count("reading touch panel \"" + name + "\"") == 1;
}

// A panel plugged in, and a source for it alone.
struct ReadPanel {
    ReadPanel(const std::string& what, const std::function<libevdev*(const std::string&)>& describe, PanelOrientation o = {})
        : name(uniqueName(what)), panel(describe(name)), source(sourceFor(name, log, o))
    {
    }
    // Whether the panel was made and the source has started reading it (pumped until then).
    ::testing::AssertionResult ready()
    {
        if (panel.error() != 0) return ::testing::AssertionFailure() << "uinput: " << std::strerror(-panel.error());
        if (!reads(*source, log, name, frames)) return ::testing::AssertionFailure() << "not read:\n" << log.all();
        return ::testing::AssertionSuccess();
    }
    // Plays a sequence and reads back as many frames as it has reports (and nothing more).
    std::vector<TouchFrame> played(const std::function<void(const Write&)>& play, size_t reports)
    {
        frames.clear();
        play(to(panel));
        pump(*source, frames, 5.0, [&] { return frames.size() >= reports; });
        pump(*source, frames, 0.2);
        return frames;
    }

    const std::string name;
    UinputDevice panel;
    Log log;
    std::unique_ptr<InputSource> source;
    std::vector<TouchFrame> frames;
};

}  // namespace

TEST(TouchSource, WaitsForAPanelWithOneNoticeAndNoProblem)
{
    Log problems, waiting;
    const std::string name = "spheremap no such panel";
    auto source = openTouchSource({{name}, false, false, false, waiting.warn(), {}}, problems.warn());
    ASSERT_NE(source, nullptr);
    EXPECT_EQ(source->name(), "touch");
    EXPECT_EQ(waiting.lines, std::vector<std::string>{"touch: no touch panel '" + name + "' yet; waiting for one to be plugged in"});
    EXPECT_TRUE(problems.lines.empty()) << problems.all();
    const std::vector<int> fds = source->pollFds();
    ASSERT_EQ(fds.size(), 1u);
    EXPECT_TRUE(isInotify(fds[0]));
    InputEvents events;
    source->handleReadable(fds[0], 0.0, events);  // nothing queued: must not block or say anything
    EXPECT_TRUE(events.touches.empty());
    EXPECT_TRUE(problems.lines.empty()) << problems.all();

    // By capability on a machine with no panel: the same notice, nothing scarier.
    Log anyWaiting, anyProblems, anyNews;
    auto any = openTouchSource({{}, false, false, false, anyWaiting.warn(), anyNews.warn()}, anyProblems.warn());
    if (anyNews.count("reading touch panel") == 0) {
        EXPECT_EQ(anyWaiting.lines, std::vector<std::string>{"touch: no touch panel yet; waiting for one to be plugged in"});
    }
    EXPECT_TRUE(anyProblems.lines.empty()) << anyProblems.all();
}

TEST(TouchSource, HotplugDownMoveUpThroughProtocolB)
{
    NEED_UINPUT();
    const std::string name = uniqueName("panel B");
    Log log;
    auto source = sourceFor(name, log);
    EXPECT_EQ(log.count("waiting for one"), 1) << log.all();
    UinputDevice panel(slotsPanel(name));  // plugged in after the source started: hotplug
    ASSERT_EQ(panel.error(), 0) << std::strerror(-panel.error());
    std::vector<TouchFrame> frames;
    ASSERT_TRUE(reads(*source, log, name, frames)) << log.all();
    EXPECT_EQ(log.count("touch: reading touch panel \"" + name + "\" (" + panel.node() + "): multitouch, 10 slots"), 1) << log.all();
    EXPECT_EQ(source->pollFds().size(), 2u);

    const double before = seconds();
    playSlots(to(panel));
    pump(*source, frames, 5.0, [&] { return frames.size() >= kSlotsSketch.size(); });
    pump(*source, frames, 0.2);
    const double after = seconds();
    EXPECT_EQ(sketch(frames), kSlotsSketch);
    ASSERT_FALSE(frames.empty());
    EXPECT_EQ(frames[0].contacts[0].id, 5);
    for (const TouchFrame& frame : frames) {  // the loop's clock, and the kernel's CLOCK_MONOTONIC stamp
        EXPECT_GE(frame.time, before);
        EXPECT_LE(frame.time, after);
        EXPECT_GE(frame.kernelTime, before - 0.001);
        EXPECT_LE(frame.kernelTime, frame.time + 0.001);
    }
    EXPECT_EQ(log.lines.size(), 2u) << log.all();  // waiting, reading: nothing else
}

TEST(TouchSource, UnpluggedMidDragEndsTheGestureAndIsDropped)
{
    NEED_UINPUT();
    ReadPanel read("pulled panel", [](const std::string& name) { return slotsPanel(name); });
    ASSERT_TRUE(read.ready());
    const auto drag = [](const Write& write) {
        slot(write, 0, {{ABS_MT_TRACKING_ID, 9}, {ABS_MT_POSITION_X, 600}});
        report(write);
        slot(write, 0, {{ABS_MT_POSITION_X, 700}});
        report(write);
    };
    std::vector<TouchFrame> frames = read.played(drag, 2);
    ASSERT_EQ(frames.size(), 2u);
    read.panel.unplug();
    pump(*read.source, frames, 5.0, [&] { return read.source->pollFds().size() == 1; });
    pump(*read.source, frames, 0.2);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_EQ(frames[2].count, 0);  // the drag ends, as if lifted
    EXPECT_EQ(read.source->pollFds().size(), 1u);
    EXPECT_EQ(read.log.count("touch: \"" + read.name + "\" (/dev/input/event"), 1) << read.log.all();
    EXPECT_EQ(read.log.count("was unplugged"), 1) << read.log.all();
}

TEST(TouchSource, ProtocolAThroughMtdev)
{
    NEED_UINPUT();
    ReadPanel read("panel A", typeAPanel);
    ASSERT_TRUE(read.ready());
    EXPECT_EQ(read.log.count("multitouch protocol A, through libmtdev"), 1) << read.log.all();
    EXPECT_EQ(sketch(read.played(playTypeA, kTypeASketch.size())), kTypeASketch);
}

TEST(TouchSource, SingleTouchSwappedAndInverted)
{
    NEED_UINPUT();
    ReadPanel read("resistive panel", singleTouchPanel, {true, false, true});
    ASSERT_TRUE(read.ready());
    EXPECT_EQ(read.log.count("single touch"), 1) << read.log.all();
    // (0.25, 0.10) swapped is (0.10, 0.25), inverted in Y (0.10, 0.75).
    EXPECT_EQ(sketch(read.played(playSingleTouch, kSingleTouchSketch.size())),
              (std::vector<std::string>{"a(0.10,0.75)", "a(0.10,0.25)", ""}));
}

TEST(TouchSource, PicksPanelsByCapabilityNotTouchpads)
{
    NEED_UINPUT();
    const std::string name = uniqueName("screen"), pad = uniqueName("touchpad");
    UinputDevice panel(slotsPanel(name));
    UinputDevice touchpad(describePanel(pad, {{ABS_MT_SLOT, axis(0, 4)}, {ABS_MT_TRACKING_ID, axis(0, 65535)}, {ABS_MT_POSITION_X, axis(0, 100)},
                                              {ABS_MT_POSITION_Y, axis(0, 100)}},
                                        true, false));  // the same axes, but not on a screen
    ASSERT_EQ(panel.error(), 0);
    ASSERT_EQ(touchpad.error(), 0);
    Log log;
    auto source = openTouchSource({{}, false, false, false, log.warn(), log.warn()}, log.warn());
    std::vector<TouchFrame> frames;
    // The nodes may still be settling when it scans: a late one arrives by hotplug.
    ASSERT_TRUE(reads(*source, log, name, frames)) << log.all();
    pump(*source, frames, 0.3);
    EXPECT_EQ(log.count(pad), 0) << log.all();
}

TEST(TouchSource, AbsurdRangesAreRefusedInOneLine)
{
    NEED_UINPUT();
    ReadPanel read("flat panel", [](const std::string& name) { return slotsPanel(name, axis(5, 5)); });
    ASSERT_EQ(read.panel.error(), 0) << std::strerror(-read.panel.error());
    const std::string line = "touch: \"" + read.name + "\" (" + read.panel.node() + "): its X axis runs from 5 to 5; not used as a touch panel (";
    pump(*read.source, read.frames, 5.0, [&] { return read.log.count(line) > 0; });
    pump(*read.source, read.frames, 0.3);  // said once, not again at each inotify event
    EXPECT_EQ(read.log.count(line), 1) << read.log.all();
    EXPECT_EQ(read.log.count("evtest"), 1) << read.log.all();
    EXPECT_EQ(read.source->pollFds().size(), 1u);
}

// Far more than evdev's buffer for this panel (1024 events) without reading: the kernel
// drops events and says SYN_DROPPED. The finger stays down throughout, ending at 1100.
constexpr int kFloodMoves = 5000;

void flood(const Write& write)
{
    slot(write, 0, {{ABS_MT_TRACKING_ID, 5}, {ABS_MT_POSITION_X, 600}});
    report(write);
    for (int i = 0; i < kFloodMoves; ++i) {
        slot(write, 0, {{ABS_MT_POSITION_X, i % 2 ? 1600 : 600}});
        report(write);
    }
    slot(write, 0, {{ABS_MT_POSITION_X, 1100}});
    report(write);
}

TEST(TouchSource, ResyncsAfterAFlood)
{
    NEED_UINPUT();
    ReadPanel read("flooded panel", [](const std::string& name) { return slotsPanel(name); });
    ASSERT_TRUE(read.ready());
    flood(to(read.panel));
    std::vector<TouchFrame>& frames = read.frames;
    pump(*read.source, frames, 3.0, [&] { return !frames.empty() && frames.back().count == 1 && frames.back().contacts[0].at.x == 0.5f; });
    pump(*read.source, frames, 0.3);
    ASSERT_FALSE(frames.empty());
    EXPECT_LT(frames.size(), size_t(kFloodMoves)) << "no events were dropped: the test did not overflow the buffer";
    for (const TouchFrame& frame : frames) {
        ASSERT_EQ(frame.count, 1);
        EXPECT_EQ(frame.contacts[0].id, 5);
    }
    EXPECT_EQ(frames.back().contacts[0].at.x, 0.5f);
    const auto lift = [](const Write& write) {
        slot(write, 0, {{ABS_MT_TRACKING_ID, -1}});
        report(write);
    };
    EXPECT_EQ(sketch(read.played(lift, 1)), std::vector<std::string>{""});
    EXPECT_EQ(read.source->pollFds().size(), 2u) << read.log.all();
}

TEST(TouchSource, NoPermissionSaysWhichGroup)
{
    NEED_UINPUT();
    if (geteuid() != 0) SPHEREMAP_SKIP("needs root, to try as an unprivileged user");
    UinputDevice panel(slotsPanel(uniqueName("locked panel")));
    ASSERT_EQ(panel.error(), 0);
    ASSERT_EQ(chmod(panel.node().c_str(), 0600), 0);  // root's alone
    const std::string said = asNobody([] {
        Log log;
        auto source = openTouchSource({}, log.warn());
        return log.all();
    });
    EXPECT_NE(said.find("touch: no permission to read"), std::string::npos) << said;
    EXPECT_NE(said.find(panel.node()), std::string::npos) << said;
    EXPECT_NE(said.find("'input' group"), std::string::npos) << said;
}
