#include "console.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>

#include <fcntl.h>
#include <linux/kd.h>
#include <sys/ioctl.h>
#include <unistd.h>

namespace spheremap {

namespace {

// What a fatal-signal handler needs to give the console back. The one process-wide
// variable here: a signal handler can reach nothing else.
struct Restore {
    volatile sig_atomic_t fd = -1;
    volatile sig_atomic_t keyboardMode = K_XLATE;
};
Restore restore;

void giveBack()
{
    const int fd = restore.fd;
    if (fd < 0) return;
    ioctl(fd, KDSKBMODE, int(restore.keyboardMode));
    ioctl(fd, KDSETMODE, KD_TEXT);  // fbcon draws again, cursor included
    restore.fd = -1;
}

void onFatalSignal(int signal)
{
    giveBack();
    std::signal(signal, SIG_DFL);
    raise(signal);  // die of it as we would have
}

// Not SIGHUP: that is a reload (the main loop reads it; app/kiosk/loop.hpp holdReloadSignal).
constexpr int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTERM, SIGINT};

// The VT to take: stdin if it is one (systemd's TTYPath=/StandardInput=tty), else /dev/tty.
int findVirtualTerminal(std::string& note)
{
    int mode = 0;
    if (isatty(STDIN_FILENO) && ioctl(STDIN_FILENO, KDGKBMODE, &mode) == 0) return dup(STDIN_FILENO);
    const int fd = open("/dev/tty", O_RDWR | O_CLOEXEC | O_NOCTTY);
    if (fd >= 0 && ioctl(fd, KDGKBMODE, &mode) == 0) return fd;
    if (fd >= 0) close(fd);
    note = isatty(STDIN_FILENO) ? "stdin is a terminal but not a virtual console (SSH?)" : "no virtual console on stdin";
    return -1;
}

}  // namespace

Console::Console()
{
    fd_ = findVirtualTerminal(note_);
    if (fd_ < 0) return;
    if (ioctl(fd_, KDGKBMODE, &savedKeyboardMode_) != 0) {  // nothing to restore it to: leave it all alone
        note_ = std::string("console: keyboard mode unreadable (") + std::strerror(errno) + "), left alone";
        close(fd_);
        fd_ = -1;
        return;
    }
    restore.keyboardMode = savedKeyboardMode_;
    restore.fd = fd_;
    for (const int signal : kFatalSignals) std::signal(signal, onFatalSignal);
    // Graphics mode stops fbcon drawing text and its cursor over our planes; K_OFF stops
    // key presses reaching whatever reads the VT.
    const bool graphics = ioctl(fd_, KDSETMODE, KD_GRAPHICS) == 0;
    const bool keysOff = ioctl(fd_, KDSKBMODE, K_OFF) == 0;
    note_ = std::string("console: ") + (graphics ? "graphics mode" : "graphics mode refused") + ", " +
            (keysOff ? "keyboard off" : "keyboard mode refused (" + std::string(std::strerror(errno)) + ")");
}

Console::~Console()
{
    if (fd_ < 0) return;
    giveBack();
    for (const int signal : kFatalSignals) std::signal(signal, SIG_DFL);
    close(fd_);
}

std::string Console::describe() const { return note_.empty() ? "console: untouched" : note_; }

}  // namespace spheremap
