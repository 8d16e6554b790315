// The input sources against what this machine has: always the error paths, the terminal
// through a pty, and evdev's waiting; evdev through /dev/uinput and GPIO through the
// kernel's gpio-sim only where those exist (else skipped, saying why).
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>

#include <dirent.h>
#include <fcntl.h>
#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <poll.h>
#include <pty.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gpiod.h>

#include "input_sources.hpp"
#include "inputs.hpp"
#include "skip.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

std::string messageOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

// --- evdev without devices ---------------------------------------------------------------

TEST(EvdevSource, KeyNamesAreChecked)
{
    Log log;
    EXPECT_NE(openEvdevSource({}, {"KEY_E", "BTN_0"}, log.warn()), nullptr);
    const std::string message = messageOf([&] { openEvdevSource({}, {"KEY_E", "KEY_NOPE"}, log.warn()); });
    EXPECT_NE(message.find("'KEY_NOPE'"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
    EXPECT_EQ(openEvdevSource({}, {}, log.warn()), nullptr);
}

TEST(EvdevSource, WaitsForADeviceWhenNoneHasTheKeys)
{
    // No real device has this button: the source starts with no device on any machine.
    Log log;
    auto source = openEvdevSource({}, {"BTN_TRIGGER_HAPPY40"}, log.warn());
    ASSERT_NE(source, nullptr);
    const std::vector<int> fds = source->pollFds();
    ASSERT_EQ(fds.size(), 1u);
    EXPECT_TRUE(isInotify(fds[0]));
    EXPECT_EQ(log.count("waiting"), 1) << log.all();
    EXPECT_EQ(log.count("BTN_TRIGGER_HAPPY40"), 1) << log.all();
    InputEvents events;
    source->handleReadable(fds[0], 0.0, events);  // nothing queued: must not block or warn
    EXPECT_TRUE(events.edges.empty());
    EXPECT_EQ(log.lines.size(), 1u) << log.all();
}

TEST(EvdevSource, WaitsForNamedDevices)
{
    Log log;
    auto source = openEvdevSource({{"spheremap no such keypad", "/dev/input/by-id/none-such"}, false}, {"KEY_E"}, log.warn());
    ASSERT_NE(source, nullptr);
    EXPECT_EQ(source->pollFds().size(), 1u);
    ASSERT_EQ(log.count("waiting"), 1) << log.all();
    EXPECT_EQ(log.count("'spheremap no such keypad' or /dev/input/by-id/none-such"), 1) << log.all();
}

// --- GPIO without chips ------------------------------------------------------------------

TEST(GpioSource, MissingChipIsOneLineThatListsTheChips)
{
    Log log;
    const std::string message = messageOf([&] { openGpioSource({"spheremap-no-chip", true, "pull-up"}, {"17"}, log.warn()); });
    ASSERT_FALSE(message.empty());
    EXPECT_EQ(message.find('\n'), std::string::npos);
    EXPECT_NE(message.find("'spheremap-no-chip' not found"), std::string::npos) << message;
    bool chips = false;
    if (DIR* dev = opendir("/dev")) {
        while (const dirent* entry = readdir(dev)) chips = chips || std::string(entry->d_name).starts_with("gpiochip");
        closedir(dev);
    }
    if (chips)
        EXPECT_NE(message.find("chips here: gpiochip"), std::string::npos) << message;
    else
        EXPECT_NE(message.find("there are no GPIO chips under /dev"), std::string::npos) << message;
}

TEST(GpioSource, BadBiasAndNoLines)
{
    Log log;
    const std::string message = messageOf([&] { openGpioSource({"gpiochip0", true, "sideways"}, {"17"}, log.warn()); });
    EXPECT_NE(message.find("'sideways'"), std::string::npos) << message;
    EXPECT_EQ(openGpioSource({"spheremap-no-chip", true, "pull-up"}, {}, log.warn()), nullptr);
}

// --- terminal ----------------------------------------------------------------------------

namespace {

// Puts `fd` on stdin for the test's duration.
class StdinSwap {
public:
    explicit StdinSwap(int fd) : saved_(dup(STDIN_FILENO)) { dup2(fd, STDIN_FILENO); }
    ~StdinSwap()
    {
        dup2(saved_, STDIN_FILENO);
        close(saved_);
    }
    StdinSwap(const StdinSwap&) = delete;
    StdinSwap& operator=(const StdinSwap&) = delete;

private:
    int saved_;
};

}  // namespace

TEST(TerminalSource, NothingWhenStdinIsNotATerminal)
{
    const int null = open("/dev/null", O_RDONLY | O_CLOEXEC);
    ASSERT_GE(null, 0);
    StdinSwap swap(null);
    close(null);
    Log log;
    EXPECT_EQ(openTerminalSource({'e'}, log.warn()), nullptr);
    EXPECT_TRUE(log.lines.empty());
}

TEST(TerminalSource, KeysThroughAPty)
{
    int master = -1, slave = -1;
    if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) SPHEREMAP_SKIP("no pty here (/dev/ptmx, devpts): " << std::strerror(errno));
    termios before{};
    ASSERT_EQ(tcgetattr(slave, &before), 0);
    ASSERT_TRUE(before.c_lflag & ICANON);
    {
        StdinSwap swap(slave);
        Log log;
        auto source = openTerminalSource({'e', 'X', 'a'}, log.warn());
        ASSERT_NE(source, nullptr);
        EXPECT_EQ(source->name(), "terminal");
        termios during{};
        ASSERT_EQ(tcgetattr(STDIN_FILENO, &during), 0);
        EXPECT_FALSE(during.c_lflag & ICANON);
        EXPECT_FALSE(during.c_lflag & ECHO);
        EXPECT_TRUE(during.c_lflag & ISIG);  // Ctrl-C still stops us

        // e and x (typed upper-case) are keys, q is not, and the A of an arrow key's
        // escape sequence is not a press of a.
        const char typed[] = "eXq\033[A";
        ASSERT_EQ(write(master, typed, sizeof typed - 1), ssize_t(sizeof typed - 1));
        std::vector<ButtonEdge> edges;
        pump(*source, edges, 2.0, [&] { return edges.size() >= 4; });
        pump(*source, edges, 0.1);
        ASSERT_EQ(edges.size(), 4u);
        EXPECT_EQ(edges[0].input, "tty:e");
        EXPECT_TRUE(edges[0].pressed);
        EXPECT_EQ(edges[1].input, "tty:e");
        EXPECT_FALSE(edges[1].pressed);
        EXPECT_EQ(edges[0].time, edges[1].time);
        EXPECT_EQ(edges[2].input, "tty:x");
        EXPECT_TRUE(edges[2].pressed);
        EXPECT_EQ(edges[3].input, "tty:x");
        EXPECT_FALSE(edges[3].pressed);

    }
    termios after{};
    ASSERT_EQ(tcgetattr(slave, &after), 0);
    EXPECT_EQ(after.c_lflag, before.c_lflag);
    EXPECT_EQ(after.c_cc[VMIN], before.c_cc[VMIN]);
    close(master);
    close(slave);
}

TEST(TerminalSource, StopsPollingWhenTheTerminalHangsUp)
{
    int master = -1, slave = -1;
    if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) SPHEREMAP_SKIP("no pty here (/dev/ptmx, devpts): " << std::strerror(errno));
    StdinSwap swap(slave);
    Log log;
    auto source = openTerminalSource({'e'}, log.warn());
    ASSERT_NE(source, nullptr);
    close(master);  // poll() now says POLLHUP for ever: the source must stop asking
    std::vector<ButtonEdge> edges;
    pump(*source, edges, 2.0, [&] { return source->pollFds().empty(); });
    EXPECT_TRUE(source->pollFds().empty());
    EXPECT_TRUE(edges.empty());
    EXPECT_EQ(log.count("stdin closed"), 1) << log.all();
    source.reset();  // restoring the modes of a hung-up terminal fails quietly
    close(slave);
}

// --- evdev through uinput ----------------------------------------------------------------

namespace {

libevdev* keypadDescription(const std::string& name, const std::vector<int>& keys)
{
    libevdev* dev = libevdev_new();
    libevdev_set_name(dev, name.c_str());
    libevdev_enable_event_type(dev, EV_KEY);
    for (const int key : keys) libevdev_enable_event_code(dev, EV_KEY, unsigned(key), nullptr);
    return dev;
}

// A virtual keypad: plugged in on construction, unplugged by unplug() or destruction.
class Keypad : public UinputDevice {
public:
    Keypad(const std::string& name, const std::vector<int>& keys) : UinputDevice(keypadDescription(name, keys)) {}
    void key(int code, int value, bool report = true)
    {
        write(EV_KEY, unsigned(code), value);
        if (report) this->report();
    }
};

}  // namespace

TEST(EvdevSource, HotplugPressReleaseRepeatAndUnplugThroughUinput)
{
    if (!haveUinput()) SPHEREMAP_SKIP_COVERED("no /dev/uinput on this machine", "vm_kms (it runs these tests in its VM, which has uinput)");
    const std::string name = uniqueName("keypad");
    Log log;
    auto source = openEvdevSource({{name}, false}, {"KEY_E"}, log.warn());
    ASSERT_NE(source, nullptr);
    EXPECT_EQ(log.count("waiting"), 1) << log.all();

    Keypad keypad(name, {KEY_E});  // plugged in after the source started: hotplug
    ASSERT_EQ(keypad.error(), 0) << std::strerror(-keypad.error());
    std::vector<ButtonEdge> edges;
    pump(*source, edges, 5.0, [&] { return log.count("reading \"" + name + "\"") > 0; });
    ASSERT_EQ(log.count("reading \"" + name + "\""), 1) << log.all();
    EXPECT_EQ(source->pollFds().size(), 2u);

    keypad.key(KEY_E, 1);
    keypad.key(KEY_E, 2);  // autorepeat: not an edge
    keypad.key(KEY_E, 2);
    keypad.key(KEY_E, 0);
    pump(*source, edges, 3.0, [&] { return edges.size() >= 2; });
    pump(*source, edges, 0.2);
    ASSERT_EQ(edges.size(), 2u);
    EXPECT_EQ(edges[0].input, "KEY_E");
    EXPECT_TRUE(edges[0].pressed);
    EXPECT_EQ(edges[1].input, "KEY_E");
    EXPECT_FALSE(edges[1].pressed);

    // Pulled out while held: the key is released, the device dropped, said once.
    edges.clear();
    keypad.key(KEY_E, 1);
    pump(*source, edges, 3.0, [&] { return !edges.empty(); });
    keypad.unplug();
    pump(*source, edges, 5.0, [&] { return source->pollFds().size() == 1; });
    pump(*source, edges, 0.2);
    ASSERT_EQ(edges.size(), 2u);
    EXPECT_TRUE(edges[0].pressed);
    EXPECT_FALSE(edges[1].pressed);
    EXPECT_EQ(source->pollFds().size(), 1u);
    EXPECT_EQ(log.count("was unplugged"), 1) << log.all();
}

TEST(EvdevSource, PicksDevicesByCapabilityHoweverFewKeys)
{
    if (!haveUinput()) SPHEREMAP_SKIP_COVERED("no /dev/uinput on this machine", "vm_kms (it runs these tests in its VM, which has uinput)");
    const std::string one = uniqueName("one button"), other = uniqueName("other");
    Keypad button(one, {BTN_TRIGGER_HAPPY40});  // like gpio-keys: a single key
    Keypad keyboard(other, {KEY_A, KEY_B, KEY_C});
    ASSERT_EQ(button.error(), 0);
    ASSERT_EQ(keyboard.error(), 0);
    Log log;
    std::unique_ptr<InputSource> source;
    // The nodes may still be settling when we scan: a late one arrives by hotplug.
    source = openEvdevSource({}, {"BTN_TRIGGER_HAPPY40"}, log.warn());
    std::vector<ButtonEdge> edges;
    pump(*source, edges, 5.0, [&] { return log.count("reading \"" + one + "\"") > 0; });
    EXPECT_EQ(log.count("reading \"" + one + "\""), 1) << log.all();
    EXPECT_EQ(log.count(other), 0) << log.all();
    button.key(BTN_TRIGGER_HAPPY40, 1);
    button.key(BTN_TRIGGER_HAPPY40, 0);
    pump(*source, edges, 3.0, [&] { return edges.size() >= 2; });
    ASSERT_EQ(edges.size(), 2u);
    EXPECT_EQ(edges[0].input, "BTN_TRIGGER_HAPPY40");
}

TEST(EvdevSource, FollowsALinkInAFolderMadeLater)
{
    if (!haveUinput()) SPHEREMAP_SKIP_COVERED("no /dev/uinput on this machine", "vm_kms (it runs these tests in its VM, which has uinput)");
    const std::string name = uniqueName("linked");
    Keypad keypad(name, {KEY_E});
    ASSERT_EQ(keypad.error(), 0);
    ASSERT_NE(keypad.node(), "");
    char folder[] = "/tmp/spheremap-inputs-XXXXXX";
    ASSERT_NE(mkdtemp(folder), nullptr);
    const std::string top = folder, link = top + "/by-id/deeper/keypad";
    // Like /dev/input/by-id before udev made it: the folder is not there yet, and the
    // node the link will name is already open-and-passed-over by the first scan.
    Log log;
    auto source = openEvdevSource({{link}, false}, {"KEY_E"}, log.warn());
    EXPECT_EQ(log.count("waiting"), 1) << log.all();
    ASSERT_EQ(mkdir((top + "/by-id").c_str(), 0755), 0);
    ASSERT_EQ(mkdir((top + "/by-id/deeper").c_str(), 0755), 0);
    ASSERT_EQ(symlink(keypad.node().c_str(), link.c_str()), 0);
    std::vector<ButtonEdge> edges;
    pump(*source, edges, 5.0, [&] { return source->pollFds().size() == 2; });
    EXPECT_EQ(log.count("reading \"" + name + "\""), 1) << log.all();
    unlink(link.c_str());
    rmdir((top + "/by-id/deeper").c_str());
    rmdir((top + "/by-id").c_str());
    rmdir(top.c_str());
}

TEST(EvdevSource, ResyncsAfterDroppedEvents)
{
    if (!haveUinput()) SPHEREMAP_SKIP_COVERED("no /dev/uinput on this machine", "vm_kms (it runs these tests in its VM, which has uinput)");
    const std::string name = uniqueName("flood");
    Keypad keypad(name, {KEY_E});
    ASSERT_EQ(keypad.error(), 0);
    Log log;
    auto source = openEvdevSource({{name}, false}, {"KEY_E"}, log.warn());
    std::vector<ButtonEdge> edges;
    pump(*source, edges, 5.0, [&] { return source->pollFds().size() == 2; });
    ASSERT_EQ(source->pollFds().size(), 2u) << log.all();
    // Far more than evdev's per-reader buffer (64 events for a one-key device) without
    // reading: the kernel drops events and says SYN_DROPPED. The key ends up held.
    for (int i = 0; i < 1000; ++i) {
        keypad.key(KEY_E, 1);
        keypad.key(KEY_E, 0);
    }
    keypad.key(KEY_E, 1);
    pump(*source, edges, 1.0);
    ASSERT_FALSE(edges.empty());
    EXPECT_LT(edges.size(), 2001u) << "no events were dropped: the test did not overflow the buffer";
    EXPECT_TRUE(edges.back().pressed);
    for (size_t i = 1; i < edges.size(); ++i) EXPECT_NE(edges[i].pressed, edges[i - 1].pressed) << "at " << i;
    keypad.key(KEY_E, 0);
    edges.clear();
    pump(*source, edges, 3.0, [&] { return !edges.empty(); });
    ASSERT_EQ(edges.size(), 1u);
    EXPECT_FALSE(edges[0].pressed);
}

// --- GPIO through gpio-sim ---------------------------------------------------------------

namespace {

bool writeFile(const std::string& path, const std::string& text)
{
    std::ofstream out(path);
    out << text;
    out.flush();
    return bool(out);
}

std::string readFile(const std::string& path)
{
    std::ifstream in(path);
    std::string text;
    std::getline(in, text);
    return text;
}

// One simulated chip of 8 lines: line 5 named BUTTON5, line 6 held by a kernel hog.
class SimChip {
public:
    SimChip() : root_("/sys/kernel/config/gpio-sim/spheremap" + std::to_string(getpid()))
    {
        bank_ = root_ + "/bank0";
        ok_ = mkdir(root_.c_str(), 0755) == 0 && mkdir(bank_.c_str(), 0755) == 0 &&
              writeFile(bank_ + "/num_lines", "8") && writeFile(bank_ + "/label", "spheremap-sim") &&
              mkdir((bank_ + "/line5").c_str(), 0755) == 0 && writeFile(bank_ + "/line5/name", "BUTTON5") &&
              mkdir((bank_ + "/line6").c_str(), 0755) == 0 && mkdir((bank_ + "/line6/hog").c_str(), 0755) == 0 &&
              writeFile(bank_ + "/line6/hog/name", "sim-hog") && writeFile(bank_ + "/line6/hog/direction", "input") &&
              writeFile(root_ + "/live", "1");
        if (ok_) chip_ = readFile(bank_ + "/chip_name"), device_ = readFile(root_ + "/dev_name");
    }
    ~SimChip()
    {
        writeFile(root_ + "/live", "0");
        rmdir((bank_ + "/line6/hog").c_str());
        rmdir((bank_ + "/line6").c_str());
        rmdir((bank_ + "/line5").c_str());
        rmdir(bank_.c_str());
        rmdir(root_.c_str());
    }
    SimChip(const SimChip&) = delete;
    SimChip& operator=(const SimChip&) = delete;

    bool ok() const { return ok_ && !chip_.empty(); }
    const std::string& chip() const { return chip_; }
    // Drives line `offset` the way a button would: pulled down (pressed, to ground) or up.
    void pull(int offset, bool down) const
    {
        writeFile("/sys/devices/platform/" + device_ + "/" + chip_ + "/sim_gpio" + std::to_string(offset) + "/pull", down ? "pull-down" : "pull-up");
    }

private:
    std::string root_, bank_, chip_, device_;
    bool ok_ = false;
};

#define NEED_GPIO_SIM(sim)                                                                                      \
    if (access("/sys/kernel/config/gpio-sim", W_OK) != 0)                                                       \
        SPHEREMAP_SKIP_COVERED("no gpio-sim on this machine (modprobe gpio-sim, configfs on /sys/kernel/config)", \
                               "vm_gpio (edges, a missing line, a busy line, permission on arm64's pl061)");  \
    SimChip sim;                                                                                                \
    ASSERT_TRUE(sim.ok()) << "gpio-sim is there but the chip could not be made"

}  // namespace

TEST(GpioSource, EdgesByOffsetAndNameThroughGpioSim)
{
    NEED_GPIO_SIM(sim);
    Log log;
    auto source = openGpioSource({sim.chip(), true, "pull-up"}, {"3", "BUTTON5"}, log.warn());
    ASSERT_NE(source, nullptr);
    EXPECT_EQ(source->name(), "gpio " + sim.chip());
    EXPECT_EQ(source->pollFds().size(), 2u);
    EXPECT_TRUE(log.lines.empty()) << log.all();  // pulled up and active-low: released

    std::vector<ButtonEdge> edges;
    sim.pull(3, true);
    pump(*source, edges, 2.0, [&] { return edges.size() >= 1; });
    sim.pull(3, false);
    pump(*source, edges, 2.0, [&] { return edges.size() >= 2; });
    sim.pull(5, true);
    pump(*source, edges, 2.0, [&] { return edges.size() >= 3; });
    ASSERT_EQ(edges.size(), 3u);
    EXPECT_EQ(edges[0].input, "gpio:3");
    EXPECT_TRUE(edges[0].pressed);
    EXPECT_EQ(edges[1].input, "gpio:3");
    EXPECT_FALSE(edges[1].pressed);
    EXPECT_EQ(edges[2].input, "gpio:BUTTON5");
    EXPECT_TRUE(edges[2].pressed);
}

TEST(GpioSource, ChipByLabelPathAndNumber)
{
    NEED_GPIO_SIM(sim);
    Log log;
    const std::string number = sim.chip().substr(8);
    for (const std::string& chip : {std::string("spheremap-sim"), "/dev/" + sim.chip(), number}) {
        auto source = openGpioSource({chip, true, "pull-up"}, {"3"}, log.warn());
        ASSERT_NE(source, nullptr) << chip;
        EXPECT_EQ(source->name(), "gpio " + sim.chip()) << chip;
    }
}

TEST(GpioSource, LineErrorsThroughGpioSim)
{
    NEED_GPIO_SIM(sim);
    Log log;
    const auto error = [&](const std::vector<std::string>& lines) {
        return messageOf([&] { openGpioSource({sim.chip(), true, "pull-up"}, lines, log.warn()); });
    };
    std::string message = error({"99"});
    EXPECT_NE(message.find("GPIO line 99 is not on " + sim.chip()), std::string::npos) << message;
    EXPECT_NE(message.find("8 lines"), std::string::npos) << message;
    message = error({"GPIO99"});
    EXPECT_NE(message.find("'GPIO99' not found"), std::string::npos) << message;
    EXPECT_NE(message.find("8 lines"), std::string::npos) << message;
    message = error({"6"});  // the hog
    EXPECT_NE(message.find("busy: held by 'sim-hog'"), std::string::npos) << message;
    EXPECT_NE(message.find("gpioinfo"), std::string::npos) << message;
    message = error({"5", "BUTTON5"});
    EXPECT_NE(message.find("listed twice"), std::string::npos) << message;
    for (const std::string& m : {error({"99"}), error({"6"})}) EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

TEST(GpioSource, PermissionProblemSaysWhichGroup)
{
    NEED_GPIO_SIM(sim);
    if (geteuid() != 0) SPHEREMAP_SKIP("needs root, to try as an unprivileged user");
    chmod(("/dev/" + sim.chip()).c_str(), 0600);  // as nobody: the chip is root's
    const std::string message = asNobody([&] { return messageOf([&] { openGpioSource({sim.chip(), true, "pull-up"}, {"3"}, Warn()); }); });
    EXPECT_NE(message.find("'gpio' group"), std::string::npos) << message;
}
