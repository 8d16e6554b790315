#include "heap_warmup.hpp"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <iterator>

namespace spheremap {

HeapWarmup::HeapWarmup(std::size_t bytes)
{
#ifndef SPHEREMAP_SANITIZE  // the sanitizers' allocator is not glibc's: nothing to warm
    chunkBytes_ = bytes / kChunks;
    if (chunkBytes_ == 0) return;
    // Fixed thresholds (glibc's dynamic ones move within the same range, up to 32 and 64 MB,
    // but only after the process has freed large mmapped blocks). A 32-bit glibc refuses an
    // mmap threshold over 512 KiB: the chunks would be mmapped, all cost and no warm pages.
    if (mallopt(M_MMAP_THRESHOLD, int(kMmapThreshold)) != 1 || mallopt(M_TRIM_THRESHOLD, int(kTrimThreshold)) != 1)
        return;
    for (auto& chunk : chunks_) chunk = std::malloc(chunkBytes_);
    if (std::find(std::begin(chunks_), std::end(chunks_), nullptr) != std::end(chunks_)) {  // not the memory to spare
        release();
        return;
    }
    const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE));
    try {
        toucher_ = std::thread([this, page] {
            for (void* chunk : chunks_) {
                volatile char* bytes = static_cast<volatile char*>(chunk);  // volatile: the stores must happen
                for (std::size_t offset = 0; offset < chunkBytes_; offset += page) {
                    if (stop_.load(std::memory_order_relaxed)) return;
                    bytes[offset] = 0;
                }
            }
            warm_.store(true, std::memory_order_release);
        });
    } catch (const std::exception&) {  // no thread to spare (a TasksMax): start cold
        release();
    }
#else
    (void)bytes;
#endif
}

void HeapWarmup::release()
{
    stop_.store(true, std::memory_order_relaxed);
    if (toucher_.joinable()) toucher_.join();
    for (auto& chunk : chunks_) {
        std::free(chunk);
        chunk = nullptr;
    }
}

}  // namespace spheremap
