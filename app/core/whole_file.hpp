// Writing a file so that it is whole or not there at all: the bytes go to a fresh
// temporary file beside it (created O_EXCL, so no link or FIFO planted there is followed
// or opened), every write and the close are checked, the data is synced where asked, and
// only then is the temporary renamed into place. A full disk, a read-only folder or an
// I/O error is reported, never a truncated file left under the name (render, convert,
// bake, screenshots and the cache entries all write through this).
#pragma once

#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>

namespace spheremap {

struct WholeFileOptions {
    bool replace = true;  // false: an existing file (or link) under the name is an error (EEXIST)
    bool sync = true;     // fsync before the rename (a cache entry, rebuilt if lost, skips it)
};

// The temporary's name: the file's, with this and six random characters after it (the
// cache sweep recognises and removes one left behind by a crash).
inline constexpr const char* kTemporarySuffix = ".XXXXXX";

// Writes `parts` in order as `path`. Returns an empty string, or why not: the failing
// step's error ("No space left on device", "File exists", ...); the temporary is gone.
std::string writeWholeFile(const std::filesystem::path& path,
                           std::initializer_list<std::pair<const void*, std::size_t>> parts,
                           const WholeFileOptions& options = {});

}  // namespace spheremap
