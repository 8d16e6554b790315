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
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "decoder_faults.hpp"
#include "decoder_patience.hpp"
#include "decoder_protocol.hpp"
#include "decoder_server.hpp"
#include "fd_io.hpp"
#include "image_codec.hpp"
#include "mesh_cache.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace fs = std::filesystem;
using namespace decoder_protocol;  // the reply's layout

namespace {

struct DecoderSetting {
    fs::path executable;
    DecoderServer server;
    const DecoderFaults* faults = nullptr;  // a test build's (decoder_faults.hpp); none in the product
};
DecoderSetting& decoderSetting()
{
    static DecoderSetting setting;  // process-wide, like the image module it stands in for
    return setting;
}

// The running child; killed and reaped on every way out.
class Child {
public:
    // Started by the decoder server (the image module loaded once), or by this process
    // where no server will run.
    Child(DecoderServer& server, const fs::path& executable, const std::vector<std::string>& args)
    {
        if (const auto started = server.start(executable, args)) {
            pid_ = started->pid;
            output_ = started->output;
            return;
        }
        int fds[2];
        if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
        output_ = fds[0];
        fcntl(fds[0], F_SETPIPE_SZ, 1 << 20);  // as the server's pipes (decoder_server.cpp)
        try {
            pid_ = spawnDecoderProcess(executable, args, fds[1], -1);
        } catch (...) {
            close(fds[1]);
            throw;
        }
        close(fds[1]);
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

enum class ReadResult { Done, Eof, TimedOut, Abandoned };

// Reads exactly `size` bytes while `patience` lasts, and until `abandoned` (if given) is set.
ReadResult readUntil(int fd, void* data, std::size_t size, Patience& patience, const std::atomic<bool>* abandoned = nullptr)
{
    auto* at = static_cast<char*>(data);
    while (size > 0) {
        if (abandoned && *abandoned) return ReadResult::Abandoned;
        const long long left = patience.leftMs();
        if (left <= 0) return ReadResult::TimedOut;
        pollfd p{fd, POLLIN, 0};
        const int ready = poll(&p, 1, int(std::min<long long>(left, abandoned ? 50 : 1000)));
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
                     const DecoderLimits& limits,
                     const std::function<bool(const ReplyHeader&)>& consistent,
                     const std::function<Destination(const ReplyHeader&)>& receive,
                     const std::atomic<bool>* abandoned = nullptr)
{
    const std::string name = file.string();
    const DecoderFaults* faults = decoderFaults();
    const std::string fault = faults ? faults->requested() : kNoDecoderFault;
    Child child(decoderSetting().server, executable, {"spheremap", "decode-child", kind, name, fault,
                             std::to_string(limits.addressSpaceBytes), std::to_string(limits.cpuSeconds),
                             std::to_string(limits.maxOutputBytes)});
    Patience patience(child.pid(), limits.wallSeconds, limits.wallWindows);
    auto failure = [&](const std::string& why) {
        return InputError(name + ": " + why + "; the file may be damaged or hostile (re-export it)");
    };
    // The pipe ended early or the time ran out: say how the child ended.
    auto ended = [&](ReadResult result) {
        bool killed = false;
        const int status = child.finish(result == ReadResult::Eof ? &patience : nullptr, killed);
        if (result == ReadResult::Abandoned)
            return InputError(name + ": no longer wanted (a reload chose another); its decoder was stopped");
        return failure(describeEnd(status, killed, patience, limits));
    };
    ReplyHeader header;
    if (const auto got = readUntil(child.output(), &header, sizeof header, patience, abandoned); got != ReadResult::Done)
        throw ended(got);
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
        if (const auto got = readUntil(child.output(), data, size, patience, abandoned); got != ReadResult::Done) throw ended(got);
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
DecoderServer& decoderServer() { return decoderSetting().server; }
bool childDecoderEnabled() { return !decoderSetting().executable.empty(); }
void useDecoderFaults(const DecoderFaults* faults) { decoderSetting().faults = faults; }
const DecoderFaults* decoderFaults() { return decoderSetting().faults; }

Image decodeImageInChild(const fs::path& executable, const fs::path& file, const DecoderLimits& limits)
{
    Image image;
    runChild(
        executable, "image", file, limits,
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
                       const std::atomic<bool>* abandoned)
{
    Mesh mesh;
    const ReplyHeader header = runChild(
        executable, "mesh", file, limits,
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
        },
        abandoned);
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

Image loadImage(const fs::path& path)
{
    checkReadable(path);
    const fs::path folder = textureCacheFolder();
    const std::string key = folder.empty() ? std::string{} : textureCacheKey(path, kTextureCacheVariant);
    if (auto cached = readCachedTexture(folder, key)) return std::move(*cached);
    // A cache miss: the file is decoded by a confined child, never here.
    checkImageModuleNotMissing();
    Image image;
    try {
        image = decodeImageAtArmsLength(path);
    } catch (const ImageModuleMissing& e) {
        rememberImageModuleMissing(e.what());  // the child found no module: neither will the next one
        throw;
    }
    writeCachedTexture(folder, key, image);
    return image;
}

Image decodeImageAtArmsLength(const fs::path& file)
{
    if (!childDecoderEnabled()) return decodeImageFile(file);
    return decodeImageInChild(decoderSetting().executable, file, DecoderLimits{});
}

FloatImage decodeFloatImageAtArmsLength(const fs::path& file)
{
    if (!childDecoderEnabled()) return loadFloatImage(file);
    FloatImage image;
    const ReplyHeader header = runChild(
        decoderSetting().executable, "float-image", file, DecoderLimits{},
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

std::uint64_t meshDecoderMemory(std::uint64_t fileBytes, std::uint64_t physicalBytes)
{
    const std::uint64_t floor = std::uint64_t(256) << 20;
    const std::uint64_t wanted = fileBytes > (std::uint64_t(1) << 58) ? ~std::uint64_t(0) : fileBytes * 32;
    return std::max(floor, std::min(wanted, physicalBytes / 2));
}

namespace {

// A model's size for its memory budget: the file's, and for a .gltf the files beside it
// too, where its buffers are (a few thousand looked at, at most).
std::uint64_t modelBytes(const fs::path& file)
{
    std::error_code error;
    std::uint64_t bytes = fs::file_size(file, error);
    if (error) return 0;  // the child says what is wrong with it
    if (file.extension() != ".gltf") return bytes;
    int looked = 0;
    for (fs::directory_iterator entry(file.parent_path(), error), end; !error && entry != end && ++looked < 4096;
         entry.increment(error))
        if (entry->path() != file && entry->is_regular_file(error)) bytes += entry->file_size(error);
    return bytes;
}

}  // namespace

Mesh decodeMeshAtArmsLength(const fs::path& file, const std::atomic<bool>* abandoned)
{
    if (!childDecoderEnabled()) return makeNamedMesh(file.string());  // loaded and fitted, as the child does
    DecoderLimits limits;
    const auto physical = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGESIZE));
    limits.addressSpaceBytes = meshDecoderMemory(modelBytes(file), physical);
    return decodeMeshInChild(decoderSetting().executable, file, limits, abandoned);
}

Mesh loadNamedMeshAtArmsLength(const std::string& nameOrPath, const std::atomic<bool>* abandoned)
{
    if (isProceduralMesh(nameOrPath)) return makeNamedMesh(nameOrPath);
    return loadMeshThroughCache(textureCacheFolder(), nameOrPath,  // app/cache/mesh_cache.hpp
                                [abandoned](const fs::path& file) { return decodeMeshAtArmsLength(file, abandoned); });
}

}  // namespace spheremap
