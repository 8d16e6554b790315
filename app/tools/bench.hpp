// The benchmark: each case runs in a child process of its own, so its first-frame time
// is measured from exec and its peak RSS is its own.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "session.hpp"

namespace spheremap {

struct BenchOptions {
    int frames = 60;
    std::string caseName;                // for bench-case: clear, quad, scene or mesh
    bool compare = false;                // print each case's ratio to the textured quad
    bool steps = false;                  // print the start-up steps of clear and scene
    std::vector<std::string> forwarded;  // bench's own flags, passed on to each case
};

// Runs every case of the table in bench.cpp and prints their figures, and what they say
// about which output sizes and render scales fit a 60 Hz refresh here. `self` is the
// spheremap binary that runs each case (Platform::self).
int bench(const std::filesystem::path& self, const BenchOptions& options);
// One case, in the child: prints "first-frame" when frame 0 is done, then its timings.
int benchOneCase(const Overrides& overrides, const BenchOptions& options, const OpenDisplay& openDisplay);

// `spheremap bench-mesh-cache FILE`: FILE loaded through an empty cache (decoded, stored),
// then again (from the cache); prints wall and CPU time of each. Returns the exit status.
int benchMeshCache(const std::filesystem::path& file);

}  // namespace spheremap
