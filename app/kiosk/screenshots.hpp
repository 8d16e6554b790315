// Screenshots of the running show (a button's Screenshot action, `ctl screenshot [NAME]`):
// the next frame's pixels are read on the loop's thread, and the PNG is encoded and
// written beside it, so a slow disk, a full one, or a FIFO planted under the name never
// holds a frame. Names are confined to the screenshots folder: a plain file name (no '/',
// no leading '.'), never replacing what is there, never following a link.
#pragma once

#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "background_job.hpp"
#include "errors.hpp"
#include "image.hpp"

namespace spheremap {

class Screenshots {
public:
    Screenshots(std::filesystem::path folder, Warn warn) : folder_(std::move(folder)), warn_(std::move(warn)) {}

    // Where the next frame goes: `requested` (a name), or spheremap-<ms since the epoch>.png
    // when empty. Throws InputError (one line) for a name that is not allowed.
    std::filesystem::path request(const std::string& requested);
    bool wanted() const { return next_.has_value(); }
    // The frame's pixels, read by the caller: written beside the loop.
    void write(Image pixels);
    // The write in progress, for the loop to poll (-1: none); finished() says how it went.
    int fd() const { return writing_ ? writing_->fd() : -1; }
    void finished();

private:
    std::filesystem::path folder_;
    Warn warn_;
    void startWriting();

    std::optional<std::filesystem::path> next_;
    // Read, waiting for the one being written (at most kQueued: a disk this slow gets no
    // pile of pictures in memory).
    static constexpr std::size_t kQueued = 3;
    std::deque<std::pair<std::filesystem::path, Image>> queued_;
    std::filesystem::path writingPath_;
    std::unique_ptr<BackgroundJob<bool>> writing_;
};

}  // namespace spheremap
