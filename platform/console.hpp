// The text console under the kiosk: while we run, its cursor must not blink over the
// picture and keys must not leak to it (a shell login prompt would get them); it comes
// back on every exit — normal, SIGTERM/SIGINT, an exception, or a crash.
#pragma once

#include <string>

namespace spheremap {

class Console {
public:
    Console();  // takes the VT on stdin or /dev/tty, if either is one; else does nothing
    ~Console();
    Console(const Console&) = delete;
    Console& operator=(const Console&) = delete;

    std::string describe() const;  // for the log: what was taken, or why nothing
private:
    int fd_ = -1;
    int savedKeyboardMode_ = 0;
    std::string note_;
};

}  // namespace spheremap
