#pragma once
// Moves the first frame's page faults off the loop's thread.
//
// The first frame touches a few thousand fresh pages on the thread that owns GL: the
// driver's allocations for its first draw, each texture upload, an offscreen target. Each
// first touch is a page fault, and where faults are dear (12-15 us each in the
// paravirtualised VM we develop on, a few us on a small board) they are a large part of the
// time from exec to the first picture. A HeapWarmup takes a block of the main thread's heap
// and has a worker thread touch every page of it while the display and EGL come up;
// release() hands the block back to malloc, still resident, so the loop thread's next
// allocations find their pages already there.
#include <atomic>
#include <cstddef>
#include <thread>

namespace spheremap {

class HeapWarmup {
public:
    static constexpr std::size_t kDefaultBytes = std::size_t(24) << 20;
    // Allocations up to kMmapThreshold come from the heap, so the warm pages can serve them
    // (an offscreen 1080p target is 8 MB; glibc's default threshold would mmap it fresh).
    static constexpr std::size_t kMmapThreshold = std::size_t(16) << 20;
    // Free memory at the top of the heap is kept up to kTrimThreshold: the warm block, and
    // the driver's per-frame vertex storage of a big mesh, which glibc's default gives back
    // and faults in again every frame (bench mesh-100k: 104 -> 28 ms a frame here; at 24 MB
    // no gain, at 48 MB the 1M-triangle case holds 70 MB more).
    static constexpr std::size_t kTrimThreshold = std::size_t(32) << 20;

    explicit HeapWarmup(std::size_t bytes = kDefaultBytes);
    ~HeapWarmup() { release(); }
    HeapWarmup(const HeapWarmup&) = delete;
    HeapWarmup& operator=(const HeapWarmup&) = delete;

    // Whether the worker has touched the whole block.
    bool warm() const { return warm_.load(std::memory_order_acquire); }

    // Stops the worker where it is (the pages it has not reached are simply not warm yet)
    // and frees the block. Call it on the thread that will use the memory: glibc gives each
    // thread its own arena.
    void release();

private:
    static constexpr int kChunks = 3;  // each below kMmapThreshold, so each comes from the heap
    void* chunks_[kChunks] = {};
    std::size_t chunkBytes_ = 0;
    std::atomic<bool> stop_{false};
    std::atomic<bool> warm_{false};
    std::thread toucher_;
};

}  // namespace spheremap
