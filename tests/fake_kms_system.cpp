// The fake's state, and the libc calls it answers for its card and its terminal: open,
// close, dup, isatty, ioctl (the VT's KD* requests), access (no udev daemon, so the
// display re-probes on a timer instead of listening) and the /dev/dri listing. Anything
// else goes to the real call.
#include "fake_kms.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>

#include <dirent.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

extern "C" {
int __real_open(const char* path, int flags, ...);
int __real_close(int fd);
int __real_dup(int fd);
int __real_isatty(int fd);
int __real_ioctl(int fd, unsigned long request, ...);
int __real_access(const char* path, int mode);
DIR* __real_opendir(const char* path);
dirent* __real_readdir(DIR* dir);
int __real_closedir(DIR* dir);
}

namespace spheremap::fake {

namespace {
Kms* current = nullptr;  // the wrapped C calls cannot carry a pointer: one fake at a time

// The listing of /dev/dri: a render node and a folder beside the card, as on a Pi.
struct Listing {
    int next = 0;
    dirent entry{};
};
const char* const kDriEntries[] = {".", "..", "by-path", "renderD128", "card0"};
}  // namespace

Kms::Kms()
{
    if (current) std::abort();
    current = this;
}
Kms::~Kms()
{
    for (auto& [fd, what] : fds) __real_close(fd);
    current = nullptr;
}

Kms* Kms::installed() { return current; }

Kms& Kms::active()
{
    if (!current) {
        std::fputs("fake_kms: a wrapped DRM/GBM/EGL call with no fake installed\n", stderr);
        std::abort();
    }
    return *current;
}

bool Kms::fails(const std::string& step)
{
    if (!injecting) return false;
    if (!calls.count(step)) steps.push_back(step);
    const int n = ++calls[step];
    if (step != failStep || n != failOccurrence) return false;
    injected = true;
    event("FAILED " + step + "#" + std::to_string(n));
    return true;
}

int Kms::openFd(const std::string& what)
{
    const int fd = __real_open("/dev/null", O_RDWR | O_CLOEXEC);
    if (fd >= 0) fds[fd] = what;
    return fd;
}

bool Kms::isCard(int fd) const
{
    const auto found = fds.find(fd);
    return found != fds.end() && found->second.rfind("/dev/dri/", 0) == 0;
}

int indexOf(const std::vector<std::string>& events, const std::string& event, int from)
{
    for (std::size_t i = std::size_t(std::max(from, 0)); i < events.size(); ++i)
        if (events[i] == event) return int(i);
    return -1;
}

}  // namespace spheremap::fake

using spheremap::fake::Kms;

namespace {

bool isTty(Kms& kms, int fd)
{
    const auto found = kms.fds.find(fd);
    return found != kms.fds.end() && found->second == "tty";
}

const char* keyboardName(int mode)
{
    switch (mode) {
    case K_RAW: return "K_RAW";
    case K_XLATE: return "K_XLATE";
    case K_MEDIUMRAW: return "K_MEDIUMRAW";
    case K_UNICODE: return "K_UNICODE";
    case K_OFF: return "K_OFF";
    default: return "K_?";
    }
}

// The VT's requests, on stdin (when it is the fake VT) or the terminal the console took.
int ttyIoctl(Kms& kms, int fd, unsigned long request, void* argument)
{
    const auto value = int(reinterpret_cast<std::uintptr_t>(argument));
    switch (request) {
    case KDGKBMODE:
        if (kms.fails(fd == STDIN_FILENO ? "ioctl KDGKBMODE stdin" : "ioctl KDGKBMODE")) return errno = EINVAL, -1;
        *static_cast<int*>(argument) = kms.ttyKeyboard;
        return 0;
    case KDSETMODE: {
        const std::string call = std::string("KDSETMODE ") + (value == KD_TEXT ? "KD_TEXT" : "KD_GRAPHICS");
        if (kms.fails("ioctl " + call)) return errno = EPERM, -1;
        kms.ttyCalls.push_back(call);
        kms.event(call);
        kms.ttyMode = value;
        return 0;
    }
    case KDSKBMODE: {
        const std::string call = std::string("KDSKBMODE ") + keyboardName(value);
        if (kms.fails("ioctl " + call)) return errno = EPERM, -1;
        kms.ttyCalls.push_back(call);
        kms.ttyKeyboard = value;
        return 0;
    }
    default:
        kms.misuse("ioctl " + std::to_string(request) + " on the terminal");
        return errno = ENOTTY, -1;
    }
}

}  // namespace

extern "C" {

int __wrap_open(const char* path, int flags, ...)
{
    mode_t mode = 0;
    if (flags & (O_CREAT | O_TMPFILE)) {
        va_list arguments;
        va_start(arguments, flags);
        mode = va_arg(arguments, mode_t);
        va_end(arguments);
    }
    Kms* kms = Kms::installed();
    if (!kms) return __real_open(path, flags, mode);
    const std::string name = path;
    if (name == "/dev/dri/card0") {
        if (kms->fails("open " + name)) return errno = EACCES, -1;
        const int fd = kms->openFd(name);
        kms->event("open " + name);
        if (kms->heldByAnother && kms->heldForOpens > 0 && ++kms->cardOpens > kms->heldForOpens) kms->heldByAnother = false;
        if (!kms->heldByAnother) kms->masters.insert(fd);
        return fd;
    }
    if (name.rfind("/dev/dri/", 0) == 0) return errno = ENOENT, -1;
    if (name == "/dev/tty") return errno = ENXIO, -1;  // no controlling terminal besides stdin
    return __real_open(path, flags, mode);
}

int __wrap_close(int fd)
{
    Kms* kms = Kms::installed();
    if (!kms || !kms->fds.count(fd)) return __real_close(fd);
    const std::string what = kms->fds[fd];
    if (kms->isCard(fd)) {
        // Closing the card drops DRM master; the kernel frees what is left, but a kiosk that
        // changes modes must not pile them up.
        if (!kms->framebuffers.empty()) kms->misuse(what + " closed with framebuffers left");
        if (!kms->blobs.empty()) kms->misuse(what + " closed with property blobs left");
        for (const auto& [object, kind] : kms->live)
            if (kind == "gbm_device") kms->misuse(what + " closed under a live gbm_device");
        kms->modeset = false;
    }
    kms->event("close " + what);
    kms->fds.erase(fd);
    if (kms->masters.erase(fd) && kms->childKeepsClosedMaster) kms->heldByAnother = true;
    return __real_close(fd);
}

int __wrap_dup(int fd)
{
    Kms* kms = Kms::installed();
    if (!kms || fd != STDIN_FILENO || !kms->virtualConsole) return __real_dup(fd);
    if (kms->fails("dup stdin")) return errno = EMFILE, -1;
    kms->event("open tty");
    return kms->openFd("tty");
}

int __wrap_isatty(int fd)
{
    Kms* kms = Kms::installed();
    if (!kms || fd != STDIN_FILENO) return __real_isatty(fd);
    if (kms->virtualConsole) return 1;
    return errno = ENOTTY, 0;
}

int __wrap_ioctl(int fd, unsigned long request, ...)
{
    va_list arguments;
    va_start(arguments, request);
    void* argument = va_arg(arguments, void*);
    va_end(arguments);
    Kms* kms = Kms::installed();
    if (kms && (isTty(*kms, fd) || (fd == STDIN_FILENO && kms->virtualConsole))) return ttyIoctl(*kms, fd, request, argument);
    if (kms && kms->isCard(fd)) {
        kms->misuse("raw ioctl " + std::to_string(request) + " on the card");
        return errno = EINVAL, -1;
    }
    if (kms && fd == STDIN_FILENO) return errno = ENOTTY, -1;
    return __real_ioctl(fd, request, argument);
}

int __wrap_access(const char* path, int mode)
{
    if (Kms::installed() && std::strcmp(path, "/run/udev/control") == 0) return errno = ENOENT, -1;
    return __real_access(path, mode);
}

DIR* __wrap_opendir(const char* path)
{
    Kms* kms = Kms::installed();
    if (!kms || std::strcmp(path, "/dev/dri") != 0) return __real_opendir(path);
    if (kms->fails("opendir /dev/dri")) return errno = ENOENT, nullptr;
    return reinterpret_cast<DIR*>(kms->acquire<spheremap::fake::Listing>("DIR"));
}

dirent* __wrap_readdir(DIR* dir)
{
    Kms* kms = Kms::installed();
    if (!kms || !kms->live.count(dir)) return __real_readdir(dir);
    auto* listing = reinterpret_cast<spheremap::fake::Listing*>(dir);
    if (listing->next >= int(std::size(spheremap::fake::kDriEntries))) return nullptr;
    std::snprintf(listing->entry.d_name, sizeof listing->entry.d_name, "%s", spheremap::fake::kDriEntries[listing->next++]);
    return &listing->entry;
}

int __wrap_closedir(DIR* dir)
{
    Kms* kms = Kms::installed();
    if (!kms || !kms->live.count(dir)) return __real_closedir(dir);
    kms->release(reinterpret_cast<spheremap::fake::Listing*>(dir), "DIR");
    return 0;
}

}  // extern "C"
