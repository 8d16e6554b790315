#include "screenshots.hpp"

#include <algorithm>
#include <chrono>

#include "log.hpp"

namespace spheremap {

namespace fs = std::filesystem;

fs::path Screenshots::request(const std::string& requested)
{
    if (requested.empty()) {
        const auto stamp = std::chrono::system_clock::now().time_since_epoch() / std::chrono::milliseconds(1);
        next_ = folder_ / ("spheremap-" + std::to_string(stamp) + ".png");
        return *next_;
    }
    // Whoever may use the control socket names the file: it stays in the folder.
    const bool plain = requested.find('/') == std::string::npos && requested.front() != '.' &&
                       requested.size() <= 200 &&
                       std::none_of(requested.begin(), requested.end(), [](char c) { return (unsigned char)c < 0x20; });
    if (!plain)
        throw InputError("screenshot '" + requested + "': expected a file name for the screenshots folder " +
                         folder_.string() + " (no '/', not starting with '.')");
    if (fs::path(requested).extension() != ".png")
        throw InputError("screenshot '" + requested + "': expected a name ending in .png");
    next_ = folder_ / requested;
    return *next_;
}

void Screenshots::write(Image pixels)
{
    const fs::path path = *next_;
    next_.reset();
    if (queued_.size() >= kQueued) {
        warn_(path.string() + ": " + std::to_string(kQueued + 1) + " screenshots are still being written to " +
              folder_.string() + "; no screenshot");
        return;
    }
    queued_.emplace_back(path, std::move(pixels));
    if (!writing_) startWriting();
}

void Screenshots::startWriting()
{
    auto next = std::move(queued_.front());
    queued_.pop_front();
    writingPath_ = next.first;
    writing_ = std::make_unique<BackgroundJob<bool>>([path = next.first, pixels = std::move(next.second)] {
        writeImage(path, pixels, {.replace = false, .sync = true});
        return true;
    });
}

void Screenshots::finished()
{
    try {
        writing_->take();
        logNotice("screenshot " + writingPath_.string());
    } catch (const std::exception& e) {
        warn_(std::string(e.what()) + "; no screenshot");
    }
    writing_.reset();
    if (!queued_.empty()) startWriting();
}

}  // namespace spheremap
