#include "decoder.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <functional>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <seccomp.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fd_io.hpp"
#include "image_codec.hpp"
#include "mesh_cache.hpp"
#include "texture_cache.hpp"

extern char** environ;

namespace spheremap {

namespace fs = std::filesystem;

namespace {

// The reply: this header, then `payloadBytes` of pixels, vertices + indices, or a message.
enum class Status : std::uint32_t { Ok = 0, Refused = 1, ModuleMissing = 2 };
struct ReplyHeader {
    char magic[4] = {'S', 'M', 'D', '1'};
    Status status = Status::Ok;
    std::uint64_t first = 0;   // image width, or vertex count
    std::uint64_t second = 0;  // image height, or index count
    std::uint64_t flags = 0;   // mesh: 1 if closed
    std::uint64_t payloadBytes = 0;
};
constexpr std::uint64_t kMaxMessage = 4096;

const char* misbehaviourName(Misbehaviour m)
{
    switch (m) {
    case Misbehaviour::Crash: return "crash";
    case Misbehaviour::Spin: return "spin";
    case Misbehaviour::Sleep: return "sleep";
    case Misbehaviour::Flood: return "flood";
    case Misbehaviour::Escape: return "escape";
    default: return "none";
    }
}

struct DecoderSetting {
    fs::path executable;
};
DecoderSetting& decoderSetting()
{
    static DecoderSetting setting;  // process-wide, like the image module it stands in for
    return setting;
}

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

// The running child; killed and reaped on every way out.
class Child {
public:
    Child(const fs::path& executable, const std::vector<std::string>& args)
    {
        int fds[2];
        if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
        output_ = fds[0];
        // A reply of tens of MB through the default 64 KB pipe is hundreds of wake-ups each
        // way; 1 MB (pipe-max-size's default) makes it a few dozen. Best effort.
        fcntl(fds[0], F_SETPIPE_SZ, 1 << 20);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
        posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
        posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
        posix_spawnattr_t attributes;
        posix_spawnattr_init(&attributes);
        sigset_t none, all;
        sigemptyset(&none);
        sigfillset(&all);
        posix_spawnattr_setsigmask(&attributes, &none);   // the loop may block signals it reads itself
        posix_spawnattr_setsigdefault(&attributes, &all);
        posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
        std::vector<char*> argv;
        for (const auto& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
        argv.push_back(nullptr);
        std::vector<std::string> environment = childEnvironment();
        std::vector<char*> envp;
        for (auto& entry : environment) envp.push_back(entry.data());
        envp.push_back(nullptr);
        const int error = posix_spawn(&pid_, executable.c_str(), &actions, &attributes, argv.data(), envp.data());
        posix_spawn_file_actions_destroy(&actions);
        posix_spawnattr_destroy(&attributes);
        close(fds[1]);
        if (error != 0) {
            pid_ = -1;
            throw std::runtime_error("cannot start the decoder " + executable.string() + ": " + std::strerror(error));
        }
    }
    ~Child()
    {
        if (output_ >= 0) close(output_);
        if (pid_ > 0) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }
    Child(const Child&) = delete;
    Child& operator=(const Child&) = delete;

    int output() const { return output_; }

    // Waits for the exit until `deadline`, then kills it. Returns the wait status, and
    // whether it had to be killed.
    int finish(std::chrono::steady_clock::time_point deadline, bool& killed)
    {
        killed = false;
        int status = 0;
        for (;;) {
            const pid_t done = waitpid(pid_, &status, WNOHANG);
            if (done == pid_ || (done < 0 && errno != EINTR)) break;
            if (std::chrono::steady_clock::now() >= deadline) {
                kill(pid_, SIGKILL);
                waitpid(pid_, &status, 0);
                killed = true;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        pid_ = -1;
        return status;
    }

private:
    pid_t pid_ = -1;
    int output_ = -1;
};

enum class ReadResult { Done, Eof, TimedOut };

// Reads exactly `size` bytes before `deadline`.
ReadResult readUntil(int fd, void* data, std::size_t size, std::chrono::steady_clock::time_point deadline)
{
    auto* at = static_cast<char*>(data);
    while (size > 0) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return ReadResult::TimedOut;
        pollfd p{fd, POLLIN, 0};
        const int ready = poll(&p, 1, int(std::min<long long>(left.count(), 1000)));
        if (ready < 0 && errno == EINTR) continue;
        if (ready <= 0) continue;
        const ssize_t n = read(fd, at, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return ReadResult::Eof;
        at += n;
        size -= std::size_t(n);
    }
    return ReadResult::Done;
}

std::string describeEnd(int status, bool killed, const DecoderLimits& limits)
{
    if (killed) return "the decoder did not finish within " + std::to_string(limits.wallSeconds) + " s and was stopped";
    if (WIFSIGNALED(status)) {
        const int signal = WTERMSIG(status);
        if (signal == SIGXCPU)
            return "the decoder used more than " + std::to_string(limits.cpuSeconds) + " s of CPU and was stopped";
        if (signal == SIGKILL)
            return "the decoder was killed (past its " + std::to_string(limits.cpuSeconds) + " s of CPU, or out of memory)";
        if (signal == SIGSYS) return "the decoder tried something it may not (a forbidden system call) and was stopped";
        return std::string("the decoder crashed (") + sigabbrev_np(signal) + ", " + strsignal(signal) + ")";
    }
    if (WIFEXITED(status)) return "the decoder failed (exit status " + std::to_string(WEXITSTATUS(status)) + ")";
    return "the decoder failed";
}

// Where an accepted reply's payload goes: the caller's own arrays, sized from the header,
// so the payload is read straight into its final place (no staging buffer, no copy).
using Destination = std::vector<std::pair<void*, std::size_t>>;

// Asks for transparent huge pages under a large block not touched yet (as the child's
// malloc does, see childEnvironment). Advice only: whatever the kernel says, nothing changes
// but the number of page faults.
void adviseHugePages(void* data, std::size_t bytes)
{
    if (bytes < (std::size_t(4) << 20)) return;  // a small mesh: few faults to save
    const auto page = std::uintptr_t(sysconf(_SC_PAGESIZE));
    const std::uintptr_t start = (std::uintptr_t(data) + page - 1) & ~(page - 1);
    const std::uintptr_t end = (std::uintptr_t(data) + bytes) & ~(page - 1);
    if (end > start) madvise(reinterpret_cast<void*>(start), end - start, MADV_HUGEPAGE);
}

// Runs the child, reads its payload into what `receive` gives for the validated header and
// returns the header, or throws InputError.
ReplyHeader runChild(const fs::path& executable, const std::string& kind, const fs::path& file,
                     const DecoderLimits& limits, Misbehaviour misbehaviour,
                     const std::function<bool(const ReplyHeader&)>& consistent,
                     const std::function<Destination(const ReplyHeader&)>& receive)
{
    using Clock = std::chrono::steady_clock;
    const std::string name = file.string();
    const auto deadline = Clock::now() + std::chrono::seconds(limits.wallSeconds);
    Child child(executable, {"spheremap", "decode-child", kind, name, misbehaviourName(misbehaviour),
                             std::to_string(limits.addressSpaceBytes), std::to_string(limits.cpuSeconds),
                             std::to_string(limits.maxOutputBytes)});
    auto failure = [&](const std::string& why) {
        return InputError(name + ": " + why + "; the file may be damaged or hostile (re-export it)");
    };
    // The pipe ended early or the time ran out: say how the child ended.
    auto ended = [&](ReadResult result) {
        bool killed = false;
        const int status = child.finish(result == ReadResult::TimedOut ? Clock::now() : deadline, killed);
        return failure(describeEnd(status, killed || result == ReadResult::TimedOut, limits));
    };
    ReplyHeader header;
    if (const auto got = readUntil(child.output(), &header, sizeof header, deadline); got != ReadResult::Done) throw ended(got);
    const bool isMessage = header.status != Status::Ok;
    if (std::memcmp(header.magic, "SMD1", 4) != 0) throw failure("the decoder's reply is garbled");
    if (header.payloadBytes > (isMessage ? kMaxMessage : limits.maxOutputBytes))
        throw failure("the decoder's output is larger than its limit (" + std::to_string(limits.maxOutputBytes >> 20) + " MB)");
    if (!isMessage && !consistent(header)) throw failure("the decoder's reply is inconsistent");
    // Bounded by the checks above; the destination's sizes add up to the payload's.
    std::string message(isMessage ? std::size_t(header.payloadBytes) : 0, '\0');
    const Destination destination = isMessage ? Destination{{message.data(), message.size()}} : receive(header);
    std::uint64_t received = 0;
    for (const auto& [data, size] : destination) {
        if (const auto got = readUntil(child.output(), data, size, deadline); got != ReadResult::Done) throw ended(got);
        received += size;
    }
    if (received != header.payloadBytes) throw std::logic_error("decoder reply: destination of the wrong size");
    char extra;  // nothing may follow the reply; a child that lingers after it is stopped
    const auto grace = std::min(deadline, Clock::now() + std::chrono::seconds(2));
    if (readUntil(child.output(), &extra, 1, grace) == ReadResult::Done) throw failure("the decoder wrote more than its reply");
    bool killed = false;
    child.finish(grace, killed);
    if (header.status != Status::Ok) {
        // The child's words: one line, naming the file.
        std::string text = std::move(message);
        for (char& c : text)
            if (static_cast<unsigned char>(c) < 0x20) c = ' ';
        if (text.find(name) == std::string::npos) text = name + ": " + text;
        if (header.status == Status::ModuleMissing) throw ImageModuleMissing(text, true);
        throw InputError(text);
    }
    return header;
}

// --- the child's side ---

void applyLimits(const DecoderLimits& limits)
{
    auto limit = [](int resource, rlim_t soft, rlim_t hard) {
        const rlimit value{soft, hard};
        setrlimit(resource, &value);
    };
#ifndef SPHEREMAP_SANITIZE  // AddressSanitizer reserves terabytes of address space
    limit(RLIMIT_AS, limits.addressSpaceBytes, limits.addressSpaceBytes);
#endif
    limit(RLIMIT_CPU, rlim_t(limits.cpuSeconds), rlim_t(limits.cpuSeconds) + 1);  // SIGXCPU, then SIGKILL
    limit(RLIMIT_FSIZE, 0, 0);  // no file may grow (pipes are not files)
    limit(RLIMIT_NOFILE, 64, 64);
    limit(RLIMIT_CORE, 0, 0);
    prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);  // never outlive the show
}

// Allows everything a decoder needs (reading files, mapping libraries, threads) and
// refuses writing files, changing the file system, the network, running programs and
// signalling other processes.
bool applySeccomp()
{
    scmp_filter_ctx filter = seccomp_init(SCMP_ACT_ALLOW);
    if (!filter) return false;
    const auto refuse = SCMP_ACT_ERRNO(EPERM);
    for (const int call : {SCMP_SYS(socket), SCMP_SYS(socketpair), SCMP_SYS(connect), SCMP_SYS(bind), SCMP_SYS(listen),
                           SCMP_SYS(accept), SCMP_SYS(accept4), SCMP_SYS(sendto), SCMP_SYS(sendmsg), SCMP_SYS(sendmmsg),
                           SCMP_SYS(execve), SCMP_SYS(execveat), SCMP_SYS(ptrace), SCMP_SYS(process_vm_writev),
                           SCMP_SYS(mkdir), SCMP_SYS(mkdirat), SCMP_SYS(unlink), SCMP_SYS(unlinkat), SCMP_SYS(rmdir),
                           SCMP_SYS(rename), SCMP_SYS(renameat), SCMP_SYS(renameat2), SCMP_SYS(link), SCMP_SYS(linkat),
                           SCMP_SYS(symlink), SCMP_SYS(symlinkat), SCMP_SYS(truncate), SCMP_SYS(ftruncate),
                           SCMP_SYS(chmod), SCMP_SYS(fchmod), SCMP_SYS(fchmodat), SCMP_SYS(chown), SCMP_SYS(fchown),
                           SCMP_SYS(lchown), SCMP_SYS(fchownat), SCMP_SYS(mknod), SCMP_SYS(mknodat), SCMP_SYS(creat),
                           SCMP_SYS(utimensat), SCMP_SYS(utimes), SCMP_SYS(setxattr), SCMP_SYS(fsetxattr),
                           SCMP_SYS(lsetxattr), SCMP_SYS(memfd_create), SCMP_SYS(tkill), SCMP_SYS(mount)})
        seccomp_rule_add(filter, refuse, call, 0);  // a call this architecture lacks is skipped
    // open(2) and openat(2) only for reading; openat2 hides its flags in a struct, so none.
    for (const unsigned flag : {unsigned(O_WRONLY), unsigned(O_RDWR)}) {
        seccomp_rule_add(filter, refuse, SCMP_SYS(open), 1, SCMP_A1(SCMP_CMP_MASKED_EQ, O_ACCMODE, flag));
        seccomp_rule_add(filter, refuse, SCMP_SYS(openat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, O_ACCMODE, flag));
    }
    for (const unsigned flag : {unsigned(O_CREAT), unsigned(O_TRUNC)}) {
        seccomp_rule_add(filter, refuse, SCMP_SYS(open), 1, SCMP_A1(SCMP_CMP_MASKED_EQ, flag, flag));
        seccomp_rule_add(filter, refuse, SCMP_SYS(openat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, flag, flag));
    }
    seccomp_rule_add(filter, SCMP_ACT_ERRNO(ENOSYS), SCMP_SYS(openat2), 0);
    // Writes only to the reply pipe (1) and stderr (2, /dev/null). Not in sanitizer builds:
    // the sanitizers probe memory by writing it to a pipe of their own, and stop when that
    // fails with anything but EFAULT (no file can be opened for writing either way).
#ifndef SPHEREMAP_SANITIZE
    for (const int call : {SCMP_SYS(write), SCMP_SYS(writev), SCMP_SYS(pwrite64), SCMP_SYS(pwritev), SCMP_SYS(pwritev2)})
        seccomp_rule_add(filter, refuse, call, 1, SCMP_A0(SCMP_CMP_GT, 2));
#endif
    // Signals only to itself (abort and raise use tgkill/kill with its own pid).
    const auto self = scmp_datum_t(getpid());
    seccomp_rule_add(filter, refuse, SCMP_SYS(kill), 1, SCMP_A0(SCMP_CMP_NE, self));
    seccomp_rule_add(filter, refuse, SCMP_SYS(tgkill), 1, SCMP_A0(SCMP_CMP_NE, self));
    const bool loaded = seccomp_load(filter) == 0;
    seccomp_release(filter);
    return loaded;
}

int replyError(Status status, std::string message);

void misbehave(const std::string& how, const std::string& target, const DecoderLimits& limits)
{
    if (how == "crash") std::raise(SIGSEGV);
    if (how == "spin") {
        volatile std::uint64_t counter = 0;
        for (;;) counter = counter + 1;
    }
    if (how == "sleep") std::this_thread::sleep_for(std::chrono::hours(1));
    if (how == "escape") {
        errno = 0;
        const int file = open(target.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const std::string fileResult = file >= 0 ? "created" : std::strerror(errno);
        const int socketFd = socket(AF_INET, SOCK_STREAM, 0);
        const std::string socketResult = socketFd >= 0 ? "opened" : std::strerror(errno);
        replyError(Status::Refused, "escape: file " + fileResult + ", socket " + socketResult);
        _exit(0);
    }
    if (how == "flood") {
        ReplyHeader header;
        header.first = header.second = 1u << 20;
        header.payloadBytes = limits.maxOutputBytes * 4;
        writeAll(1, &header, sizeof header);
        std::vector<char> junk(1 << 16, 'x');
        while (writeAll(1, junk.data(), junk.size())) {
        }
        _exit(0);
    }
}

int reply(Status status, std::uint64_t first, std::uint64_t second, std::uint64_t flags,
          std::initializer_list<std::pair<const void*, std::size_t>> parts)
{
    ReplyHeader header;
    header.status = status;
    header.first = first;
    header.second = second;
    header.flags = flags;
    for (const auto& part : parts) header.payloadBytes += part.second;
    bool ok = writeAll(1, &header, sizeof header);
    for (const auto& part : parts) ok = ok && writeAll(1, part.first, part.second);
    return ok ? 0 : 1;
}

int replyError(Status status, std::string message)
{
    if (message.size() > kMaxMessage) message.resize(kMaxMessage);
    return reply(status, 0, 0, 0, {{message.data(), message.size()}});
}

}  // namespace

void useChildDecoder(const fs::path& executable) { decoderSetting().executable = executable; }
bool childDecoderEnabled() { return !decoderSetting().executable.empty(); }

Image decodeImageInChild(const fs::path& executable, const fs::path& file, const DecoderLimits& limits,
                         Misbehaviour misbehaviour)
{
    Image image;
    runChild(
        executable, "image", file, limits, misbehaviour,
        [](const ReplyHeader& h) {
            return h.first >= 1 && h.second >= 1 && h.first <= std::uint64_t(kMaxDecodedSide) &&
                   h.second <= std::uint64_t(kMaxDecodedSide) && h.payloadBytes == h.first * h.second * 4;
        },
        [&](const ReplyHeader& h) {
            image.width = int(h.first);
            image.height = int(h.second);
            image.rgba.resize(std::size_t(h.payloadBytes));
            return Destination{{image.rgba.data(), image.rgba.size()}};
        });
    return image;
}

Mesh decodeMeshInChild(const fs::path& executable, const fs::path& file, const DecoderLimits& limits,
                       Misbehaviour misbehaviour)
{
    Mesh mesh;
    const ReplyHeader header = runChild(
        executable, "mesh", file, limits, misbehaviour,
        [](const ReplyHeader& h) {
            return h.first >= 3 && h.second >= 3 && h.first <= (std::uint64_t(1) << 32) && h.second % 3 == 0 &&
                   h.payloadBytes == h.first * sizeof(Vertex) + h.second * sizeof(std::uint32_t);
        },
        [&](const ReplyHeader& h) {  // straight into the mesh's arrays
            mesh.vertices.reserve(std::size_t(h.first));
            mesh.indices.reserve(std::size_t(h.second));
            adviseHugePages(mesh.vertices.data(), mesh.vertices.capacity() * sizeof(Vertex));
            adviseHugePages(mesh.indices.data(), mesh.indices.capacity() * sizeof(std::uint32_t));
            mesh.vertices.resize(std::size_t(h.first));
            mesh.indices.resize(std::size_t(h.second));
            return Destination{{mesh.vertices.data(), mesh.vertices.size() * sizeof(Vertex)},
                               {mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t)}};
        });
    mesh.closed = header.flags & 1;
    // The arrays are the child's word: check what the GPU would trust.
    const std::size_t vertexCount = mesh.vertices.size();
    if (std::any_of(mesh.indices.begin(), mesh.indices.end(), [&](std::uint32_t i) { return i >= vertexCount; }))
        throw InputError(file.string() + ": the decoder returned a bad index (re-export it)");
    for (const Vertex& v : mesh.vertices)
        if (!std::isfinite(v.position.x + v.position.y + v.position.z + v.normal.x + v.normal.y + v.normal.z + v.uv.x + v.uv.y))
            throw InputError(file.string() + ": the decoder returned non-finite numbers (re-export it)");
    return mesh;
}

static Misbehaviour misbehaviourFromEnvironment()
{
    const char* value = std::getenv("SPHEREMAP_DECODER_TEST");
    const std::string how = value ? value : "";
    for (const Misbehaviour m : {Misbehaviour::Crash, Misbehaviour::Spin, Misbehaviour::Sleep, Misbehaviour::Flood,
                                 Misbehaviour::Escape})
        if (how == misbehaviourName(m)) return m;
    return Misbehaviour::None;
}

Image decodeImageAtArmsLength(const fs::path& file)
{
    if (!childDecoderEnabled()) return decodeImageFile(file);
    return decodeImageInChild(decoderSetting().executable, file, DecoderLimits{}, misbehaviourFromEnvironment());
}

FloatImage decodeFloatImageAtArmsLength(const fs::path& file)
{
    if (!childDecoderEnabled()) return loadFloatImage(file);
    FloatImage image;
    const ReplyHeader header = runChild(
        decoderSetting().executable, "float-image", file, DecoderLimits{}, misbehaviourFromEnvironment(),
        [](const ReplyHeader& h) {
            return h.first >= 1 && h.second >= 1 && h.first <= std::uint64_t(kMaxDecodedSide) &&
                   h.second <= std::uint64_t(kMaxDecodedSide) && h.payloadBytes == h.first * h.second * 3 * sizeof(float);
        },
        [&](const ReplyHeader& h) {
            image.rgb.resize(std::size_t(h.payloadBytes / sizeof(float)));
            return Destination{{image.rgb.data(), std::size_t(h.payloadBytes)}};
        });
    image.width = int(header.first);
    image.height = int(header.second);
    image.hdr = header.flags & 1;
    return image;
}

Mesh decodeMeshAtArmsLength(const fs::path& file)
{
    if (!childDecoderEnabled()) return makeNamedMesh(file.string());  // loaded and fitted, as the child does
    return decodeMeshInChild(decoderSetting().executable, file, DecoderLimits{}, misbehaviourFromEnvironment());
}

Mesh loadNamedMeshAtArmsLength(const std::string& nameOrPath)
{
    const bool builtIn = nameOrPath == "sphere" || nameOrPath == "torus" || nameOrPath == "torus-knot";
    if (builtIn) return makeNamedMesh(nameOrPath);
    return loadMeshThroughCache(textureCacheFolder(), nameOrPath, decodeMeshAtArmsLength);  // app/mesh_cache.hpp
}

static int decodeAsChild(int argc, char** argv)  // runDecoderChild without its ending
{
    if (argc != 8) return 2;
    const std::string kind = argv[2], file = argv[3], misbehaviour = argv[4];
    DecoderLimits limits;
    try {
        limits.addressSpaceBytes = std::stoull(argv[5]);
        limits.cpuSeconds = std::stoi(argv[6]);
        limits.maxOutputBytes = std::stoull(argv[7]);
    } catch (const std::exception&) {
        return 2;
    }
    close_range(3, ~0u, 0);  // whatever the show had open (DRM, input devices) is not the child's
#ifdef SPHEREMAP_SANITIZE
    // AddressSanitizer turns a fatal signal into exit status 1; the child dies of it as a
    // release build's does (memory errors are still reported, on the child's stderr).
    for (const int fatal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(fatal, SIG_DFL);
#endif
    applyLimits(limits);
    if (!applySeccomp()) return replyError(Status::Refused, file + ": cannot confine the decoder (seccomp failed)");
    misbehave(misbehaviour, file, limits);
    try {
        if (kind == "image") {
            configureImageLibrary(1);
            const Image image = decodeImageFile(file);
            return reply(Status::Ok, std::uint64_t(image.width), std::uint64_t(image.height), 0,
                         {{image.rgba.data(), image.rgba.size()}});
        }
        if (kind == "float-image") {
            configureImageLibrary(1);
            const FloatImage image = loadFloatImage(file);
            return reply(Status::Ok, std::uint64_t(image.width), std::uint64_t(image.height), image.hdr ? 1 : 0,
                         {{image.rgb.data(), image.rgb.size() * sizeof(float)}});
        }
        if (kind == "mesh") {
            const Mesh mesh = makeNamedMesh(file);
            return reply(Status::Ok, mesh.vertices.size(), mesh.indices.size(), mesh.closed ? 1 : 0,
                         {{mesh.vertices.data(), mesh.vertices.size() * sizeof(Vertex)},
                          {mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t)}});
        }
        return replyError(Status::Refused, "unknown decoder kind " + kind);
    } catch (const ImageModuleMissing& e) {
        return replyError(Status::ModuleMissing, e.what());
    } catch (const InputError& e) {
        return replyError(Status::Refused, e.what());
    } catch (const std::bad_alloc&) {
        return replyError(Status::Refused, file + ": needs more memory than the decoder may use (" +
                                               std::to_string(limits.addressSpaceBytes >> 20) + " MB); make it smaller");
    } catch (const std::exception& e) {
        return replyError(Status::Refused, file + ": " + e.what());
    }
}

int runDecoderChild(int argc, char** argv)
{
    const int status = decodeAsChild(argc, argv);
#ifdef SPHEREMAP_SANITIZE
    // LeakSanitizer's check at exit needs ptrace, which the seccomp filter refuses: the
    // child ends here without it (its leaks would be the libraries' anyway; the parent's
    // own code is checked in the parent).
    _exit(status);
#endif
    return status;
}

}  // namespace spheremap
