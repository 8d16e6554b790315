#include "kms_holders.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace spheremap {

namespace fs = std::filesystem;

namespace {

std::string firstLine(const fs::path& file)
{
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
}

// The unit that runs a process: the last .service or .scope in its cgroup's path
// ("0::/system.slice/lightdm.service"); "" outside systemd.
std::string unitOf(const fs::path& process)
{
    std::ifstream in(process / "cgroup");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("0::", 0) != 0) continue;
        std::stringstream path(line.substr(3));
        std::string part, unit;
        while (std::getline(path, part, '/'))
            if (part.ends_with(".service") || part.ends_with(".scope")) unit = part;
        return unit;
    }
    return {};
}

bool holds(const fs::path& process, const std::string& card)
{
    std::error_code error;
    for (fs::directory_iterator fd(process / "fd", error), end; !error && fd != end; fd.increment(error)) {
        std::error_code linkError;
        if (fs::read_symlink(fd->path(), linkError) == card) return true;
    }
    return false;
}

}  // namespace

std::string cardHolders(const std::string& card, const fs::path& proc, pid_t self)
{
    if (self < 0) self = getpid();
    std::string holders;
    std::error_code error;
    for (fs::directory_iterator entry(proc, error), end; !error && entry != end; entry.increment(error)) {
        const std::string name = entry->path().filename().string();
        if (name.empty() || !std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c); })) continue;
        if (std::stol(name) == self || !holds(entry->path(), card)) continue;
        const std::string command = firstLine(entry->path() / "comm"), unit = unitOf(entry->path());
        holders += (holders.empty() ? "" : ", ") + (command.empty() ? "a process" : command) + " (pid " + name +
                   (unit.empty() ? "" : ", " + unit) + ")";
    }
    return holders;
}

std::string describeHolders(const std::string& card, const fs::path& proc, const fs::path& displayManager)
{
    if (std::string holders = cardHolders(card, proc); !holders.empty()) return holders;
    std::error_code error;
    const std::string manager = fs::read_symlink(displayManager, error).filename().string();
    return "none that this user may see (" +
           (error || manager.empty() ? std::string() : "the display manager " + manager + " is enabled; ") + "sudo fuser -v " +
           card + " lists them)";
}

}  // namespace spheremap
