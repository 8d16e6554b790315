// Keys typed on the terminal (a developer at a desk, or SSH): stdin in non-canonical,
// no-echo mode, each byte a press and a release at once (the keymap gives "tty:" keys
// no debounce). ISIG stays on so Ctrl-C still reaches the loop's signal fd.
#include <algorithm>
#include <cctype>
#include <cerrno>

#include <termios.h>
#include <unistd.h>

#include "inputs.hpp"

namespace spheremap {

namespace {

class TerminalSource final : public InputSource {
public:
    TerminalSource(std::vector<char> keys, const termios& saved, Warn warn)
        : keys_(std::move(keys)), saved_(saved), warn_(std::move(warn)) {}
    ~TerminalSource() override { tcsetattr(STDIN_FILENO, TCSANOW, &saved_); }
    TerminalSource(const TerminalSource&) = delete;
    TerminalSource& operator=(const TerminalSource&) = delete;

    std::string name() const override { return "terminal"; }
    std::vector<int> pollFds() const override
    {
        if (hungUp_) return {};
        return {STDIN_FILENO};
    }

    void handleReadable(int fd, double now, InputEvents& events) override
    {
        std::vector<ButtonEdge>& edges = events.edges;
        if (fd != STDIN_FILENO || hungUp_) return;
        char buffer[64];
        const ssize_t n = read(STDIN_FILENO, buffer, sizeof buffer);
        if (n < 0 && (errno == EINTR || errno == EAGAIN)) return;
        if (n <= 0) {
            // Readable with nothing to read: the terminal went away. Stop polling it, or
            // poll() would report the hang-up forever.
            hungUp_ = true;
            if (warn_) warn_("terminal: stdin closed; terminal keys off");
            return;
        }
        for (ssize_t i = 0; i < n; ++i) {
            // An escape sequence (arrow and function keys: ESC [ A ...) arrives in one
            // read; its letters are not key presses, so drop the rest of the read.
            if (buffer[i] == '\033') break;
            const char key = char(std::tolower(static_cast<unsigned char>(buffer[i])));
            if (std::find(keys_.begin(), keys_.end(), key) == keys_.end()) continue;
            const std::string input = InputName{InputName::Kind::Terminal, std::string(1, key)}.text();
            edges.push_back({input, true, now});
            edges.push_back({input, false, now});
        }
    }

private:
    std::vector<char> keys_;
    termios saved_;
    Warn warn_;
    bool hungUp_ = false;
};

}  // namespace

std::unique_ptr<InputSource> openTerminalSource(const std::vector<char>& keys, const Warn& warn)
{
    if (keys.empty() || !isatty(STDIN_FILENO)) return nullptr;
    // Changing a controlling terminal's modes from a background job stops us (SIGTTOU).
    // tcgetpgrp fails on a terminal that is not ours to control: no job control, no stop.
    const pid_t foreground = tcgetpgrp(STDIN_FILENO);
    if (foreground != -1 && foreground != getpgrp()) {
        if (warn) warn("terminal: running in the background; terminal keys off");
        return nullptr;
    }
    termios saved{};
    if (tcgetattr(STDIN_FILENO, &saved) != 0) return nullptr;
    termios raw = saved;
    raw.c_lflag &= ~tcflag_t(ICANON | ECHO);
    raw.c_cc[VMIN] = 1;  // read() only runs once poll() said readable, so it never waits
    raw.c_cc[VTIME] = 0;
    if (tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) {
        if (warn) warn("terminal: cannot set the terminal's mode; terminal keys off");
        return nullptr;
    }
    std::vector<char> lower;
    for (const char key : keys) lower.push_back(char(std::tolower(static_cast<unsigned char>(key))));
    return std::make_unique<TerminalSource>(std::move(lower), saved, warn);
}

}  // namespace spheremap
