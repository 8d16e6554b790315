#include "control_socket.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

namespace spheremap {

namespace {

int openSocket() { return socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0); }

sockaddr_un addressOf(const std::filesystem::path& path)
{
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, path.c_str(), path.native().size());
    return address;
}

// Someone listening there? A socket file left by a process that died is refused.
bool listening(const std::filesystem::path& path)
{
    const Fd probe(openSocket());
    const sockaddr_un address = addressOf(path);
    return connect(probe.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0 || errno == EAGAIN;
}

// The reply to a client being turned away; it may not read it, so one try, no waiting.
void sendAndForget(int fd, const std::string& line)
{
    const std::string text = line + "\n";
    [[maybe_unused]] const auto sent = send(fd, text.data(), text.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

// 10000 ms -> "10", 1500 ms -> "1.5".
std::string secondsText(std::chrono::milliseconds duration)
{
    const auto ms = duration.count();
    std::string text = std::to_string(ms / 1000);
    if (ms % 1000 != 0) {
        std::string fraction = std::to_string(1000 + ms % 1000).substr(1);
        fraction.erase(fraction.find_last_not_of('0') + 1);
        text += "." + fraction;
    }
    return text;
}

}  // namespace

struct ControlSocket::Client {
    explicit Client(int fd) : fd(fd) {}
    Fd fd;
    std::string in, out;
    // When the line being read began: the connection, then each reply. Not moved by
    // the bytes of the line itself (see Limits::lineDeadline).
    Clock::time_point lineBegan = Clock::now();
    bool closeAfterReply = false;  // after an oversized line or the peer's end
};

ControlSocket::ControlSocket(std::filesystem::path path, Warn log, Limits limits)
    : path_(std::move(path)), log_(std::move(log)), limits_(limits), listener_(openSocket())
{
    const std::string where = "control socket " + path_.string();
    if (listener_.get() < 0) throw InputError(where + ": socket() failed: " + std::strerror(errno));
    if (path_.empty() || path_.native().size() >= sizeof(sockaddr_un::sun_path))
        throw InputError(where + ": the path must be 1 to " + std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes long");
    const sockaddr_un address = addressOf(path_);
    auto bindIt = [&] { return bind(listener_.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0; };
    if (!bindIt()) {
        struct stat existing {};
        if (errno != EADDRINUSE)
            throw InputError(where + ": cannot create it: " + std::strerror(errno) +
                             (errno == ENOENT ? " (its folder must exist)" : " (check the folder's permissions)"));
        if (lstat(path_.c_str(), &existing) != 0 || !S_ISSOCK(existing.st_mode))
            throw InputError(where + ": the path exists and is not a socket (remove it or choose another path)");
        if (listening(path_))
            throw InputError(where + ": another program is listening there (is spheremap already running?)");
        unlink(path_.c_str());  // stale: left by a process that ended without removing it
        if (!bindIt()) throw InputError(where + ": cannot create it: " + std::strerror(errno));
    }
    // Owner and group only; connecting needs write permission on the file.
    struct stat mine {};
    if (chmod(path_.c_str(), 0660) != 0 || stat(path_.c_str(), &mine) != 0 || listen(listener_.get(), 16) != 0) {
        const int error = errno;
        unlink(path_.c_str());
        throw InputError(where + ": cannot set it up: " + std::strerror(error));
    }
    groupId_ = mine.st_gid;
    inode_ = mine.st_ino;
}

ControlSocket::~ControlSocket()
{
    struct stat now {};
    if (stat(path_.c_str(), &now) == 0 && now.st_ino == inode_) unlink(path_.c_str());
}

void ControlSocket::attach(Reactor& reactor)
{
    reactor.watch([this] { return pollFds(); }, [this](const pollfd& ready) { handle(ready); });
    reactor.timer([this] { return nextDeadline(); }, [this] { handleDeadline(Clock::now()); });
}

std::vector<pollfd> ControlSocket::pollFds() const
{
    std::vector<pollfd> fds{{listener_.get(), POLLIN, 0}};
    for (const auto& client : clients_)
        // After its last reply a client is only written to: its end keeps POLLIN ready.
        fds.push_back({client->fd.get(), short((client->closeAfterReply ? 0 : POLLIN) | (client->out.empty() ? 0 : POLLOUT)), 0});
    return fds;
}

// Same uid, root, or a member of the socket's group (primary or supplementary).
bool ControlSocket::allowed(int fd, std::string& who) const
{
    ucred peer{};
    socklen_t size = sizeof peer;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &peer, &size) != 0) {
        who = "a peer of unknown credentials";
        return false;
    }
    who = "uid " + std::to_string(peer.uid) + " gid " + std::to_string(peer.gid) + " (pid " + std::to_string(peer.pid) + ")";
    if (peer.uid == geteuid() || peer.uid == 0 || peer.gid == groupId_) return true;
    gid_t groups[256];
    socklen_t groupBytes = sizeof groups;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups, &groupBytes) == 0)
        return std::find(groups, groups + groupBytes / sizeof(gid_t), groupId_) != groups + groupBytes / sizeof(gid_t);
    return false;
}

void ControlSocket::accept()
{
    for (int i = 0; i < 16; ++i) {  // a burst of connections is taken in a few wake-ups, not all in one
        const int fd = accept4(listener_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) return;
        std::string who;
        if (!allowed(fd, who)) {
            sendAndForget(fd, "error permission denied (the socket's owner, its group and root only)");
            close(fd);
            if (log_) log_("control: refused " + who + ": not the service's user, group or root");
            continue;
        }
        if (clients_.size() >= limits_.clients) {
            sendAndForget(fd, "error busy: " + std::to_string(limits_.clients) + " clients connected already; try again");
            close(fd);
            continue;
        }
        clients_.push_back(std::make_unique<Client>(fd));
    }
}

void ControlSocket::receive(Client& client)
{
    char buffer[4096];
    const ssize_t n = recv(client.fd.get(), buffer, sizeof buffer, MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    if (n <= 0) {  // the peer's end (or an error): answer a half-written line, then close
        if (!client.in.empty()) client.out += "error incomplete line (end each command with a newline)\n";
        client.in.clear();
        client.closeAfterReply = true;
        client.lineBegan = Clock::now();  // a deadline for the peer to read that reply
        return;
    }
    client.in.append(buffer, std::size_t(n));
    std::size_t start = 0;
    for (std::size_t end; !client.closeAfterReply && (end = client.in.find('\n', start)) != std::string::npos; start = end + 1) {
        if (end - start > limits_.lineBytes) break;
        const std::string line = client.in.substr(start, end - start);
        client.out += (handler_ ? handler_(line) : std::string("error not ready")) + "\n";
    }
    client.in.erase(0, start);
    if (start > 0) client.lineBegan = Clock::now();  // answered: the next line begins now
    if (!client.closeAfterReply && client.in.size() > limits_.lineBytes) {
        client.out += "error line too long (at most " + std::to_string(limits_.lineBytes) + " bytes)\n";
        client.in.clear();
        client.closeAfterReply = true;
        client.lineBegan = Clock::now();
    }
}

void ControlSocket::flush(Client& client)
{
    while (!client.out.empty()) {
        const ssize_t n = send(client.fd.get(), client.out.data(), client.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
        if (n <= 0) {  // the peer is gone: nothing more to say to it
            client.out.clear();
            client.closeAfterReply = true;
            return;
        }
        client.out.erase(0, std::size_t(n));
    }
}

void ControlSocket::handle(const pollfd& ready)
{
    if (ready.fd == listener_.get()) {
        if (ready.revents & POLLIN) accept();
        return;
    }
    const auto it = std::find_if(clients_.begin(), clients_.end(), [&](const auto& c) { return c->fd.get() == ready.fd; });
    if (it == clients_.end()) return;
    Client& client = **it;
    if (ready.revents & (POLLIN | POLLHUP | POLLERR)) receive(client);
    flush(client);
    const bool flooding = client.out.size() > limits_.unreadReplyBytes;
    if (flooding && log_) log_("control: dropped a client that sends commands and does not read the replies");
    if (flooding || (ready.revents & POLLERR) || (client.closeAfterReply && client.out.empty())) clients_.erase(it);
}

std::optional<ControlSocket::Clock::time_point> ControlSocket::nextDeadline() const
{
    std::optional<Clock::time_point> next;
    for (const auto& client : clients_)
        if (const auto due = client->lineBegan + limits_.lineDeadline; !next || due < *next) next = due;
    return next;
}

void ControlSocket::handleDeadline(Clock::time_point now)
{
    std::erase_if(clients_, [&](const auto& client) {
        if (now < client->lineBegan + limits_.lineDeadline) return false;
        // After the replies still queued, so a reply the peer has half read stays whole;
        // one try, no waiting: what it has not made room for is lost with the connection.
        // A client already closing (its last reply unread all this time) gets no more.
        if (!client->closeAfterReply)
            client->out += "error timeout: no complete line within " + secondsText(limits_.lineDeadline) + " s; closing\n";
        flush(*client);
        return true;
    });
}

}  // namespace spheremap
