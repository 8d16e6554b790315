// What the input sources' tests share (test_inputs.cpp, test_touch_source.cpp): the lines
// a source says, the loop's polling of its descriptors, a try as an unprivileged user, and
// virtual devices through /dev/uinput where the machine has it (else those tests skip, and
// vm_kms runs them in its guest).
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include <libevdev/libevdev-uinput.h>
#include <libevdev/libevdev.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include "input.hpp"

namespace spheremap::testing {

struct Log {
    std::vector<std::string> lines;
    Warn warn()
    {
        return [this](const std::string& line) { lines.push_back(line); };
    }
    int count(const std::string& part) const
    {
        int n = 0;
        for (const std::string& line : lines) n += line.find(part) != std::string::npos;
        return n;
    }
    std::string all() const
    {
        std::string out;
        for (const std::string& line : lines) out += line + "\n";
        return out;
    }
};

inline double seconds()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// What the loop does: poll the source's fds and hand it the readable ones, until `done`
// or `limit` seconds have passed; `take` gets what each read appended.
inline void pumpEvents(InputSource& source, double limit, const std::function<bool()>& done,
                       const std::function<void(const InputEvents&)>& take)
{
    const double end = seconds() + limit;
    while (!done() && seconds() < end) {
        std::vector<pollfd> fds;
        for (const int fd : source.pollFds()) fds.push_back({fd, POLLIN, 0});
        if (poll(fds.data(), nfds_t(fds.size()), 50) <= 0) continue;
        for (const pollfd& p : fds)
            if (p.revents & (POLLIN | POLLHUP | POLLERR)) {
                InputEvents events;
                source.handleReadable(p.fd, seconds(), events);
                take(events);
            }
    }
}

// The keys' edges read meanwhile, added to `edges`.
inline void pump(InputSource& source, std::vector<ButtonEdge>& edges, double limit, const std::function<bool()>& done = [] { return false; })
{
    pumpEvents(source, limit, done, [&](const InputEvents& events) { edges.insert(edges.end(), events.edges.begin(), events.edges.end()); });
}

// The touch frames read meanwhile, added to `frames`.
inline void pump(InputSource& source, std::vector<TouchFrame>& frames, double limit, const std::function<bool()>& done = [] { return false; })
{
    pumpEvents(source, limit, done, [&](const InputEvents& events) { frames.insert(frames.end(), events.touches.begin(), events.touches.end()); });
}

// What `f` returns when run as nobody (uid and gid 65534), in a child; needs root.
inline std::string asNobody(const std::function<std::string()>& f)
{
    int pipeFds[2];
    if (pipe(pipeFds) != 0) return "no pipe";
    const pid_t child = fork();
    if (child == 0) {
        std::string message = "could not become nobody";
        if (setgid(65534) == 0 && setuid(65534) == 0) message = f();
        (void)!::write(pipeFds[1], message.data(), message.size());
        _exit(0);
    }
    ::close(pipeFds[1]);
    std::string message;
    char buffer[512];
    for (ssize_t n; (n = ::read(pipeFds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, size_t(n));
    ::close(pipeFds[0]);
    waitpid(child, nullptr, 0);
    return message;
}

inline bool isInotify(int fd)
{
    char target[64] = {};
    const std::string link = "/proc/self/fd/" + std::to_string(fd);
    return readlink(link.c_str(), target, sizeof target - 1) > 0 && std::string(target) == "anon_inode:inotify";
}

inline bool haveUinput() { return access("/dev/uinput", W_OK) == 0; }

inline std::string uniqueName(const std::string& what) { return "spheremap test " + what + " " + std::to_string(getpid()); }

// A virtual device made from a description (libevdev_new and libevdev_enable_*, taken and
// freed here): plugged in on construction, unplugged by unplug() or destruction.
class UinputDevice {
public:
    explicit UinputDevice(libevdev* description)
    {
        error_ = libevdev_uinput_create_from_device(description, LIBEVDEV_UINPUT_OPEN_MANAGED, &uinput_);
        libevdev_free(description);
    }
    ~UinputDevice() { unplug(); }
    UinputDevice(const UinputDevice&) = delete;
    UinputDevice& operator=(const UinputDevice&) = delete;

    int error() const { return error_; }
    std::string node() const
    {
        const char* node = uinput_ ? libevdev_uinput_get_devnode(uinput_) : nullptr;
        return node ? node : "";
    }
    void write(unsigned type, unsigned code, int value) { libevdev_uinput_write_event(uinput_, type, code, value); }
    void report() { write(EV_SYN, SYN_REPORT, 0); }
    void unplug()
    {
        if (uinput_) libevdev_uinput_destroy(uinput_);
        uinput_ = nullptr;
    }

private:
    libevdev_uinput* uinput_ = nullptr;
    int error_ = 0;
};

}  // namespace spheremap::testing
