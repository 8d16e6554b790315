// Fuzz targets for the mesh formats: one file, two entry points chosen at build time
// (SPHEREMAP_FUZZ_GLTF): fuzz_obj reads the input as OBJ text, fuzz_gltf as glTF JSON or,
// when it starts with "glTF", as GLB. Only InputError may come out; anything else (another
// exception, a crash, a sanitizer report) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "errors.hpp"
#include "mesh_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    try {
        // A folder that does not exist: every external URI is refused or missing.
#ifdef SPHEREMAP_FUZZ_GLTF
        const bool binary = bytes.rfind("glTF", 0) == 0;
        const char* name = binary ? "/nonexistent/fuzz.glb" : "/nonexistent/fuzz.gltf";
        Mesh mesh = mesh_formats::finish(mesh_formats::readGltf(bytes, name, binary), name);
#else
        const char* name = "/nonexistent/fuzz.obj";
        Mesh mesh = mesh_formats::finish(mesh_formats::readObj(bytes, name), name);
#endif
        fitToUnitSphere(mesh);
    } catch (const InputError&) {
    }
    return 0;
}
