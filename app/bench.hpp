// The benchmark: each case runs in a child process of its own, so its first-frame time
// is measured from exec and its peak RSS is its own.
#pragma once

#include <string>
#include <vector>

#include "session.hpp"

namespace spheremap {

struct BenchOptions {
    int frames = 60;
    std::string caseName;                // for bench-case: clear, quad, scene or mesh
    std::vector<std::string> forwarded;  // bench's own flags, passed on to each case
};

// Runs the clear, quad, scene and mesh (a 1-million-triangle OBJ) cases and prints a table
// and the ratios.
int bench(const char* self, const BenchOptions& options);
// One case, in the child: prints "first-frame" when frame 0 is done, then its timings.
int benchOneCase(const Overrides& overrides, const BenchOptions& options, const OpenDisplay& openDisplay);

}  // namespace spheremap
