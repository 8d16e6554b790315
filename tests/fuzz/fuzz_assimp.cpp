// Fuzz target for the formats read through assimp (FBX, COLLADA, STL, PLY, 3DS): the
// input's first byte picks the format (its value modulo 5), the rest is the file. Only
// InputError may come out. Assimp is Debian's shared library, uninstrumented: the fuzzer
// is guided by our own code's coverage (the declared-size checks, the instance count, the
// conversion) and mostly mutates its seeds. In the show these files are decoded in the
// confined child, where a crash inside assimp is one line; here it is a finding to look at.
#include <cstddef>
#include <cstdint>
#include <string>

#include "errors.hpp"
#include "mesh_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    if (size == 0) return 0;
    static const char* const names[] = {"/nonexistent/fuzz.fbx", "/nonexistent/fuzz.dae", "/nonexistent/fuzz.stl",
                                        "/nonexistent/fuzz.ply", "/nonexistent/fuzz.3ds"};
    const char* name = names[data[0] % 5];
    try {
        // A folder that does not exist: every part the file names is refused or missing.
        Mesh mesh = mesh_formats::finish(mesh_formats::readAssimp(std::string(reinterpret_cast<const char*>(data) + 1, size - 1), name), name);
        fitToUnitSphere(mesh);
    } catch (const InputError&) {
    }
    return 0;
}
