#include "ctl.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include "control.hpp"
#include "fd_io.hpp"
#include "log.hpp"

namespace spheremap {

std::string controlSocketPath(const std::string& setting)
{
    if (setting == "none") return {};
    if (!setting.empty()) return setting;
    const char* runtime = std::getenv("RUNTIME_DIRECTORY");  // "a:b" when the unit names several
    if (!runtime || !*runtime) return {};
    const std::string first(runtime, std::strcspn(runtime, ":"));
    return first + "/control";
}

namespace {

// "pid N (spheremap run --config ...)" for each show (`spheremap run`, or no command)
// running on this machine: one running without the socket asked for is told apart from no
// show at all.
std::string runningShows()
{
    std::string shows;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator("/proc", error)) {
        const std::string pid = entry.path().filename().string();
        if (pid.find_first_not_of("0123456789") != std::string::npos || pid == std::to_string(getpid())) continue;
        std::ifstream comm(entry.path() / "comm");
        std::string name;
        if (!std::getline(comm, name) || name != "spheremap") continue;
        std::ifstream cmdline(entry.path() / "cmdline");
        std::vector<std::string> args;
        for (std::string arg; std::getline(cmdline, arg, '\0');) args.push_back(arg);
        if (args.size() > 1 && args[1] != "run" && args[1].rfind("--", 0) != 0) continue;  // not a show
        std::string text = "spheremap";
        for (std::size_t i = 1; i < args.size() && i < 8; ++i) text += " " + args[i];
        shows += (shows.empty() ? "" : ", ") + ("pid " + pid + " (" + text + (args.size() > 8 ? " ...)" : ")"));
    }
    return shows;
}

}  // namespace

int runControlClient(const std::string& socketPath, const std::vector<std::string>& words)
{
    std::string line;
    for (const std::string& word : words) line += (line.empty() ? "" : " ") + word;
    if (const ParsedControl parsed = parseControlLine(line); !parsed.request) {
        logError("ctl: " + parsed.error.substr(6));  // without "error "
        return 2;
    }
    const Fd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (socketPath.empty() || socketPath.size() >= sizeof address.sun_path) {
        logError("ctl: --socket '" + socketPath + "': expected a path of 1 to " +
                 std::to_string(sizeof address.sun_path - 1) + " bytes");
        return 2;  // a usage error: nothing was tried
    }
    if (fd.get() < 0) {
        logError(std::string("ctl: cannot make a socket: ") + std::strerror(errno));
        return 1;
    }
    std::memcpy(address.sun_path, socketPath.data(), socketPath.size());
    // A show that does not answer within seconds is hung: say so rather than wait.
    const timeval timeout{5, 0};
    setsockopt(fd.get(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
    if (connect(fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        const int error = errno;
        const std::string what = std::string("ctl: cannot connect to ") + socketPath + ": " + std::strerror(error);
        if (const std::string shows = (error == ENOENT || error == ECONNREFUSED) ? runningShows() : ""; !shows.empty())
            logError(what + "; spheremap is running (" + shows + ") but does not listen there: start it with " +
                     "--control-socket " + socketPath + ", or set [control] socket in its settings");
        else if (error == ENOENT || error == ECONNREFUSED)
            logError(what + " (is spheremap running? the service listens on " + kDefaultControlSocket +
                     "; --socket PATH for another)");
        else if (error == EACCES || error == EPERM)
            logError(what + " (the socket is for its owner, its group and root: is the user in group spheremap? "
                            "sudo usermod -aG spheremap $USER, then log in again)");
        else logError(what);
        return 1;
    }
    const std::string request = line + "\n";
    std::string reply;
    char buffer[4096];
    bool sent = send(fd.get(), request.data(), request.size(), MSG_NOSIGNAL) == ssize_t(request.size());
    while (sent && reply.find('\n') == std::string::npos && reply.size() < 65536) {
        const ssize_t n = recv(fd.get(), buffer, sizeof buffer, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        reply.append(buffer, std::size_t(n));
    }
    const auto end = reply.find('\n');
    if (!sent || end == std::string::npos) {
        logError("ctl: " + socketPath + ": no reply" +
                 (errno == EAGAIN ? " within 5 s (the show may be hung: journalctl -u spheremap)" : std::string()));
        return 1;
    }
    reply.resize(end);
    if (reply.rfind("ok", 0) == 0) {
        if (reply.size() > 3) std::cout << reply.substr(3) << "\n";
        return 0;
    }
    logError("ctl: " + (reply.rfind("error ", 0) == 0 ? reply.substr(6) : reply));
    return 1;
}

}  // namespace spheremap
