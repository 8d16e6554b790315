#include "log.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>

#include <sys/stat.h>
#include <unistd.h>

namespace spheremap {

bool stderrIsJournal()
{
    // Checked at each line: cheap (a getenv and an fstat), and right even after stderr
    // was redirected. systemd sets the variable for stdout or stderr; only stderr's counts.
    const char* stream = std::getenv("JOURNAL_STREAM");
    if (!stream || !*stream) return false;
    std::uintmax_t device = 0, inode = 0;
    if (std::sscanf(stream, "%" SCNuMAX ":%" SCNuMAX, &device, &inode) != 2) return false;
    struct stat status {};
    if (fstat(STDERR_FILENO, &status) != 0) return false;
    return std::uintmax_t(status.st_dev) == device && std::uintmax_t(status.st_ino) == inode;
}

std::string formatLogLine(Priority priority, std::string_view text, bool journal)
{
    std::string line = journal ? "<" + std::to_string(int(priority)) + ">" : std::string("spheremap: ");
    for (const char c : text) line += c == '\n' || c == '\r' ? ' ' : c;
    line += '\n';
    return line;
}

void log(Priority priority, std::string_view text)
{
    const std::string line = formatLogLine(priority, text, stderrIsJournal());
    for (std::size_t done = 0; done < line.size();) {
        const ssize_t n = write(STDERR_FILENO, line.data() + done, line.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;  // nowhere to log to: the show goes on
        done += std::size_t(n);
    }
}

Warn logAt(Priority priority)
{
    return [priority](const std::string& line) { log(priority, line); };
}

}  // namespace spheremap
