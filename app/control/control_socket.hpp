// The control socket's server side: a Unix stream socket (mode 0660), the peers it lets
// in (same uid, root, or the socket's group, checked with SO_PEERCRED), and the bounds
// that keep a bad client from stalling the show: a line length limit, a client limit,
// a deadline for each line and a cap on unread replies. Everything is non-blocking; it
// registers with the loop's reactor and passes each complete line to the handler.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <poll.h>

#include "errors.hpp"
#include "fd_io.hpp"
#include "reactor.hpp"

namespace spheremap {

class ControlSocket {
public:
    using Clock = std::chrono::steady_clock;
    // A line (without its newline) -> the reply (without its newline).
    using Handler = std::function<std::string(const std::string& line)>;
    struct Limits {
        std::size_t lineBytes = 512;
        std::size_t clients = 8;
        // A line must be whole this long after it began: the connection, or the reply to
        // the line before. Bytes of it arriving do not extend it: a client that trickles
        // a byte every few seconds would otherwise hold its slot for lineBytes times that
        // (34 minutes at 4 s a byte), and a few of them keep everyone else out. It is the
        // idle timeout as well: a silent client's line has begun and is not whole either,
        // so one deadline, one timer per client, covers both.
        std::chrono::milliseconds lineDeadline{10000};
        std::size_t unreadReplyBytes = 64 * 1024;  // a client that sends and never reads is dropped
    };

    // Binds and listens at `path`; a stale socket there (nobody listening) is replaced.
    // Throws InputError, one line, when it cannot (in use, not a socket, no directory).
    ControlSocket(std::filesystem::path path, Warn log, Limits limits);
    explicit ControlSocket(std::filesystem::path path, Warn log = {}) : ControlSocket(std::move(path), std::move(log), Limits{}) {}
    ~ControlSocket();  // closes every client and removes the socket file
    ControlSocket(const ControlSocket&) = delete;
    ControlSocket& operator=(const ControlSocket&) = delete;

    void onLine(Handler handler) { handler_ = std::move(handler); }
    const std::filesystem::path& path() const { return path_; }
    std::size_t clientCount() const { return clients_.size(); }

    // Registers the listener, the clients and their line deadlines with the loop's reactor.
    void attach(Reactor& reactor);
    // What attach() registers (tests drive them directly).
    std::vector<pollfd> pollFds() const;
    void handle(const pollfd& ready);
    // The nearest line deadline; handleDeadline() closes the clients past theirs (with
    // `error timeout: ...`). Steady time, as the loop's other timers.
    std::optional<Clock::time_point> nextDeadline() const;
    void handleDeadline(Clock::time_point now);

private:
    struct Client;
    void accept();
    void receive(Client& client);
    void flush(Client& client);
    bool allowed(int fd, std::string& who) const;

    std::filesystem::path path_;
    Warn log_;
    Limits limits_;
    Handler handler_;
    Fd listener_;
    unsigned groupId_ = 0;  // the socket file's group
    unsigned long inode_ = 0;  // ours, so the destructor removes only our own file
    std::vector<std::unique_ptr<Client>> clients_;
};

}  // namespace spheremap
