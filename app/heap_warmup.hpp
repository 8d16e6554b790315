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
#include <cstddef>
#include <thread>

namespace spheremap {

class HeapWarmup {
public:
    // Allocations up to mmapThreshold come from the heap, so the warm pages can serve them
    // (an offscreen 1080p target is 8 MB; glibc's own default would mmap it fresh).
    static constexpr std::size_t kDefaultBytes = std::size_t(24) << 20;
    static constexpr std::size_t kMmapThreshold = std::size_t(16) << 20;

    explicit HeapWarmup(std::size_t bytes = kDefaultBytes);
    ~HeapWarmup() { release(); }
    HeapWarmup(const HeapWarmup&) = delete;
    HeapWarmup& operator=(const HeapWarmup&) = delete;

    // Waits for the worker (it only touches memory) and frees the block. Call it on the
    // thread that will use the memory: glibc gives each thread its own arena.
    void release();

private:
    static constexpr int kChunks = 3;  // each below kMmapThreshold, so each comes from the heap
    void* chunks_[kChunks] = {};
    std::size_t chunkBytes_ = 0;
    std::thread toucher_;
};

}  // namespace spheremap
