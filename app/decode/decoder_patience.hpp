// How long the show waits for a decoder process (app/decode/decoder.hpp): one that uses no CPU for
// a window is hung; one that works is starved on a busy machine and is given more windows.
#pragma once

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/types.h>
#include <unistd.h>

namespace spheremap {

// The CPU time a child has used, in clock ticks; -1 if it cannot be read.
inline long cpuTicks(pid_t pid)
{
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    std::getline(in, line);
    const std::size_t name = line.rfind(')');  // the command name may hold spaces
    if (name == std::string::npos) return -1;
    std::istringstream fields(line.substr(name + 1));
    std::string field;
    long utime = -1, stime = -1;
    for (int number = 3; number <= 15 && fields >> field; ++number) {  // proc(5): utime 14, stime 15
        if (number == 14) utime = std::atol(field.c_str());
        if (number == 15) stime = std::atol(field.c_str());
    }
    return utime < 0 || stime < 0 ? -1 : utime + stime;
}

// How long the parent waits for a child. One that uses no CPU for a window (asleep, blocked:
// hung) is stopped at the window's end; one that still works is starved on a busy machine,
// not hung, and is given further windows, up to `windows` in all. Its CPU limit bounds its
// work either way.
class Patience {
public:
    using Clock = std::chrono::steady_clock;
    Patience(pid_t pid, int windowSeconds, int windows)
        : pid_(pid), window_(std::chrono::seconds(windowSeconds)), windowSeconds_(windowSeconds),
          windows_(windows), end_(Clock::now() + window_), cap_(Clock::now() + window_ * windows),
          ticksAtWindow_(cpuTicks(pid))
    {
    }
    // Milliseconds left (0 or less: over); moves the end on while the child works.
    long long leftMs()
    {
        const auto now = Clock::now();
        if (now >= end_ && end_ < cap_) {
            // At least 1 % of the window (and a tick): a woken sleeper uses next to none.
            const long ticks = cpuTicks(pid_);
            const long enough = std::max(1L, windowSeconds_ * sysconf(_SC_CLK_TCK) / 100);
            if (ticks >= 0 && ticksAtWindow_ >= 0 && ticks - ticksAtWindow_ >= enough) {
                end_ = std::min(cap_, now + window_);
                ticksAtWindow_ = ticks;
            }
        }
        // Rounded up: 0.3 ms left is not over (truncated, it was, and a working child was
        // stopped for "no progress" without its CPU time being looked at).
        return std::chrono::ceil<std::chrono::milliseconds>(end_ - now).count();
    }
    // Why the wait ended, for the one-line error.
    std::string why() const
    {
        if (end_ < cap_) return "made no progress for " + std::to_string(windowSeconds_) + " s";
        return "did not finish within " + std::to_string(windowSeconds_ * windows_) + " s";
    }

private:
    pid_t pid_;
    std::chrono::seconds window_;
    long windowSeconds_;
    int windows_;
    Clock::time_point end_, cap_;
    long ticksAtWindow_;
};

}  // namespace spheremap
