#include "cache_entry.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "content_hash.hpp"
#include "fd_io.hpp"
#include "whole_file.hpp"

namespace spheremap {

namespace fs = std::filesystem;

fs::path cacheEntryPath(const fs::path& folder, const CacheKind& kind, std::string_view key)
{
    char hash[24];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(contentHash(key.data(), key.size())));
    return folder / (std::string(kind.prefix) + hash + std::string(kind.extension));
}

CacheEntry readCacheEntry(const fs::path& file, const std::function<CacheEntry(int fd, std::uint64_t size)>& read)
{
    CacheEntry verdict = CacheEntry::Damaged;
    {
        // O_NONBLOCK: a FIFO planted here must not hang the start; O_NOFOLLOW: nor a link.
        const Fd fd(open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
        if (fd.get() < 0 && errno == ENOENT) return CacheEntry::Missing;
        struct stat info {};
        if (fd.get() >= 0 && fstat(fd.get(), &info) == 0 && S_ISREG(info.st_mode))
            verdict = read(fd.get(), std::uint64_t(info.st_size));
        if (verdict == CacheEntry::Good) futimens(fd.get(), nullptr);  // best effort: a read-only cache is never swept either
    }
    if (verdict == CacheEntry::Damaged) {
        std::error_code ignored;
        fs::remove_all(file, ignored);  // rebuilt by the caller's decode (a planted folder too)
    }
    return verdict;
}

void writeCacheEntry(const fs::path& file, std::initializer_list<std::pair<const void*, std::size_t>> parts)
{
    std::error_code error;
    fs::create_directories(file.parent_path(), error);
    if (fs::is_directory(fs::symlink_status(file, error)))
        fs::remove_all(file, error);  // planted in the entry's place: rename cannot replace a folder
    // Not synced: a lost entry is decoded again; a torn one never has the entry's name.
    writeWholeFile(file, parts, {.replace = true, .sync = false});
}

std::optional<std::string> CacheHeaderReader::magicAndKey(const std::array<char, 8>& magic)
{
    std::array<char, 8> found{};
    std::uint32_t keyLength = 0;
    if (!take(found.data(), 8) || found != magic) return std::nullopt;
    if (!take(&keyLength, 4) || keyLength > kMaxCacheKeyLength || bytes.size() - at < keyLength) return std::nullopt;
    std::string key(reinterpret_cast<const char*>(bytes.data() + at), keyLength);
    at += keyLength;
    return key;
}

}  // namespace spheremap
