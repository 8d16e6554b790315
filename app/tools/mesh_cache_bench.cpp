// `spheremap bench-mesh-cache FILE`: what the mesh cache saves at start-up. Each run loads
// FILE through an empty cache (the decoder child parses it, the mesh is stored) and then
// again (read from the cache, no child); wall and CPU time (this process and its
// children) to the loaded Mesh, medians over the runs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include "bench.hpp"
#include "decoder.hpp"
#include "log.hpp"
#include "mesh_cache.hpp"

namespace spheremap {

namespace {

double cpuMs()
{
    double total = 0;
    for (const int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
        rusage usage{};
        getrusage(who, &usage);
        total += (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) * 1e3 + (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e3;
    }
    return total;
}

struct Timing {
    double wallMs = 0, cpuMs = 0;
};

double median(std::vector<double> values)
{
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
}

}  // namespace

int benchMeshCache(const std::filesystem::path& file)
{
    namespace fs = std::filesystem;
    constexpr int kRuns = 5;
    const fs::path folder = fs::temp_directory_path() / ("spheremap-mesh-cache-bench-" + std::to_string(getpid()));
    int decodes = 0;
    const auto decode = [&](const fs::path& path) {
        ++decodes;
        return decodeMeshAtArmsLength(path);
    };
    auto timed = [&](Mesh& mesh) {
        mesh = Mesh{};  // the last run's arrays are not freed inside the timing
        const double cpuBefore = cpuMs();
        const auto start = std::chrono::steady_clock::now();
        mesh = loadMeshThroughCache(folder, file, decode);
        return Timing{std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(),
                      cpuMs() - cpuBefore};
    };
    std::vector<double> firstWall, firstCpu, cachedWall, cachedCpu;
    Mesh first, cached;
    std::error_code ignored;
    for (int run = 0; run < kRuns; ++run) {
        fs::remove_all(folder, ignored);
        const Timing a = timed(first);
        const int decodesBefore = decodes;
        const Timing b = timed(cached);
        if (decodes != decodesBefore || !fs::exists(cachedMeshPath(folder, meshCacheKey(file)))) {
            fs::remove_all(folder, ignored);
            throw InputError(file.string() + ": the mesh was not stored in the cache (is " + folder.string() + " writable?)");
        }
        firstWall.push_back(a.wallMs), firstCpu.push_back(a.cpuMs);
        cachedWall.push_back(b.wallMs), cachedCpu.push_back(b.cpuMs);
    }
    const auto entryBytes = fs::file_size(cachedMeshPath(folder, meshCacheKey(file)), ignored);
    fs::remove_all(folder, ignored);
    const bool same = first.vertices.size() == cached.vertices.size() && first.indices == cached.indices &&
                      std::equal(first.vertices.begin(), first.vertices.end(), cached.vertices.begin(), [](const Vertex& x, const Vertex& y) {
                          return x.position == y.position && x.normal == y.normal && x.uv == y.uv;
                      });
    std::printf("%s: %zu triangles, %zu vertices; cache entry %.1f MB; medians of %d runs\n", file.string().c_str(),
                first.indices.size() / 3, first.vertices.size(), double(entryBytes) / 1e6, kRuns);
    std::printf("%-42s %8.1f ms wall %8.1f ms CPU\n",
                childDecoderEnabled() ? "first load (decoded in a child, stored):" : "first load (decoded, stored):",
                median(firstWall), median(firstCpu));
    std::printf("%-42s %8.1f ms wall %8.1f ms CPU (%.1fx less wall time)%s\n", "from the mesh cache:", median(cachedWall),
                median(cachedCpu), median(firstWall) / median(cachedWall), same ? "" : "; NOT the same mesh");
    return same ? 0 : 1;
}

}  // namespace spheremap
