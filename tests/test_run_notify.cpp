// What `spheremap run` tells systemd, through runCommandLine (what main() runs) on a
// display that takes every frame, with $NOTIFY_SOCKET a socket this test owns: READY=1
// with the first STATUS= once the first frame is up; STATUS= on each change a person
// cares about (the environment, roughness, paused, the display off or on) and only then;
// RELOADING=1 with MONOTONIC_USEC= and READY=1 around a SIGHUP reload; WATCHDOG=1 pings;
// STOPPING=1 at SIGTERM. The show is driven as in the field: the settings file changed
// and SIGHUP, `spheremap ctl` (the real binary) over --control-socket, SIGTERM. With
// $JOURNAL_STREAM naming stderr, each of its lines carries the priority journalctl -p
// filters on.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <thread>

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.hpp"
#include "decoder.hpp"
#include "fake_screen.hpp"
#include "headless.hpp"
#include "notify_socket.hpp"
#include "run_binary.hpp"
#include "service_notify.hpp"

using namespace spheremap;
using namespace spheremap::testing;
using namespace std::chrono_literals;

namespace {

namespace fs = std::filesystem;

const fs::path kAssets = SPHEREMAP_SOURCE_ASSETS;
// The file main() below notes a re-execution of this program in (from the environment).
constexpr const char* kReExecutedMarker = "SPHEREMAP_TEST_RE_EXECUTED";  // read by test_main.cpp

long long monotonicUsec()
{
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (long long)now.tv_sec * 1000000LL + now.tv_nsec / 1000;
}

std::string environments(const std::vector<std::pair<std::string, std::string>>& named)
{
    std::string text;
    for (const auto& [name, image] : named)
        text += "[[environments]]\nname = \"" + name + "\"\nimage = \"" + (kAssets / image).string() + "\"\n";
    return text;
}

// stderr into `file` with JOURNAL_STREAM naming it, for as long as this lives.
class StderrAsJournal {
public:
    explicit StderrAsJournal(const fs::path& file) : saved_(dup(STDERR_FILENO))
    {
        const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
        dup2(fd, STDERR_FILENO);
        close(fd);
        struct stat status {};
        fstat(STDERR_FILENO, &status);
        setenv("JOURNAL_STREAM", (std::to_string(status.st_dev) + ":" + std::to_string(status.st_ino)).c_str(), 1);
    }
    ~StderrAsJournal()
    {
        unsetenv("JOURNAL_STREAM");
        dup2(saved_, STDERR_FILENO);
        close(saved_);
    }

private:
    int saved_;
};

// runCommandLine("spheremap ARGS...", platform), as main() calls it.
int runSpheremap(std::vector<std::string> args, const Platform& platform)
{
    args.insert(args.begin(), "spheremap");
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    return runCommandLine(int(argv.size()), argv.data(), platform);
}

// A platform with no inputs and no probe: `openDisplay` and `service` as given, and
// `self` the binary re-executed as the decoder (empty: decoded in this process).
Platform testPlatform(OpenDisplay openDisplay, ServiceManager service, std::filesystem::path self)
{
    return {.openDisplay = std::move(openDisplay),
            .probe = [](bool) { return std::string(); },
            .openInputs = [](const Settings&, const InputReports&) { return std::vector<std::unique_ptr<InputSource>>(); },
            .checkDisplay = {},
            .service = std::move(service),
            .self = std::move(self)};
}

}  // namespace

TEST(RunNotify, ReadyStatusReloadingWatchdogAndStoppingInOrder)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    const fs::path dir = fs::temp_directory_path() / ("spheremap-run-notify-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const fs::path config = dir / "kiosk.toml", socket = dir / "control", journal = dir / "journal";
    const std::string scene = "[scene]\nmesh = \"sphere\"\nrotation_speed = 0\n";
    std::ofstream(config) << "fps = 0\n" + scene + environments({{"first", "matte.png"}, {"second", "silver.png"}});

    // A cold cache, as on a first boot: every map goes through the decoder server.
    setenv("SPHEREMAP_CACHE", (dir / "cache").c_str(), 1);
    setenv(kReExecutedMarker, (dir / "re-executed").c_str(), 1);
    NotifySocket systemd((dir / "notify").string());
    setenv("NOTIFY_SOCKET", systemd.path().c_str(), 1);
    setenv("WATCHDOG_USEC", "20000", 1);  // a ping at most every 10 ms
    std::vector<std::string> got;         // every datagram, in order
    // Waits (a loaded CI machine renders slowly) until `wanted` has arrived `times` times.
    const auto waitFor = [&](const std::string& wanted, long times = 1) {
        for (const auto until = std::chrono::steady_clock::now() + 60s; std::chrono::steady_clock::now() < until;) {
            for (std::string& message : systemd.drain()) got.push_back(std::move(message));
            if (std::count(got.begin(), got.end(), wanted) >= times) return true;
            std::this_thread::sleep_for(5ms);
        }
        ADD_FAILURE() << "no '" << wanted << "' from the show";
        return false;
    };
    std::vector<BinaryRun> replies;
    const auto ctl = [&](const std::string& command) {
        replies.push_back(runBinary("ctl --socket " + socket.string() + " " + command, dir));
        EXPECT_EQ(replies.back().status, 0) << command << ": " << replies.back().err;
    };

    long long beforeReload = 0, afterReload = 0;
    const pthread_t show = pthread_self();
    std::thread driver([&] {
        if (waitFor("READY=1\nSTATUS=showing first (roughness off) on FAKE-1\nWATCHDOG_USEC=20000")) {
            ctl("roughness off");  // already off: nothing changes, nothing is sent
            ctl("status");
            ctl("next");
            waitFor("STATUS=showing second (roughness off) on FAKE-1");
            // "second" leaves the file: the reload shows the first environment of the new list.
            std::ofstream(config) << scene + environments({{"third", "lights.png"}, {"fourth", "mountain.png"}});
            beforeReload = monotonicUsec();
            pthread_kill(show, SIGHUP);
            waitFor("STATUS=showing third (roughness off) on FAKE-1");
            afterReload = monotonicUsec();
            ctl("pause");
            waitFor("STATUS=showing third (roughness off, paused) on FAKE-1");
            ctl("display off");
            waitFor("STATUS=display off (ctl) on FAKE-1; then showing third (roughness off, paused)");
            ctl("display on");
            waitFor("STATUS=showing third (roughness off, paused) on FAKE-1", 2);
        }
        pthread_kill(show, SIGTERM);  // as systemctl stop
    });
    int status = -1;
    {
        const StderrAsJournal stderrAsJournal(journal);
        ServiceNotifier notifier;  // main()'s
        const Platform platform = testPlatform(
            [&](const Settings&, const Warn&) { return std::make_unique<FakeScreen>(headless); },
            notifier.manager(),
            SPHEREMAP_BINARY);  // main()'s decoder: the spheremap binary, not this test
        status = runSpheremap({"run", "--config", config.string(), "--control-socket", socket.string()}, platform);
    }
    driver.join();
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("SPHEREMAP_CACHE");
    unsetenv(kReExecutedMarker);
    for (std::string& message : systemd.drain()) got.push_back(std::move(message));
    EXPECT_EQ(status, 0);
    EXPECT_FALSE(fs::exists(dir / "re-executed")) << readFile(dir / "re-executed");

    // The order, the watchdog's pings aside.
    std::vector<std::string> messages;
    long pings = 0;
    bool pingAfterStopping = false;
    for (const std::string& message : got) {
        // Said while a switch waits for maps still being read, if it has to (as the preload
        // and the ctl race): test_environment_arrival checks those lines.
        if (message.ends_with("next, still being read")) continue;
        if (message == "WATCHDOG=1") {
            ++pings;
            pingAfterStopping = pingAfterStopping || (!messages.empty() && messages.back() == "STOPPING=1");
        } else
            messages.push_back(message);
    }
    ASSERT_GE(messages.size(), 3u);
    const std::string reloading = messages.size() > 2 ? messages[2] : "";
    if (reloading.rfind("RELOADING=1\nMONOTONIC_USEC=", 0) == 0) {
        const long long usec = std::stoll(reloading.substr(reloading.find('=', 12) + 1));
        EXPECT_GE(usec, beforeReload);  // CLOCK_MONOTONIC, as systemd reads it
        EXPECT_LE(usec, afterReload);
        messages[2] = "RELOADING=1\nMONOTONIC_USEC=";
    }
    EXPECT_EQ(messages, (std::vector<std::string>{
                            "READY=1\nSTATUS=showing first (roughness off) on FAKE-1\nWATCHDOG_USEC=20000",
                            "STATUS=showing second (roughness off) on FAKE-1",
                            "RELOADING=1\nMONOTONIC_USEC=",
                            "READY=1",
                            "STATUS=showing third (roughness off) on FAKE-1",
                            "STATUS=showing third (roughness off, paused) on FAKE-1",
                            "STATUS=display off (ctl) on FAKE-1; then showing third (roughness off, paused)",
                            "STATUS=showing third (roughness off, paused) on FAKE-1",
                            "STOPPING=1",
                        }));
    EXPECT_GT(pings, 0);
    EXPECT_FALSE(pingAfterStopping);
    EXPECT_EQ(replies.size(), 6u);

    // The journal: every line with its priority and without the program's name; the
    // settings mistake a warning (journalctl -p warning), a person's doing a notice.
    const auto lines = linesOf(readFile(journal));
    const auto has = [&](const std::string& prefix, const std::string& part) {
        return std::any_of(lines.begin(), lines.end(), [&](const std::string& line) {
            return line.rfind(prefix, 0) == 0 && line.find(part) != std::string::npos;
        });
    };
    ASSERT_FALSE(lines.empty());
    for (const std::string& line : lines) {
        EXPECT_TRUE(line.size() > 3 && line[0] == '<' && line[1] >= '3' && line[1] <= '6' && line[2] == '>') << line;
        EXPECT_EQ(line.find("spheremap: "), std::string::npos) << line;
    }
    const std::string file = config.string();
    EXPECT_TRUE(has("<4>" + file + ":1: fps: expected a number", "using its default")) << readFile(journal);
    EXPECT_TRUE(has("<6>control socket ", socket.string())) << readFile(journal);
    EXPECT_TRUE(has("<5>", "environment second, roughness off")) << readFile(journal);
    EXPECT_TRUE(has("<5>reload: " + file + " applied; showing third", "'second' is gone")) << readFile(journal);
    EXPECT_TRUE(has("<5>display off (ctl)", "")) << readFile(journal);
    EXPECT_TRUE(has("<5>", "pause")) << readFile(journal);
    EXPECT_FALSE(has("<3>", "")) << readFile(journal);  // nothing failed
    fs::remove_all(dir);
}

// A program that calls runCommandLine without naming the spheremap binary (Platform::self)
// decodes in its own process: with a cold cache no decoder server is started from
// /proc/self/exe, which here is this test (under ctest that forked without end).
TEST(RunNotify, ACommandLineThatIsNotTheBinaryNeverReExecutesItself)
{
    const Headless probe("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(probe);
    const fs::path dir = fs::temp_directory_path() / ("spheremap-not-the-binary-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const fs::path config = dir / "kiosk.toml", picture = dir / "out.png", marker = dir / "re-executed";
    std::ofstream(config) << "[scene]\nmesh = \"sphere\"\n" + environments({{"first", "lights.png"}});
    setenv("SPHEREMAP_CACHE", (dir / "cache").c_str(), 1);  // empty: the map must be decoded
    setenv(kReExecutedMarker, marker.c_str(), 1);
    const Platform platform = testPlatform(
        [](const Settings&, const Warn&) { return openOffscreenDisplay("surfaceless", {64, 48}); }, {}, {});
    const int status = runSpheremap({"render", "--config", config.string(), "--display", "surfaceless", "--size", "64x48",
                                     "--strict", "--output", picture.string()},
                                    platform);
    unsetenv("SPHEREMAP_CACHE");
    unsetenv(kReExecutedMarker);
    EXPECT_FALSE(fs::exists(marker)) << "re-executed as: " << readFile(marker);
    EXPECT_EQ(status, 0);
    EXPECT_TRUE(fs::exists(picture));
    fs::remove_all(dir);
}

// Screenshots asked for over the control socket stay in the screenshots folder and never
// hold the show: a FIFO under the name (which used to freeze the loop until something
// opened it), a link planted there (whose target was overwritten) and a name with '..'
// are each refused, while the show keeps drawing and answering.
TEST(RunNotify, ScreenshotsStayInTheirFolderAndNeverHoldTheShow)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    const fs::path dir = fs::temp_directory_path() / ("spheremap-screenshots-" + std::to_string(getpid()));
    fs::remove_all(dir);
    const fs::path shots = dir / "shots", config = dir / "kiosk.toml", socket = dir / "control", journal = dir / "journal";
    fs::create_directories(shots);
    ASSERT_EQ(mkfifo((shots / "fifo.png").c_str(), 0600), 0);
    std::ofstream(dir / "precious.txt") << "precious";
    fs::create_symlink(dir / "precious.txt", shots / "link.png");
    std::ofstream(config) << "[input]\nscreenshots = \"" + shots.string() + "\"\n[scene]\nmesh = \"sphere\"\n" +
                                 environments({{"first", "matte.png"}});

    std::atomic<FakeScreen*> screen{nullptr};
    std::map<std::string, BinaryRun> replies;
    const pthread_t show = pthread_self();
    std::thread driver([&] {
        const auto ctl = [&](const std::string& command) {
            return replies[command] = runBinary("ctl --socket " + socket.string() + " " + command, dir);
        };
        const auto until = std::chrono::steady_clock::now() + 60s;
        while (ctl("status").status != 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(50ms);
        ctl("screenshot fifo.png");
        ctl("screenshot link.png");
        ctl("screenshot ../escape.png");
        ctl("screenshot " + (dir / "absolute.png").string());
        ctl("screenshot good.png");
        while (!fs::exists(shots / "good.png") && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(20ms);
        const long before = screen.load() ? screen.load()->presents.load() : 0;
        std::this_thread::sleep_for(300ms);
        ctl("status");  // answered after all of the above
        EXPECT_GT(screen.load() ? screen.load()->presents.load() : 0, before) << "the show stopped drawing";
        pthread_kill(show, SIGTERM);
    });
    int status = -1;
    {
        const StderrAsJournal stderrAsJournal(journal);
        const Platform platform = testPlatform(
            [&](const Settings&, const Warn&) {
                auto fake = std::make_unique<FakeScreen>(headless);
                screen = fake.get();
                return fake;
            },
            {}, SPHEREMAP_BINARY);
        status = runSpheremap({"run", "--config", config.string(), "--control-socket", socket.string()}, platform);
    }
    driver.join();
    EXPECT_EQ(status, 0);
    const std::string log = readFile(journal);
    for (const char* name : {"fifo.png", "link.png", "good.png"})
        EXPECT_EQ(replies["screenshot " + std::string(name)].status, 0) << name << ": " << replies["screenshot " + std::string(name)].err;
    for (const std::string& name : {std::string("../escape.png"), (dir / "absolute.png").string()}) {
        EXPECT_NE(replies["screenshot " + name].status, 0) << name;
        const BinaryRun& refused = replies["screenshot " + name];
        EXPECT_NE((refused.out + refused.err).find("screenshots folder"), std::string::npos) << refused.out << refused.err;
    }
    EXPECT_EQ(replies["status"].status, 0) << replies["status"].err;
    EXPECT_NE(log.find((shots / "fifo.png").string() + ": cannot write image: File exists"), std::string::npos) << log;
    EXPECT_NE(log.find((shots / "link.png").string() + ": cannot write image: File exists"), std::string::npos) << log;
    EXPECT_NE(log.find("screenshot " + (shots / "good.png").string()), std::string::npos) << log;
    EXPECT_EQ(readFile(dir / "precious.txt"), "precious");
    EXPECT_TRUE(fs::is_symlink(shots / "link.png"));
    EXPECT_FALSE(fs::exists(dir / "escape.png"));
    EXPECT_FALSE(fs::exists(dir / "absolute.png"));
    EXPECT_EQ(loadImage(shots / "good.png").width, 64);
    fs::remove_all(dir);
}
