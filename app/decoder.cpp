#include "decoder.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <functional>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "decoder_protocol.hpp"
#include "fd_io.hpp"
#include "image_codec.hpp"
#include "mesh_cache.hpp"
#include "texture_cache.hpp"

extern char** environ;

namespace spheremap {

namespace fs = std::filesystem;
using namespace decoder_protocol;  // the reply's layout

namespace {

const char* misbehaviourName(Misbehaviour m)
{
    switch (m) {
    case Misbehaviour::Crash: return "crash";
    case Misbehaviour::Spin: return "spin";
    case Misbehaviour::Sleep: return "sleep";
    case Misbehaviour::Flood: return "flood";
    case Misbehaviour::Escape: return "escape";
    case Misbehaviour::Busy: return "busy";
    case Misbehaviour::SlowStart: return "slow-start";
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

// The CPU time a child has used, in clock ticks; -1 if it cannot be read.
long cpuTicks(pid_t pid)
{
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    std::getline(in, line);
    const std::size_t name = line.rfind(')');  // the command name may hold spaces
    if (name == std::string::npos) return -1;
    std::istringstream fields(line.substr(name + 1));
    std::string field;
    long utime = -1, stime = -1;
    for (int number = 3; number <= 15 && fields >> field; ++number) {  // proc(5): utime 14, stime 15
        if (number == 14) utime = std::atol(field.c_str());
        if (number == 15) stime = std::atol(field.c_str());
    }
    return utime < 0 || stime < 0 ? -1 : utime + stime;
}

// How long the parent waits for a child. One that uses no CPU for a window (asleep, blocked:
// hung) is stopped at the window's end; one that still works is starved on a busy machine,
// not hung, and is given further windows, up to `windows` in all. Its CPU limit bounds its
// work either way.
class Patience {
public:
    using Clock = std::chrono::steady_clock;
    Patience(pid_t pid, int windowSeconds, int windows)
        : pid_(pid), window_(std::chrono::seconds(windowSeconds)), windowSeconds_(windowSeconds),
          windows_(windows), end_(Clock::now() + window_), cap_(Clock::now() + window_ * windows),
          ticksAtWindow_(cpuTicks(pid))
    {
    }
    // Milliseconds left (0 or less: over); moves the end on while the child works.
    long long leftMs()
    {
        const auto now = Clock::now();
        if (now >= end_ && end_ < cap_) {
            // At least 1 % of the window (and a tick): a woken sleeper uses next to none.
            const long ticks = cpuTicks(pid_);
            const long enough = std::max(1L, windowSeconds_ * sysconf(_SC_CLK_TCK) / 100);
            if (ticks >= 0 && ticksAtWindow_ >= 0 && ticks - ticksAtWindow_ >= enough) {
                end_ = std::min(cap_, now + window_);
                ticksAtWindow_ = ticks;
            }
        }
        // Rounded up: 0.3 ms left is not over (truncated, it was, and a working child was
        // stopped for "no progress" without its CPU time being looked at).
        return std::chrono::ceil<std::chrono::milliseconds>(end_ - now).count();
    }
    // Why the wait ended, for the one-line error.
    std::string why() const
    {
        if (end_ < cap_) return "made no progress for " + std::to_string(windowSeconds_) + " s";
        return "did not finish within " + std::to_string(windowSeconds_ * windows_) + " s";
    }

private:
    pid_t pid_;
    std::chrono::seconds window_;
    long windowSeconds_;
    int windows_;
    Clock::time_point end_, cap_;
    long ticksAtWindow_;
};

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

    pid_t pid() const { return pid_; }

    // Waits for the exit while `patience` lasts (none: not at all), then kills it. Returns
    // the wait status, and whether it had to be killed.
    int finish(Patience* patience, bool& killed)
    {
        killed = false;
        int status = 0;
        for (;;) {
            const pid_t done = waitpid(pid_, &status, WNOHANG);
            if (done == pid_ || (done < 0 && errno != EINTR)) break;
            if (!patience || patience->leftMs() <= 0) {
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

// Reads exactly `size` bytes while `patience` lasts.
ReadResult readUntil(int fd, void* data, std::size_t size, Patience& patience)
{
    auto* at = static_cast<char*>(data);
    while (size > 0) {
        const long long left = patience.leftMs();
        if (left <= 0) return ReadResult::TimedOut;
        pollfd p{fd, POLLIN, 0};
        const int ready = poll(&p, 1, int(std::min<long long>(left, 1000)));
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

std::string describeEnd(int status, bool killed, const Patience& patience, const DecoderLimits& limits)
{
    if (killed) return "the decoder " + patience.why() + " and was stopped";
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
    const std::string name = file.string();
    Child child(executable, {"spheremap", "decode-child", kind, name, misbehaviourName(misbehaviour),
                             std::to_string(limits.addressSpaceBytes), std::to_string(limits.cpuSeconds),
                             std::to_string(limits.maxOutputBytes)});
    Patience patience(child.pid(), limits.wallSeconds, limits.wallWindows);
    auto failure = [&](const std::string& why) {
        return InputError(name + ": " + why + "; the file may be damaged or hostile (re-export it)");
    };
    // The pipe ended early or the time ran out: say how the child ended.
    auto ended = [&](ReadResult result) {
        bool killed = false;
        const int status = child.finish(result == ReadResult::TimedOut ? nullptr : &patience, killed);
        return failure(describeEnd(status, killed, patience, limits));
    };
    ReplyHeader header;
    if (const auto got = readUntil(child.output(), &header, sizeof header, patience); got != ReadResult::Done) throw ended(got);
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
        if (const auto got = readUntil(child.output(), data, size, patience); got != ReadResult::Done) throw ended(got);
        received += size;
    }
    if (received != header.payloadBytes) throw std::logic_error("decoder reply: destination of the wrong size");
    char extra;  // nothing may follow the reply; a child that lingers after it is stopped
    Patience grace(child.pid(), 2, 1);
    if (readUntil(child.output(), &extra, 1, grace) == ReadResult::Done) throw failure("the decoder wrote more than its reply");
    bool killed = false;
    child.finish(&grace, killed);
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
                                 Misbehaviour::Escape, Misbehaviour::Busy, Misbehaviour::SlowStart})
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
    if (isProceduralMesh(nameOrPath)) return makeNamedMesh(nameOrPath);
    return loadMeshThroughCache(textureCacheFolder(), nameOrPath, decodeMeshAtArmsLength);  // app/mesh_cache.hpp
}

}  // namespace spheremap
