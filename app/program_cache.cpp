#include "program_cache.hpp"

#include <cstdio>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "content_hash.hpp"
#include "fd_io.hpp"
#include "shaders.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace {

// An entry: this header, then `size` bytes of the driver's binary.
struct EntryHeader {
    char magic[8] = {'S', 'M', 'P', 'R', 'O', 'G', '2', '\n'};  // 2: XXH3 checksums
    std::uint32_t format = 0;
    std::uint32_t size = 0;
    std::uint64_t checksum = 0;  // contentHash of the binary
};
constexpr std::uint32_t kMaxBinaryBytes = 64u << 20;

bool binariesOffered(const GlApi& gl)
{
    if (!gl.GetProgramBinaryOES || !gl.ProgramBinaryOES) return false;
    GLint formats = 0;  // Mesa offers the extension but no format when its disk cache is off
    gl.GetIntegerv(GL_NUM_PROGRAM_BINARY_FORMATS_OES, &formats);
    return formats > 0;
}

bool loadBinary(const GlApi& gl, GLuint program, const std::filesystem::path& path)
{
    const Fd fd(open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
    struct stat info {};
    EntryHeader header, expected;
    if (fd.get() < 0 || fstat(fd.get(), &info) != 0 || !S_ISREG(info.st_mode) || !readAll(fd.get(), &header, sizeof header))
        return false;
    if (std::memcmp(header.magic, expected.magic, sizeof header.magic) != 0 || header.size > kMaxBinaryBytes ||
        std::uint64_t(info.st_size) != sizeof header + header.size)
        return false;
    std::vector<std::uint8_t> binary(header.size);
    if (!readAll(fd.get(), binary.data(), binary.size()) || contentHash(binary.data(), binary.size()) != header.checksum)
        return false;
    gl.ProgramBinaryOES(program, header.format, binary.data(), GLint(binary.size()));
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    return ok == GL_TRUE;
}

// Best effort: a cache that cannot be written only costs start-up time.
void saveBinary(const GlApi& gl, GLuint program, const std::filesystem::path& path)
{
    GLint length = 0;
    gl.GetProgramiv(program, GL_PROGRAM_BINARY_LENGTH_OES, &length);
    if (length <= 0 || std::uint32_t(length) > kMaxBinaryBytes) return;
    std::vector<std::uint8_t> binary(static_cast<std::size_t>(length));
    EntryHeader header;
    GLenum format = 0;
    GLsizei written = 0;
    gl.GetProgramBinaryOES(program, length, &written, &format, binary.data());
    if (written <= 0) return;
    binary.resize(std::size_t(written));
    header.format = format;
    header.size = std::uint32_t(written);
    header.checksum = contentHash(binary.data(), binary.size());
    std::error_code error;
    std::filesystem::create_directories(path.parent_path(), error);
    const std::string partial = path.string() + ".partial." + std::to_string(getpid());
    bool ok = false;
    {
        const Fd fd(open(partial.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
        ok = fd.get() >= 0 && writeAll(fd.get(), &header, sizeof header) && writeAll(fd.get(), binary.data(), binary.size());
    }
    if (!ok || std::rename(partial.c_str(), path.c_str()) != 0) std::remove(partial.c_str());
}

}  // namespace

std::filesystem::path programCachePath(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                                       const char* fragmentName, const std::string& defines)
{
    ContentHash hash;
    auto add = [&](std::string_view text) {
        hash.add(text);
        hash.add("\0", 1);  // so "ab"+"c" != "a"+"bc"
    };
    for (const GLenum what : {GL_VENDOR, GL_RENDERER, GL_VERSION}) {
        const auto* text = reinterpret_cast<const char*>(gl.GetString(what));
        add(text ? text : "?");
    }
    add(shaderSource(vertexName));
    add(shaderSource(fragmentName));
    add(defines);
    char name[40];
    std::snprintf(name, sizeof name, "program-%016llx.bin", static_cast<unsigned long long>(hash.value()));
    return folder / name;
}

Program buildCachedProgram(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                           const char* fragmentName, const std::string& defines)
{
    if (folder.empty() || !binariesOffered(gl)) return buildProgram(gl, vertexName, fragmentName, defines);
    const std::filesystem::path path = programCachePath(gl, folder, vertexName, fragmentName, defines);
    Program cached(gl, gl.CreateProgram());
    if (loadBinary(gl, cached.get(), path)) return cached;
    std::error_code error;
    std::filesystem::remove(path, error);  // stale or damaged: rebuilt below
    Program program = buildProgram(gl, vertexName, fragmentName, defines);
    saveBinary(gl, program.get(), path);
    return program;
}

}  // namespace spheremap
