#include "whole_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fd_io.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

// rename() that refuses an existing name: renameat2's RENAME_NOREPLACE, or where a
// filesystem lacks it, link() (which never replaces) and unlink.
int renameNoReplace(const char* from, const char* to)
{
    if (renameat2(AT_FDCWD, from, AT_FDCWD, to, RENAME_NOREPLACE) == 0) return 0;
    if (errno != EINVAL && errno != ENOSYS) return -1;
    if (link(from, to) != 0) return -1;
    unlink(from);
    return 0;
}

}  // namespace

std::string writeWholeFile(const fs::path& path, std::initializer_list<std::pair<const void*, std::size_t>> parts,
                           const WholeFileOptions& options)
{
    std::string temporary = path.string() + kTemporarySuffix;
    const int fd = mkostemp(temporary.data(), O_CLOEXEC);
    if (fd < 0) return std::strerror(errno);
    int error = 0;
    fchmod(fd, 0644);  // mkostemp makes it 0600; the file is for people and other programs
    for (const auto& [data, size] : parts)
        if (error == 0 && !writeAll(fd, data, size)) error = errno ? errno : ENOSPC;  // a write of 0 bytes: full
    if (error == 0 && options.sync && fsync(fd) != 0) error = errno;
    if (close(fd) != 0 && error == 0) error = errno;  // NFS and some FUSE filesystems report here
    if (error == 0 && (options.replace ? rename(temporary.c_str(), path.c_str()) : renameNoReplace(temporary.c_str(), path.c_str())) != 0)
        error = errno;
    if (error != 0) {
        unlink(temporary.c_str());
        return std::strerror(error);
    }
    if (options.sync) {  // the rename itself, on filesystems that need the folder synced
        const Fd folder(open(path.has_parent_path() ? path.parent_path().c_str() : ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC));
        if (folder.get() >= 0) fsync(folder.get());
    }
    return {};
}

}  // namespace spheremap
