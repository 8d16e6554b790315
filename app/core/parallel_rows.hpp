// Runs row(y) for every y in [0, rows) on `threads` threads (0: one per core, up to 8).
// Rows are independent and each is computed the same way wherever it runs, so a result
// built this way does not depend on the thread count (bake's assets are bit-exact).
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace spheremap {

template <class RowFn>
void forEachRow(int rows, int threads, const RowFn& row)
{
    if (threads <= 0) threads = std::clamp(int(std::thread::hardware_concurrency()), 1, 8);
    std::atomic<int> next{0};
    auto work = [&] {
        for (int y = next++; y < rows; y = next++) row(y);
    };
    std::vector<std::jthread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back(work);
    work();
}

}  // namespace spheremap
