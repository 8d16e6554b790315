#include "heap_warmup.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <system_error>

namespace spheremap {

HeapWarmup::HeapWarmup(std::size_t bytes)
{
#ifndef SPHEREMAP_SANITIZE  // the sanitizers' allocator is not glibc's: nothing to warm
    chunkBytes_ = bytes / kChunks;
    if (chunkBytes_ == 0) return;
    // Fixed thresholds: big requests from the heap, and a free block is kept, not trimmed.
    // (glibc raises its dynamic thresholds to about these values anyway once a process has
    // freed a few large blocks.)
    mallopt(M_MMAP_THRESHOLD, int(kMmapThreshold));
    mallopt(M_TRIM_THRESHOLD, int(bytes * 2));
    for (auto& chunk : chunks_) chunk = std::malloc(chunkBytes_);
    const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE));
    try {
        toucher_ = std::thread([this, page] {
            for (void* chunk : chunks_) {
                if (!chunk) continue;
                volatile char* bytes = static_cast<volatile char*>(chunk);  // volatile: the stores must happen
                for (std::size_t offset = 0; offset < chunkBytes_; offset += page) bytes[offset] = 0;
            }
        });
    } catch (const std::system_error&) {  // no thread to spare (a TasksMax): start cold
        release();
    }
#else
    (void)bytes;
#endif
}

void HeapWarmup::release()
{
    if (toucher_.joinable()) toucher_.join();
    for (auto& chunk : chunks_) {
        std::free(chunk);
        chunk = nullptr;
    }
}

}  // namespace spheremap
