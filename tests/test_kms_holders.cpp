// cardHolders(): who else has the card open, from a made-up /proc.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "kms_holders.hpp"

namespace {

namespace fs = std::filesystem;

struct FakeProc {
    fs::path root = fs::temp_directory_path() / ("spheremap-proc-" + std::to_string(getpid()));
    FakeProc() { fs::remove_all(root); }
    ~FakeProc() { fs::remove_all(root); }
    // A process with these descriptors open (link targets), its command and its cgroup line.
    void process(int pid, const std::string& comm, const std::string& cgroup, const std::vector<std::string>& open)
    {
        const fs::path dir = root / std::to_string(pid);
        fs::create_directories(dir / "fd");
        std::ofstream(dir / "comm") << comm << "\n";
        std::ofstream(dir / "cgroup") << cgroup << "\n";
        for (std::size_t i = 0; i < open.size(); ++i) fs::create_symlink(open[i], dir / "fd" / std::to_string(i));
    }
};

TEST(CardHolders, NamesEachProcessWithTheCardOpenAndItsUnit)
{
    FakeProc proc;
    proc.process(612, "lightdm", "0::/system.slice/lightdm.service", {"/dev/null", "/dev/dri/card0"});
    proc.process(700, "Xorg", "0::/system.slice/lightdm.service", {"/dev/dri/card0", "/dev/dri/renderD128"});
    proc.process(900, "weston", "0::/user.slice/user-1000.slice/session-2.scope", {"/dev/dri/card0"});
    proc.process(42, "spheremap", "0::/system.slice/spheremap.service", {"/dev/dri/card0"});  // ourselves
    proc.process(800, "bash", "0::/user.slice", {"/dev/dri/card1", "/dev/tty1"});
    fs::create_directories(proc.root / "self");  // not a pid
    const std::string holders = spheremap::cardHolders("/dev/dri/card0", proc.root, 42);
    EXPECT_NE(holders.find("lightdm (pid 612, lightdm.service)"), std::string::npos) << holders;
    EXPECT_NE(holders.find("Xorg (pid 700, lightdm.service)"), std::string::npos) << holders;
    EXPECT_NE(holders.find("weston (pid 900, session-2.scope)"), std::string::npos) << holders;
    EXPECT_EQ(holders.find("spheremap"), std::string::npos) << holders;
    EXPECT_EQ(holders.find("bash"), std::string::npos) << holders;
}

TEST(CardHolders, NoneFound)
{
    FakeProc proc;
    proc.process(800, "bash", "0::/user.slice", {"/dev/dri/card1"});
    EXPECT_EQ(spheremap::cardHolders("/dev/dri/card0", proc.root, 42), "");
    EXPECT_EQ(spheremap::cardHolders("/dev/dri/card0", proc.root / "missing", 42), "");
}

// Under the unit other users' processes are hidden: the line says so, names the display
// manager if one is enabled (the link systemctl enable makes), and the command that lists them.
TEST(CardHolders, NoneVisibleNamesTheEnabledDisplayManagerAndHowToFindThem)
{
    FakeProc proc;
    proc.process(612, "lightdm", "0::/system.slice/lightdm.service", {"/dev/dri/card0"});
    EXPECT_EQ(spheremap::describeHolders("/dev/dri/card0", proc.root, proc.root / "none"), spheremap::cardHolders("/dev/dri/card0", proc.root));
    fs::create_directories(proc.root / "etc");
    fs::create_symlink("/lib/systemd/system/lightdm.service", proc.root / "etc" / "display-manager.service");
    EXPECT_EQ(spheremap::describeHolders("/dev/dri/card0", proc.root / "empty", proc.root / "etc" / "display-manager.service"),
              "none that this user may see (the display manager lightdm.service is enabled; sudo fuser -v /dev/dri/card0 lists them)");
    EXPECT_EQ(spheremap::describeHolders("/dev/dri/card0", proc.root / "empty", proc.root / "etc" / "none"),
              "none that this user may see (sudo fuser -v /dev/dri/card0 lists them)");
}

}  // namespace
