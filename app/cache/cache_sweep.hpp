// Keeps the on-disk cache (cache_entry.hpp's kinds) within a size, so a kiosk whose content
// changes every day does not fill its SD card with entries nothing reads again. Every entry
// read is marked used (its mtime set to now), so the oldest mtime is the least recently
// used. A sweep removes, in turn:
//  - entries of an older format (a magic that is not the kind's: never read again);
//  - temporaries a writer left behind (older than an hour: it died mid-write);
//  - the least recently used entries, until the rest fit the limit.
// Entries used since `inUseSince` (what the show has just read or written) are never
// removed: the cache may stay over its limit, and the result says by how much. Only files
// named as the caches name theirs are looked at; anything else (Mesa's shader cache
// folder, a link, a file of the operator's) is left alone.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "background_job.hpp"

namespace spheremap {

struct CacheSweep {
    int removedOldFormat = 0, removedUnused = 0, removedTemporaries = 0;
    std::uintmax_t removedBytes = 0;
    std::uintmax_t keptBytes = 0;   // the entries left
    std::uintmax_t inUseBytes = 0;  // of which used since inUseSince
};

// `limitBytes` 0: no limit (old formats and temporaries are still removed). Best effort:
// what cannot be listed, read or removed is left as it is.
CacheSweep sweepCache(const std::filesystem::path& folder, std::uintmax_t limitBytes,
                      std::filesystem::file_time_type inUseSince);

// One line for the log, or "" when the sweep removed nothing and the cache fits.
std::string describeSweep(const CacheSweep& sweep, const std::filesystem::path& folder, std::uintmax_t limitBytes);

// The show's sweep: once what it loads is in, one sweep of the texture cache's folder on
// a worker, keeping what was used since the loads began; again after each restart() (a
// reload). Its line is logged on the caller's thread.
class CacheSweeper {
public:
    CacheSweeper();
    // Begins the sweep, or takes its result: true while it is still to do or running.
    bool step(std::uintmax_t limitBytes);
    int fd() const { return job_ ? job_->fd() : -1; }  // readable once the running sweep ends
    bool done() const { return done_; }                 // swept since the start or the last restart()
    // New content is being loaded: sweep again once it is in. A sweep running ends by itself.
    void restart();
    // The cache's size and limit as the last sweep left them; empty before the first
    // sweep ends, or with no cache.
    struct Size {
        std::uintmax_t bytes = 0, limitBytes = 0;  // limit 0: none
    };
    std::optional<Size> size() const { return size_; }

private:
    std::unique_ptr<BackgroundJob<CacheSweep>> job_;
    bool done_ = false;
    std::optional<Size> size_;
    std::filesystem::file_time_type loadsBegan_;  // entries used since then are the show's: kept
};

}  // namespace spheremap
