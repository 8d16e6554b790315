// Running under systemd: log lines carry journald priorities when stderr is the journal
// (the <N> prefixes journalctl -p filters on), --version, usage errors exit 2, and
// `spheremap check` reports every problem and exits 0 or 1.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "headless.hpp"
#include "image.hpp"
#include "log.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using spheremap::testing::linesOf;

namespace {

namespace fs = std::filesystem;

std::string journalStreamOf(const fs::path& file)
{
    struct stat status {};
    EXPECT_EQ(stat(file.c_str(), &status), 0) << file;
    return std::to_string(status.st_dev) + ":" + std::to_string(status.st_ino);
}

class Operate : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() /
              ("spheremap-operate-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
               std::to_string(getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    using Result = spheremap::testing::BinaryRun;
    // The binary with `args`; its stderr is dir/stderr.txt, whose device and inode
    // `environment` can name in JOURNAL_STREAM.
    Result spheremap(const std::string& args, const std::string& environment = "") const
    {
        return spheremap::testing::runBinary(args, dir, environment);
    }
    fs::path write(const std::string& name, const std::string& text) const
    {
        std::ofstream(dir / name) << text;
        return dir / name;
    }

    fs::path dir;
};

}  // namespace

TEST(Log, JournalLinesCarryThePriorityAndNoProgramName)
{
    EXPECT_EQ(formatLogLine(Priority::Error, "cannot open", true), "<3>cannot open\n");
    EXPECT_EQ(formatLogLine(Priority::Warning, "fell back", true), "<4>fell back\n");
    EXPECT_EQ(formatLogLine(Priority::Notice, "reloaded", true), "<5>reloaded\n");
    EXPECT_EQ(formatLogLine(Priority::Info, "first frame shown", true), "<6>first frame shown\n");
    EXPECT_EQ(formatLogLine(Priority::Warning, "fell back", false), "spheremap: fell back\n");
    EXPECT_EQ(formatLogLine(Priority::Info, "two\nlines\r", false), "spheremap: two lines \n");  // one event, one line
}

// stderr is the journal only when JOURNAL_STREAM names stderr itself: another file, a
// garbled value or none at all read as a terminal.
TEST_F(Operate, StderrIsTheJournalOnlyWhenJournalStreamNamesIt)
{
    const fs::path file = write("journal", ""), other = write("other", "");
    const int saved = dup(STDERR_FILENO);
    const int fd = open(file.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(dup2(fd, STDERR_FILENO), STDERR_FILENO);
    close(fd);
    const char* before = std::getenv("JOURNAL_STREAM");
    const std::string kept = before ? before : "";
    std::vector<bool> seen;
    for (const std::string& value : {journalStreamOf(file), journalStreamOf(other), std::string("garbage"), std::string()}) {
        if (value.empty()) unsetenv("JOURNAL_STREAM");
        else setenv("JOURNAL_STREAM", value.c_str(), 1);
        seen.push_back(stderrIsJournal());
        logWarning("a warning");
    }
    setenv("JOURNAL_STREAM", journalStreamOf(file).c_str(), 1);
    logError("an error");
    logNotice("a notice");
    logInfo("some news");
    dup2(saved, STDERR_FILENO);
    close(saved);
    if (before) setenv("JOURNAL_STREAM", kept.c_str(), 1);
    else unsetenv("JOURNAL_STREAM");
    EXPECT_EQ(seen, (std::vector<bool>{true, false, false, false}));
    EXPECT_EQ(linesOf(spheremap::testing::readFile(file)),
              (std::vector<std::string>{"<4>a warning", "spheremap: a warning", "spheremap: a warning", "spheremap: a warning",
                                        "<3>an error", "<5>a notice", "<6>some news"}));
}

// The binary under a journal stream: every stderr line has a priority journalctl -p can
// filter on, the settings mistakes are warnings (-p warning shows them), a usage error is
// an error, and no line repeats the program's name.
TEST_F(Operate, TheBinarysLinesAreFilteredByPriority)
{
    spheremap::testing::Headless probe("surfaceless", {8, 8});  // the binary renders a frame
    SPHEREMAP_REQUIRE(probe);
    const fs::path settings = write("kiosk.toml", "fps = 0\n[scene]\nmesh = \"sphere\"\ntilt = 300\n");
    std::ofstream{dir / "stderr.txt"};  // spheremap() empties it, keeping its inode
    const std::string stream = "JOURNAL_STREAM=" + journalStreamOf(dir / "stderr.txt");
    const Result r = spheremap("render --display surfaceless --size 32x24 --output " + (dir / "f.png").string() +
                                   " --config " + settings.string(),
                               stream);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto lines = linesOf(r.err);
    ASSERT_GE(lines.size(), 2u) << r.err;
    std::vector<std::string> warnings;
    for (const auto& line : lines) {
        ASSERT_TRUE(line.size() > 3 && line[0] == '<' && line[2] == '>' && line[1] >= '0' && line[1] <= '7') << line;
        EXPECT_EQ(line.find("spheremap: "), std::string::npos) << line;
        if (line[1] <= '4') warnings.push_back(line.substr(3));  // what journalctl -p warning shows
    }
    EXPECT_EQ(warnings, (std::vector<std::string>{
                            settings.string() + ":1: fps: expected a number from 1 to 1000, got 0; using its default",
                            settings.string() + ":4: scene.tilt: expected a number from -90 to 90, got 300; using its default"}));

    // --strict: a settings mistake is a fallback like any other, so exit 3.
    const Result strict = spheremap("render --strict --display surfaceless --size 32x24 --output " + (dir / "f.png").string() +
                                    " --config " + settings.string());
    EXPECT_EQ(strict.status, 3) << strict.err;

    const Result usage = spheremap("render --no-such-flag", stream);
    EXPECT_EQ(usage.status, 2);
    ASSERT_EQ(linesOf(usage.err).size(), 1u) << usage.err;
    EXPECT_EQ(usage.err.rfind("<3>", 0), 0u) << usage.err;
}

TEST_F(Operate, VersionPrintsTheProjectsVersion)
{
    const Result r = spheremap("--version");
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(r.out.rfind("spheremap 0.", 0), 0u) << r.out;  // project(spheremap VERSION 0.x.y)
    EXPECT_EQ(linesOf(r.out).size(), 1u) << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
}

// Every kind of usage error exits 2 with one line, whatever CLI11's own code for it.
TEST_F(Operate, UsageErrorsExit2)
{
    for (const char* args : {"--no-such-flag", "render --frames", "render --frames zero", "render --frames 0",
                                   "no-such-command", "render extra-argument", "bench-case", "render --size big",
                                   "render --seconds nan", "run --camera fisheye", "check --config"}) {
        const Result r = spheremap(args);
        EXPECT_EQ(r.status, 2) << args << ": " << r.err;
        EXPECT_EQ(linesOf(r.err).size(), 1u) << args << ": " << r.err;
        EXPECT_EQ(r.err.rfind("spheremap: ", 0), 0u) << args << ": " << r.err;
    }
}

TEST_F(Operate, CheckPassesAGoodFileAndListsEveryProblemOfABadOne)
{
    const fs::path assets = SPHEREMAP_SOURCE_ASSETS;
    const fs::path good = write("good.toml", "[scene]\nmesh = \"sphere\"\nassets = \"" + assets.string() +
                                                 "\"\n[[buttons]]\ninput = \"tty:e\"\npress = \"NextEnvironment\"\n");
    const Result ok = spheremap("check --config " + good.string());
    EXPECT_EQ(ok.status, 0) << ok.out << ok.err;
    EXPECT_EQ(linesOf(ok.out), (std::vector<std::string>{good.string() + ": no problems"}));

    write("broken.png", "not a png at all");
    write("broken.obj", "v 1 2\nf 1 2 3\n");
    const fs::path bad = write("bad.toml", "fps = 0\n[scene]\nmesh = \"broken.obj\"\nassets = \"" + assets.string() +
                                               "\"\n[[environments]]\nname = \"gone\"\nimage = \"missing.png\"\n"
                                               "[[environments]]\nname = \"junk\"\nimage = \"broken.png\"\n"
                                               "[[buttons]]\ninput = \"tty:e\"\npress = \"Explode\"\n"
                                               "[[buttons]]\ninput = \"gpio:4242\"\npress = \"NextEnvironment\"\n"
                                               "[gpio]\nchip = \"/nonexistent/gpiochip9\"\n");
    const Result r = spheremap("check --config " + bad.string());
    EXPECT_EQ(r.status, 1);
    const auto lines = linesOf(r.out);
    const std::vector<std::string> expected = {"error: " + bad.string() + ":1: fps:",
                                               "error: " + bad.string() + ":13: buttons[0].press:",
                                               "error: environment 'gone':", "error: environment 'junk':",
                                               "error: scene.mesh:", "error: inputs:"};
    ASSERT_EQ(lines.size(), expected.size() + 1) << r.out;
    for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(lines[i].rfind(expected[i], 0), 0u) << lines[i];
    EXPECT_NE(lines[2].find("missing.png"), std::string::npos) << lines[2];
    EXPECT_NE(lines[3].find("broken.png"), std::string::npos) << lines[3];
    EXPECT_NE(lines[4].find("broken.obj"), std::string::npos) << lines[4];
    EXPECT_NE(lines[5].find("gpiochip9"), std::string::npos) << lines[5];
    EXPECT_NE(lines[1].find("that button is left out"), std::string::npos) << lines[1];  // what the show does instead
    EXPECT_EQ(lines.back(), bad.string() + ": 6 errors, 0 warnings");

    const Result missing = spheremap("check --config " + (dir / "nowhere.toml").string());
    EXPECT_EQ(missing.status, 1);
    EXPECT_NE(missing.out.find("cannot open settings file"), std::string::npos) << missing.out;
}

// A panorama environment is checked as the show reads it, decoded and converted: a good one
// passes (check used to look for its empty image path: "environment 'hall': : no such
// file"), a broken one is a problem naming the file.
TEST_F(Operate, CheckReadsPanoramasAsTheShowDoes)
{
    Image panorama(64, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            std::uint8_t* p = panorama.pixel(x, y);
            p[0] = std::uint8_t(4 * x), p[1] = std::uint8_t(8 * y), p[2] = 90, p[3] = 255;
        }
    writeImage(dir / "hall.png", panorama);
    write("broken.png", "not a png at all");
    const std::string scene = "[scene]\nmesh = \"sphere\"\nassets = \"" + std::string(SPHEREMAP_SOURCE_ASSETS) +
                              "\"\n[[buttons]]\ninput = \"tty:e\"\npress = \"NextEnvironment\"\n";
    const fs::path good = write("hall.toml", scene + "[[environments]]\nname = \"hall\"\npanorama = \"hall.png\"\n");
    const Result ok = spheremap("check --config " + good.string(), "SPHEREMAP_CACHE=" + (dir / "cache").string());
    EXPECT_EQ(ok.status, 0) << ok.out << ok.err;
    EXPECT_EQ(linesOf(ok.out), (std::vector<std::string>{good.string() + ": no problems"}));
    const fs::path bad = write("broken.toml", scene + "[[environments]]\nname = \"hall\"\npanorama = \"broken.png\"\n");
    const Result r = spheremap("check --config " + bad.string(), "SPHEREMAP_CACHE=" + (dir / "cache").string());
    EXPECT_EQ(r.status, 1);
    const auto lines = linesOf(r.out);
    ASSERT_EQ(lines.size(), 2u) << r.out;
    EXPECT_EQ(lines[0].rfind("error: environment 'hall': ", 0), 0u) << lines[0];
    EXPECT_NE(lines[0].find("broken.png"), std::string::npos) << lines[0];
}

// Errors (what the show falls back from or leaves out) and warnings (what works, but waits
// or differs) are told apart: a keypad not plugged in yet is a warning, exit 0, and 1 with
// --strict; a screenshots folder that cannot be written is an error; as the service uses
// the file, one in /tmp is a warning (its /tmp is private) and one outside its writable
// folders an error.
TEST_F(Operate, CheckTellsErrorsFromWarnings)
{
    const std::string scene = "[scene]\nmesh = \"sphere\"\nassets = \"" + std::string(SPHEREMAP_SOURCE_ASSETS) + "\"\n";
    const std::string waiting = "[evdev]\ndevices = [\"/dev/input/by-id/nothing-here\"]\n";
    const fs::path keypad = write("keypad.toml", scene + waiting);
    const Result ok = spheremap("check --config " + keypad.string());
    EXPECT_EQ(ok.status, 0) << ok.out << ok.err;
    EXPECT_EQ(linesOf(ok.out), (std::vector<std::string>{
                                   "warning: inputs: evdev: no input device /dev/input/by-id/nothing-here yet; waiting for "
                                   "one to be plugged in",
                                   keypad.string() + ": 0 errors, 1 warning"}));
    EXPECT_EQ(spheremap("check --strict --config " + keypad.string()).status, 1);

    const fs::path nowhere = write("nowhere.toml", scene + "[input]\nscreenshots = \"" + (dir / "absent").string() + "\"\n");
    const Result bad = spheremap("check --config " + nowhere.string());
    EXPECT_EQ(bad.status, 1) << bad.out;
    ASSERT_FALSE(linesOf(bad.out).empty()) << bad.out;
    EXPECT_EQ(linesOf(bad.out)[0].rfind("error: input.screenshots " + (dir / "absent").string() + ": cannot be written", 0), 0u)
        << bad.out;

    const Result inTmp = spheremap("check --for-service --config " + write("tmp.toml", scene).string());  // the built-in /tmp
    EXPECT_EQ(inTmp.status, 0) << inTmp.out;
    EXPECT_NE(inTmp.out.find("warning: input.screenshots /tmp: the service has a /tmp of its own"), std::string::npos) << inTmp.out;
    const Result system = spheremap("check --for-service --config " +
                                    write("usr.toml", scene + "[input]\nscreenshots = \"/usr\"\n").string());
    EXPECT_EQ(system.status, 1) << system.out;
    EXPECT_NE(system.out.find("error: input.screenshots /usr: the service may not write there (ProtectSystem=strict"),
              std::string::npos) << system.out;
    const Result own = spheremap("check --for-service --config " + write("own.toml", scene +
                                                                         "[input]\nscreenshots = \"/var/lib/spheremap\"\n").string());
    EXPECT_EQ(own.status, 0) << own.out;  // made by systemd when the service starts
    EXPECT_EQ(own.out.find("screenshots"), std::string::npos) << own.out;
}

// check with no --config reads the service's file; where there is none it says so, not
// "check the path given to --config", which nobody gave.
TEST_F(Operate, CheckWithoutConfigOnAMachineWithoutTheFile)
{
    if (fs::exists("/etc/spheremap.toml")) SPHEREMAP_SKIP("/etc/spheremap.toml is here: the package is installed");
    const Result r = spheremap("check");
    EXPECT_EQ(r.status, 1);
    EXPECT_EQ(linesOf(r.out), (std::vector<std::string>{"/etc/spheremap.toml: no settings file here (the spheremap "
                                                          "package installs it); check --config FILE checks another"}));
}
