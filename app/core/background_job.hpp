// Work begun on a thread of its own, so that start-up can go on beside it (the display
// and EGL coming up while a map is read or a model decoded); its end is a readable
// eventfd, so the poll loop learns of it with everything else and nothing waits or spins.
// The result is taken on the owner's thread. An owner that goes first (the show stopped,
// or a reload chose another model, while a decoder still runs) leaves the thread to end by
// itself: the work holds only copies, and work that takes the `abandoned` flag sees it
// set, so a decoder it waits for is stopped at once instead of finishing for nobody.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <unistd.h>

namespace spheremap {

template <typename T>
class BackgroundJob {
public:
    explicit BackgroundJob(std::function<T()> work)
        : BackgroundJob(std::function<T(const std::atomic<bool>&)>([work = std::move(work)](const std::atomic<bool>&) { return work(); }))
    {
    }
    // The work is told, through `abandoned`, once this job's owner has let it go.
    explicit BackgroundJob(std::function<T(const std::atomic<bool>& abandoned)> work) : state_(std::make_shared<State>())
    {
        // The thread starts with every signal blocked: SIGTERM and SIGHUP are the loop's to
        // read from its signalfd, and one delivered to a worker would end the process
        // without the display's clean-up. (A decoder child's mask is set at its spawn.)
        sigset_t all, previous;
        sigfillset(&all);
        pthread_sigmask(SIG_SETMASK, &all, &previous);
        std::thread([state = state_, work = std::move(work)] {
            std::optional<T> value;
            std::exception_ptr error;
            try {
                value.emplace(work(state->abandoned));
            } catch (...) {
                error = std::current_exception();
            }
            {
                const std::lock_guard lock(state->mutex);
                state->value = std::move(value);
                state->error = error;
                state->done = true;
            }
            state->finished.notify_all();
            eventfd_write(state->fd, 1);
        }).detach();
        pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    }
    ~BackgroundJob() { state_->abandoned = true; }
    BackgroundJob(const BackgroundJob&) = delete;
    BackgroundJob& operator=(const BackgroundJob&) = delete;

    // Readable once the work has ended (for poll()).
    int fd() const { return state_->fd; }
    bool done() const
    {
        const std::lock_guard lock(state_->mutex);
        return state_->done;
    }
    // Waits for the end; its value, or what it threw, thrown here. Once only.
    T take()
    {
        std::unique_lock lock(state_->mutex);
        state_->finished.wait(lock, [&] { return state_->done; });
        if (state_->error) std::rethrow_exception(state_->error);
        if (!state_->value) throw std::logic_error("BackgroundJob::take() called twice");
        T value = std::move(*state_->value);
        state_->value.reset();
        return value;
    }

private:
    struct State {
        State() : fd(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK))
        {
            if (fd < 0) throw std::runtime_error("eventfd failed");
        }
        ~State() { close(fd); }
        int fd;
        std::mutex mutex;
        std::condition_variable finished;
        bool done = false;
        std::atomic<bool> abandoned{false};
        std::optional<T> value;
        std::exception_ptr error;
    };
    std::shared_ptr<State> state_;
};

}  // namespace spheremap
