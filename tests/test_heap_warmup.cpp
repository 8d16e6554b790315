// HeapWarmup: after release(), this thread's next allocations land on pages that are
// already resident (no page fault on first touch).
#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "heap_warmup.hpp"

namespace spheremap {
namespace {

#ifndef SPHEREMAP_SANITIZE  // the sanitizers bring their own allocator, which HeapWarmup leaves alone
long minorFaults()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_minflt;
}

// Allocates `bytes` on this thread, writes one byte per page, frees: the page faults it took.
long faultsToTouch(std::size_t bytes)
{
    const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE));
    const long before = minorFaults();
    volatile char* block = static_cast<volatile char*>(std::malloc(bytes));
    for (std::size_t offset = 0; offset < bytes; offset += page) block[offset] = 1;
    const long faults = minorFaults() - before;
    std::free(const_cast<char*>(block));
    return faults;
}

TEST(HeapWarmup, AfterReleaseThisThreadsNextAllocationFindsItsPagesResident)
{
    // Transparent huge pages set to "always" would fault a fresh 8 MB block in a few faults
    // with or without the warm-up: off for this process, whatever the system's setting.
    ASSERT_EQ(prctl(PR_SET_THP_DISABLE, 1, 0, 0, 0), 0);
    constexpr std::size_t kBlock = std::size_t(8) << 20;  // 2048 pages of 4 KiB
    const long pages = long(kBlock / std::size_t(sysconf(_SC_PAGESIZE)));
    {
        HeapWarmup warmup(HeapWarmup::kDefaultBytes);
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
        while (!warmup.warm() && std::chrono::steady_clock::now() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        ASSERT_TRUE(warmup.warm()) << "the worker did not touch 24 MB within 30 s";
        warmup.release();
        warmup.release();  // a second release is a no-op (glibc would abort on a double free)
        // Without the warm-up nearly every page would fault (a fresh 8 MB block is mmapped).
        EXPECT_LT(faultsToTouch(kBlock), pages / 10);
    }
}

// A release before the worker is done stops it at once: the display must not wait for it.
TEST(HeapWarmup, AnEarlyReleaseStopsTheWorkerAtOnce)
{
    HeapWarmup warmup(std::size_t(3) << 30);  // far more than it can touch in time (or, refused, nothing to touch)
    const auto start = std::chrono::steady_clock::now();
    warmup.release();
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
    EXPECT_FALSE(warmup.warm());
}
#endif

}  // namespace
}  // namespace spheremap
