// The decoder server: one process that loads the image module once and starts each
// decoder child (app/decode/decoder.hpp) as a copy of itself, so a first boot with nine maps to
// decode loads OpenImageIO's ~270 libraries once, not nine times (0.5 s of CPU each here,
// 1-2 s on a Pi 4, over 20 s in an emulated board). Each child is still a process of its
// own with its own limits and filter, and it is the show's child (a subreaper: it adopts them),
// so the show waits for it, watches its CPU and kills it as it does a child it started.
// The server leaves after some seconds without requests; the show starts another when it
// needs one, and starts children itself if no server will run.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace spheremap {

// Starts `executable` with `args`: stdin and stderr /dev/null, stdout `output` (-1:
// /dev/null), `control` on descriptor 3 (-1: none), no signals blocked. Throws on failure.
pid_t spawnDecoderProcess(const std::filesystem::path& executable, const std::vector<std::string>& args, int output,
                          int control);

// The show's side. Thread-safe: the start-up job and the preload worker decode at once.
class DecoderServer {
public:
    struct Started {
        pid_t pid;   // the decoder child, the show's own
        int output;  // the read end of its reply pipe, owned by the caller
    };
    // A decoder child started by the server with `args` (as `spheremap decode-child`
    // takes them), or nothing when no server will run (the caller starts one itself).
    std::optional<Started> start(const std::filesystem::path& executable, const std::vector<std::string>& args);
    // Lets the server go and waits (up to 3 s) for it to leave, so it is never left to init;
    // the destructor's work, at the show's exit. A later start() starts another.
    void shutDown();
    ~DecoderServer();

    // For tests: how long an idle server stays, how many servers were started, the running one.
    void setIdleSeconds(int seconds);
    int serversStarted() const;
    pid_t serverPid() const;

private:
    bool launch(const std::filesystem::path& executable);
    void stop();

    mutable std::mutex mutex_;
    std::filesystem::path executable_;
    pid_t pid_ = -1;
    int socket_ = -1;
    std::shared_ptr<std::atomic<bool>> exited_;  // set by the thread that reaps it
    bool refused_ = false;                       // it cannot start children here: never again
    int idleSeconds_ = 10;
    int started_ = 0;
};

// The server's side, `spheremap decode-server IDLE_SECONDS` with the show's socket on
// descriptor 3; returns the exit status.
int runDecoderServer(int argc, char** argv);

}  // namespace spheremap
