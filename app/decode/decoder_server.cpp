#include "decoder_server.hpp"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "decoder_child.hpp"
#include "decoder_faults.hpp"
#include "decoder_patience.hpp"
#include "fd_io.hpp"
#include "image.hpp"

extern char** environ;

namespace spheremap {

namespace fs = std::filesystem;

namespace {

constexpr int kControlFd = 3;            // the server's socket to the show
constexpr std::size_t kMaxRequest = 8192;  // the child's arguments, a path among them

// The child's environment: ours, with malloc asked to back large blocks with transparent
// huge pages. A decoder fills tens of MB it has just allocated, and one fault per 2 MB
// instead of per 4 KB was over a quarter of a large mesh's decoding time here (a VM: ~10 us a
// fault). Kernels without them, and glibc before 2.35, ignore it.
std::vector<std::string> childEnvironment()
{
    constexpr std::string_view kTunables = "GLIBC_TUNABLES=";
    std::vector<std::string> environment;
    std::string tunables = "glibc.malloc.hugetlb=1";
    for (char** entry = environ; *entry; ++entry) {
        const std::string_view text = *entry;
        if (text.starts_with(kTunables)) tunables = std::string(text.substr(kTunables.size())) + ":" + tunables;
        else environment.emplace_back(text);
    }
    environment.push_back(std::string(kTunables) + tunables);
    return environment;
}

std::vector<char*> pointers(std::vector<std::string>& strings)
{
    std::vector<char*> result;
    for (auto& s : strings) result.push_back(s.data());
    result.push_back(nullptr);
    return result;
}

// One buffer, with room for one descriptor beside it (SCM_RIGHTS).
struct FdMessage {
    iovec data;
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
    msghdr header{};
    FdMessage(void* bytes, std::size_t size) : data{bytes, size}
    {
        header.msg_iov = &data;
        header.msg_iovlen = 1;
        header.msg_control = control;
        header.msg_controllen = sizeof control;
    }
    FdMessage(const FdMessage&) = delete;  // it points into itself
    FdMessage& operator=(const FdMessage&) = delete;
};

bool sendWithFd(int socket, const std::string& text, int fd)
{
    FdMessage message(const_cast<char*>(text.data()), text.size());
    cmsghdr* header = CMSG_FIRSTHDR(&message.header);
    header->cmsg_level = SOL_SOCKET;
    header->cmsg_type = SCM_RIGHTS;
    header->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(header), &fd, sizeof fd);
    for (;;) {
        const ssize_t sent = sendmsg(socket, &message.header, MSG_NOSIGNAL);
        if (sent < 0 && errno == EINTR) continue;
        return sent == ssize_t(text.size());
    }
}

// The message's bytes (0: the show is gone) and the descriptor beside it (-1: none).
ssize_t receiveWithFd(int socket, char* text, std::size_t size, int& fd)
{
    fd = -1;
    FdMessage message(text, size);
    ssize_t got;
    do got = recvmsg(socket, &message.header, MSG_CMSG_CLOEXEC);
    while (got < 0 && errno == EINTR);
    for (cmsghdr* header = CMSG_FIRSTHDR(&message.header); header; header = CMSG_NXTHDR(&message.header, header))
        if (header->cmsg_level == SOL_SOCKET && header->cmsg_type == SCM_RIGHTS && header->cmsg_len == CMSG_LEN(sizeof(int)))
            std::memcpy(&fd, CMSG_DATA(header), sizeof fd);
    if (message.header.msg_flags & MSG_TRUNC) got = -1;  // longer than any request: refused
    return got;
}

// Waits (up to a second) until the threads the libraries started are asleep: one caught
// starting up or ending may hold a lock, which a copy of this process would hold for ever.
void waitForQuietThreads()
{
    const std::string self = std::to_string(gettid());
    for (int tries = 0; tries < 200; ++tries) {
        bool quiet = true;
        std::error_code error;
        for (const auto& task : fs::directory_iterator("/proc/self/task", error)) {
            if (task.path().filename() == self) continue;
            std::ifstream in(task.path() / "stat");
            std::string line;
            std::getline(in, line);
            const std::size_t name = line.rfind(')');
            if (name != std::string::npos && name + 2 < line.size() && line[name + 2] != 'S') quiet = false;
        }
        if (quiet) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

// Starts the decoder child for `args`, replying on `replyPipe`: a copy of this process (its
// libraries loaded) that is the show's own child. fork() here, as the libraries have started
// threads (log4cplus's pool, through OpenImageIO) and only glibc's fork makes a copy of such a
// process safe; the copy forks the child and leaves at once, so the orphan goes to the show,
// a subreaper (launch()), before this one replies (the copy is reaped first). Returns the
// child's pid, or -errno.
std::int32_t startChild(std::vector<std::string>& args, int replyPipe)
{
    int report[2];
    if (pipe2(report, O_CLOEXEC) != 0) return -errno;
    const pid_t show = getppid();
    const pid_t middle = fork();
    if (middle == 0) {
        const pid_t self = getpid();
        const pid_t child = fork();
        if (child == 0) {
            // Adopted once the middle leaves, by the show's first live thread: its main one,
            // which lives as long as the show. Its end is the death signal's (asked for only
            // now: asked for sooner, the middle's exit would send it).
            while (getppid() == self) std::this_thread::sleep_for(std::chrono::microseconds(100));
            prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);
            if (getppid() != show) _exit(1);  // the show ended meanwhile
            dup2(replyPipe, 1);
            std::vector<char*> argv = pointers(args);
            _exit(runDecoderChild(int(args.size()), argv.data(), false));
        }
        const std::int32_t started = child > 0 ? std::int32_t(child) : -errno;
        _exit(write(report[1], &started, sizeof started) == sizeof started ? 0 : 1);
    }
    close(report[1]);
    std::int32_t started = -errno;
    if (middle > 0) {
        if (!readAll(report[0], &started, sizeof started)) started = -EIO;
        while (waitpid(middle, nullptr, 0) < 0 && errno == EINTR) {
        }
    }
    close(report[0]);
    return started;
}

}  // namespace

pid_t spawnDecoderProcess(const fs::path& executable, const std::vector<std::string>& args, int output, int control)
{
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    if (output >= 0) posix_spawn_file_actions_adddup2(&actions, output, 1);
    else posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    if (control >= 0) posix_spawn_file_actions_adddup2(&actions, control, kControlFd);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attributes, &none);  // the loop may block signals it reads itself
    posix_spawnattr_setsigdefault(&attributes, &all);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    std::vector<std::string> argv = args, environment = childEnvironment();
    pid_t pid = -1;
    const int error = posix_spawn(&pid, executable.c_str(), &actions, &attributes, pointers(argv).data(),
                                  pointers(environment).data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (error != 0) throw std::runtime_error("cannot start the decoder " + executable.string() + ": " + std::strerror(error));
    return pid;
}

bool DecoderServer::launch(const fs::path& executable)
{
    // The server's children are orphaned at birth (startChild): as a subreaper this process
    // adopts them, waits for them and reads their CPU time as for a child it started.
    if (prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0) return false;
    int ends[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, ends) != 0) return false;
    try {
        pid_ = spawnDecoderProcess(executable, {"spheremap", "decode-server", std::to_string(idleSeconds_)}, -1, ends[1]);
    } catch (const std::runtime_error&) {
        close(ends[0]);
        close(ends[1]);
        return false;
    }
    close(ends[1]);
    socket_ = ends[0];
    executable_ = executable;
    ++started_;
    // Reaped by a thread of its own the moment it leaves, so no zombie stays behind an idle
    // server. It takes no signals: they are the loop's.
    exited_ = std::make_shared<std::atomic<bool>>(false);
    sigset_t all, previous;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &previous);
    std::thread([pid = pid_, exited = exited_] {
        while (waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
        }
        *exited = true;
    }).detach();
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    return true;
}

void DecoderServer::stop()
{
    if (socket_ >= 0) close(socket_);  // it leaves when it reads the end
    socket_ = -1;
    pid_ = -1;
}

std::optional<DecoderServer::Started> DecoderServer::start(const fs::path& executable, const std::vector<std::string>& args)
{
    std::string text;
    for (const auto& arg : args) text += arg + '\0';
    if (text.size() > kMaxRequest) return std::nullopt;
    const std::lock_guard lock(mutex_);
    for (int attempt = 0; attempt < 2 && !refused_; ++attempt) {
        if (pid_ < 0 || *exited_ || executable_ != executable) {
            stop();
            if (!launch(executable)) {
                refused_ = true;
                break;
            }
        }
        int pipeEnds[2];
        if (pipe2(pipeEnds, O_CLOEXEC) != 0) return std::nullopt;
        // A reply of tens of MB through the default 64 KB pipe is hundreds of wake-ups each
        // way; 1 MB (pipe-max-size's default) makes it a few dozen. Best effort.
        fcntl(pipeEnds[0], F_SETPIPE_SZ, 1 << 20);
        const bool sent = sendWithFd(socket_, text, pipeEnds[1]);
        close(pipeEnds[1]);
        // Its reply: the child's pid, or -errno. The first image asked for waits for the
        // module to load, so the wait is the decoder's (hung: no CPU for a window).
        std::int32_t reply = 0;
        bool replied = false, ended = !sent;
        Patience patience(pid_, 30, 6);
        while (!replied && !ended) {
            const long long left = patience.leftMs();
            if (left <= 0) break;
            pollfd ready{socket_, POLLIN, 0};
            if (poll(&ready, 1, int(std::min<long long>(left, 1000))) <= 0) continue;
            const ssize_t got = recv(socket_, &reply, sizeof reply, 0);
            if (got < 0 && errno == EINTR) continue;
            replied = got == ssize_t(sizeof reply);
            ended = !replied;
        }
        if (replied && reply > 0) return Started{pid_t(reply), pipeEnds[0]};
        close(pipeEnds[0]);
        if (ended) {  // it left (idle) as the request went out: another one
            stop();
            continue;
        }
        // Hung, or it cannot start children here (fork refused): the show starts them.
        if (!replied && !*exited_) kill(pid_, SIGKILL);  // not once reaped: the pid may be another's
        stop();
        refused_ = true;
    }
    return std::nullopt;
}

// The server leaves when it reads its socket's end; the show waits for that, so it is never
// left behind to be init's (a VM test's init shell lost a line of input to its end).
DecoderServer::~DecoderServer() { shutDown(); }

void DecoderServer::shutDown()
{
    const std::lock_guard lock(mutex_);
    const pid_t pid = pid_;
    const auto exited = exited_;
    stop();
    if (pid <= 0 || !exited) return;
    auto waitForExit = [&](int milliseconds) {
        for (int waited = 0; waited < milliseconds && !*exited; waited += 5)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
    };
    waitForExit(2000);
    if (*exited) return;
    kill(pid, SIGKILL);
    waitForExit(1000);
}

void DecoderServer::setIdleSeconds(int seconds)
{
    const std::lock_guard lock(mutex_);
    idleSeconds_ = seconds;
    stop();  // the next one takes it
}

int DecoderServer::serversStarted() const
{
    const std::lock_guard lock(mutex_);
    return started_;
}

pid_t DecoderServer::serverPid() const
{
    const std::lock_guard lock(mutex_);
    return pid_;
}

int runDecoderServer(int argc, char** argv)
{
    if (argc != 3) return 2;
    const int idleSeconds = std::atoi(argv[2]);
    // No death signal: it would come when the show's thread that started this one ends.
    // The show's end closes its socket, and this one leaves.
    bool moduleTried = false;
    for (;;) {
        pollfd request{kControlFd, POLLIN, 0};
        const int ready = poll(&request, 1, idleSeconds * 1000);
        if (ready < 0 && errno == EINTR) continue;
        if (ready <= 0) return 0;  // idle: the show starts another when it needs one
        char text[kMaxRequest];
        int replyPipe = -1;
        const ssize_t size = receiveWithFd(kControlFd, text, sizeof text, replyPipe);
        if (size == 0) return 0;  // the show closed its end
        std::vector<std::string> args;
        for (std::size_t at = 0; size > 0 && at < std::size_t(size);) {
            const std::size_t end = std::string_view(text + at, std::size_t(size) - at).find('\0');
            if (end == std::string_view::npos) break;
            args.emplace_back(text + at, end);
            at += end + 1;
        }
        std::int32_t reply = -EINVAL;
        if (replyPipe >= 0 && args.size() >= 5) {
            const std::string& kind = args[2];
            if (!moduleTried && (kind == "image" || kind == "float-image")) {
                moduleTried = true;
                configureImageLibrary(1);
                try {
                    loadImageModule();
                } catch (const InputError&) {  // each child says so, as a child started alone does
                }
                waitForQuietThreads();
            }
            const DecoderFaults* faults = decoderFaults();  // none in the product
            reply = faults && faults->refusesToStart(args[4]) ? -EPERM : startChild(args, replyPipe);
        }
        if (replyPipe >= 0) close(replyPipe);
        if (write(kControlFd, &reply, sizeof reply) != sizeof reply) return 0;
    }
}

}  // namespace spheremap
