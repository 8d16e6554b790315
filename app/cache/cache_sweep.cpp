#include "cache_sweep.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <string_view>
#include <vector>

#include <fcntl.h>

#include "cache_entry.hpp"
#include "fd_io.hpp"
#include "log.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

// A writer's temporary this old is not being written any more.
constexpr auto kAbandonedAfter = std::chrono::hours(1);

bool isHash(std::string_view text)
{
    return text.size() == 16 && std::all_of(text.begin(), text.end(), [](char c) {
               return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
           });
}

// The kind whose entry names the start of `name`, and whether `name` is a temporary of one
// (the entry's name and a suffix: writeCacheEntry's ".XXXXXX", or an older writer's).
struct Named {
    const CacheKind* kind = nullptr;
    bool temporary = false;
};
Named nameOf(std::string_view name)
{
    for (const CacheKind& kind : kCacheKinds) {
        const std::size_t length = kind.prefix.size() + 16 + kind.extension.size();
        if (name.size() < length || !name.starts_with(kind.prefix) || !isHash(name.substr(kind.prefix.size(), 16)) ||
            name.substr(kind.prefix.size() + 16, kind.extension.size()) != kind.extension)
            continue;
        if (name.size() == length) return {&kind, false};
        if (name[length] == '.') return {&kind, true};
    }
    return {};
}

bool hasMagic(const fs::path& file, const CacheKind& kind)
{
    const Fd fd(open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
    std::array<char, 8> magic{};
    return fd.get() >= 0 && readAll(fd.get(), magic.data(), magic.size()) && magic == kind.magic;
}

std::string sizeText(std::uintmax_t bytes)
{
    if (bytes < 1024) return std::to_string(bytes) + " bytes";
    char text[32];
    if (bytes < 1024 * 1024) {
        std::snprintf(text, sizeof text, "%.0f KB", double(bytes) / 1024.0);
        return text;
    }
    const double mb = double(bytes) / (1024.0 * 1024.0);
    std::snprintf(text, sizeof text, mb < 10 ? "%.1f MB" : "%.0f MB", mb);
    return text;
}

}  // namespace

CacheSweep sweepCache(const fs::path& folder, std::uintmax_t limitBytes, fs::file_time_type inUseSince)
{
    CacheSweep sweep;
    struct Entry {
        fs::path path;
        std::uintmax_t bytes;
        fs::file_time_type used;
    };
    std::vector<Entry> entries;
    const auto now = fs::file_time_type::clock::now();
    auto remove = [&sweep](const fs::path& path, std::uintmax_t bytes, int& count) {
        std::error_code error;
        if (!fs::remove(path, error)) return false;
        sweep.removedBytes += bytes;
        ++count;
        return true;
    };
    std::error_code error;
    for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
        const Named named = nameOf(it->path().filename().string());
        std::error_code entryError;
        if (!named.kind || it->is_symlink(entryError) || !it->is_regular_file(entryError)) continue;
        const std::uintmax_t bytes = it->file_size(entryError);
        const fs::file_time_type used = it->last_write_time(entryError);
        if (entryError) continue;
        if (named.temporary) {
            if (now - used > kAbandonedAfter) remove(it->path(), bytes, sweep.removedTemporaries);
        } else if (!hasMagic(it->path(), *named.kind)) {
            remove(it->path(), bytes, sweep.removedOldFormat);
        } else {
            entries.push_back({it->path(), bytes, used});
        }
    }
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
    std::uintmax_t total = 0;
    for (const Entry& entry : entries) total += entry.bytes;
    for (const Entry& entry : entries) {
        const bool inUse = entry.used >= inUseSince;
        if (inUse) sweep.inUseBytes += entry.bytes;
        if (limitBytes > 0 && total > limitBytes && !inUse && remove(entry.path, entry.bytes, sweep.removedUnused))
            total -= entry.bytes;
    }
    sweep.keptBytes = total;
    return sweep;
}

std::string describeSweep(const CacheSweep& sweep, const fs::path& folder, std::uintmax_t limitBytes)
{
    const bool over = limitBytes > 0 && sweep.keptBytes > limitBytes;
    const int removed = sweep.removedOldFormat + sweep.removedUnused + sweep.removedTemporaries;
    if (removed == 0 && !over) return {};
    std::string line = "cache " + folder.string() + ": ";
    if (removed > 0) {
        std::string why;
        auto add = [&why](int count, const char* what) {
            if (count > 0) why += (why.empty() ? "" : ", ") + std::to_string(count) + " " + what;
        };
        add(sweep.removedUnused, "least recently used");
        add(sweep.removedOldFormat, "of an older format");
        add(sweep.removedTemporaries, "left unfinished");
        line += "removed " + std::to_string(removed) + (removed == 1 ? " entry" : " entries") + " (" + why + "; " +
                sizeText(sweep.removedBytes) + "), ";
    }
    line += sizeText(sweep.keptBytes) + " kept";
    if (limitBytes > 0) line += " of " + sizeText(limitBytes) + " allowed";
    if (over)
        line += "; the show's own entries alone take " + sizeText(sweep.inUseBytes) +
                ", so nothing older is kept: raise [cache] limit_mb to keep more";
    return line;
}

namespace {

// When the loads that the sweep must not undo begin. A little early: a file's timestamp
// is the kernel's coarse clock, which can lag the clock read here by a tick.
std::filesystem::file_time_type loadsBeginNow()
{
    return std::filesystem::file_time_type::clock::now() - std::chrono::seconds(2);
}

}  // namespace

CacheSweeper::CacheSweeper() : loadsBegan_(loadsBeginNow()) {}

void CacheSweeper::restart()
{
    job_.reset();
    done_ = false;
    loadsBegan_ = loadsBeginNow();
}

bool CacheSweeper::step(std::uintmax_t limitBytes)
{
    if (done_) return false;
    const std::filesystem::path folder = textureCacheFolder();
    if (!job_) {
        if (folder.empty()) {  // no cache ("off"): nothing to keep small
            done_ = true;
            return false;
        }
        job_ = std::make_unique<BackgroundJob<CacheSweep>>(
            [folder, limitBytes, since = loadsBegan_] { return sweepCache(folder, limitBytes, since); });
        return true;
    }
    if (!job_->done()) return true;
    const CacheSweep sweep = job_->take();
    job_.reset();
    if (const std::string line = describeSweep(sweep, folder, limitBytes); !line.empty()) logInfo(line);
    size_ = Size{sweep.keptBytes, limitBytes};
    done_ = true;
    return false;
}

}  // namespace spheremap
