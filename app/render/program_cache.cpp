#include "program_cache.hpp"

#include <array>
#include <string_view>
#include <vector>

#include "cache_entry.hpp"
#include "content_hash.hpp"
#include "fd_io.hpp"
#include "shaders.hpp"

namespace spheremap {

namespace {

// An entry: this header, then `size` bytes of the driver's binary.
struct EntryHeader {
    std::array<char, 8> magic = kProgramEntries.magic;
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

// The driver's verdict decides: a binary it refuses (another driver build) is Damaged too.
CacheEntry loadBinary(const GlApi& gl, GLuint program, int fd, std::uint64_t entrySize)
{
    EntryHeader header;
    if (!readAll(fd, &header, sizeof header) || header.magic != kProgramEntries.magic || header.size > kMaxBinaryBytes ||
        entrySize != sizeof header + header.size)
        return CacheEntry::Damaged;
    std::vector<std::uint8_t> binary(header.size);
    if (!readAll(fd, binary.data(), binary.size()) || contentHash(binary.data(), binary.size()) != header.checksum)
        return CacheEntry::Damaged;
    gl.ProgramBinaryOES(program, header.format, binary.data(), GLint(binary.size()));
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    return ok == GL_TRUE ? CacheEntry::Good : CacheEntry::Damaged;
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
    writeCacheEntry(path, {{&header, sizeof header}, {binary.data(), binary.size()}});
}

}  // namespace

std::filesystem::path programCachePath(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                                       const char* fragmentName, const std::string& defines)
{
    std::string key;
    auto add = [&](std::string_view text) {
        key += text;
        key += '\0';  // so "ab"+"c" != "a"+"bc"
    };
    for (const GLenum what : {GL_VENDOR, GL_RENDERER, GL_VERSION}) {
        const auto* text = reinterpret_cast<const char*>(gl.GetString(what));
        add(text ? text : "?");
    }
    add(shaderSource(vertexName));
    add(shaderSource(fragmentName));
    add(defines);
    return cacheEntryPath(folder, kProgramEntries, key);
}

Program buildCachedProgram(const GlApi& gl, const std::filesystem::path& folder, const char* vertexName,
                           const char* fragmentName, const std::string& defines)
{
    if (folder.empty() || !binariesOffered(gl)) return buildProgram(gl, vertexName, fragmentName, defines);
    const std::filesystem::path path = programCachePath(gl, folder, vertexName, fragmentName, defines);
    Program cached(gl, gl.CreateProgram());
    const auto read = [&](int fd, std::uint64_t size) { return loadBinary(gl, cached.get(), fd, size); };
    if (readCacheEntry(path, read) == CacheEntry::Good) return cached;  // a stale or damaged one is gone: rebuilt below
    Program program = buildProgram(gl, vertexName, fragmentName, defines);
    saveBinary(gl, program.get(), path);
    return program;
}

}  // namespace spheremap
