// Mesh files: the entry point, reading a file safely, the budget, and the finishing step
// every format shares. The formats themselves: mesh_obj.cpp and mesh_gltf.cpp.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "errors.hpp"
#include "mesh_formats.hpp"

namespace spheremap::mesh_formats {

namespace fs = std::filesystem;

void fail(const fs::path& path, const std::string& what, const std::string& remedy)
{
    throw InputError(path.string() + ": " + what + " (" + remedy + ")");
}

void checkBudget(const fs::path& path, std::size_t vertices, std::size_t triangles)
{
    constexpr const char* kReduce = "reduce it, e.g. with Blender's Decimate modifier, and export again";
    if (vertices > kMaxVertices)
        fail(path, "has " + std::to_string(vertices) + " vertices, over the limit of " + std::to_string(kMaxVertices),
             kReduce);
    if (triangles > kMaxTriangles)
        fail(path,
             "has " + std::to_string(triangles) + " triangles, over the limit of " + std::to_string(kMaxTriangles),
             kReduce);
}

namespace {

struct FileDescriptor {
    int fd;
    ~FileDescriptor()
    {
        if (fd >= 0) close(fd);
    }
};

}  // namespace

std::optional<fs::path> resolveInside(const fs::path& folder, const fs::path& name)
{
    std::error_code error;
    const fs::path base = fs::canonical(folder, error);
    if (error) return std::nullopt;
    const fs::path target = fs::weakly_canonical(base / name, error);  // a missing file: said when it is read
    if (error) return std::nullopt;
    const auto [end, unused] = std::mismatch(base.begin(), base.end(), target.begin(), target.end());
    if (end != base.end()) return std::nullopt;
    return target;
}

std::string readFileCapped(const fs::path& path, std::size_t limit, const char* what)
{
    // Non-blocking open: a FIFO in place of the file must not hang the start.
    FileDescriptor file{open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
    if (file.fd < 0) {
        const int error = errno;
        if (error == ENOENT || error == ENOTDIR) fail(path, std::string("no such ") + what, "check the path");
        if (error == EACCES || error == EPERM)
            fail(path, "permission denied", "let the user spheremap runs as read it, e.g. chmod a+r");
        fail(path, std::string("cannot open the ") + what + ": " + std::strerror(error), "check the file");
    }
    struct stat info {};
    if (fstat(file.fd, &info) != 0) fail(path, std::strerror(errno), "check the file");
    if (S_ISDIR(info.st_mode)) fail(path, "is a folder, not a file", "name the file itself");
    if (!S_ISREG(info.st_mode)) fail(path, "is not a regular file (a pipe or a device)", "name a file");
    if (std::size_t(info.st_size) > limit)
        fail(path,
             "is " + std::to_string(info.st_size >> 20) + " MB, over the limit of " + std::to_string(limit >> 20) +
                 " MB",
             "reduce it, e.g. with Blender's Decimate modifier");
    std::string bytes(std::size_t(info.st_size), '\0');
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t got = read(file.fd, bytes.data() + done, bytes.size() - done);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) fail(path, std::string("read error: ") + std::strerror(errno), "check the disk");
        if (got == 0) break;  // shrank while we read: use what is there
        done += std::size_t(got);
    }
    bytes.resize(done);
    return bytes;
}

std::string oneLine(std::string text)
{
    std::replace_if(
        text.begin(), text.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
    while (!text.empty() && text.back() == ' ') text.pop_back();
    return text.empty() ? "cannot be read" : text;
}

int jsonDepth(std::string_view json, int limit)
{
    int depth = 0, deepest = 0;
    bool inString = false;
    for (std::size_t i = 0; i < json.size(); ++i) {
        const char c = json[i];
        if (inString) {
            if (c == '\\') ++i;  // the escaped character cannot end the string
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
            if (deepest > limit) return deepest;
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return deepest;
}

Mesh finish(Mesh mesh, const fs::path& path)
{
    if (mesh.indices.empty())
        fail(path, "the file has no triangles", "export triangle faces, not points or lines");

    // In double: float coordinates near 3e38 overflow a float box or a float cross product.
    const auto [centre, radius] = boundingSphere(mesh);
    // Smaller than the smallest normal float: scaled up it would be a few coarse steps.
    if (!(radius >= double(FLT_MIN)))
        fail(path, "the mesh has no visible size (every vertex lies within 1e-38 of one point)",
             "scale the model up and export it again");
    // Twice the area, on the mesh scaled to the unit sphere: a visible object covers at
    // least a pixel's worth (about 1e-6 at 4K).
    double area = 0.0;
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const glm::dvec3 a(mesh.vertices[mesh.indices[t]].position);
        const glm::dvec3 b(mesh.vertices[mesh.indices[t + 1]].position);
        const glm::dvec3 c(mesh.vertices[mesh.indices[t + 2]].position);
        area += glm::length(glm::cross((b - a) / radius, (c - a) / radius));
    }
    if (!(area >= 1e-9))
        fail(path,
             "the triangles have no visible area (all degenerate or collinear, or flattened by a transform "
             "of zeros)",
             kFix);

    auto noNormal = [](const Vertex& v) { return v.normal == glm::vec3(0.0f); };
    if (std::any_of(mesh.vertices.begin(), mesh.vertices.end(), noNormal)) {
        const std::vector<glm::vec3> smooth = smoothNormals(mesh);
        for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
            if (noNormal(mesh.vertices[i])) mesh.vertices[i].normal = smooth[i];
    }
    // Missing UVs: longitude / latitude seen from the centre, as on the built-in sphere.
    for (Vertex& vertex : mesh.vertices) {
        if (!std::isnan(vertex.uv.x) && !std::isnan(vertex.uv.y)) continue;
        const glm::dvec3 d = (glm::dvec3(vertex.position) - centre) / radius;
        const double length = glm::length(d);
        const double u = std::atan2(-d.z, d.x) / (2.0 * std::numbers::pi);
        const double v = length > 0.0 ? std::asin(std::clamp(d.y / length, -1.0, 1.0)) : 0.0;
        vertex.uv = glm::vec2(u < 0.0 ? u + 1.0 : u, v / std::numbers::pi + 0.5);
    }
    mesh.closed = false;  // a file does not say whether its surface is closed
    return mesh;
}

}  // namespace spheremap::mesh_formats

namespace spheremap {

Mesh loadMesh(const std::filesystem::path& path)
{
    using namespace mesh_formats;
    if (path.empty())
        throw InputError("mesh: no file named (set mesh to sphere, torus, torus-knot or a model file: .obj, .gltf, .glb, .fbx, .dae, .stl, .ply or .3ds)");
    std::string ext = path.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".obj" && ext != ".gltf" && ext != ".glb" && !readByAssimp(ext)) {
        std::error_code ec;
        if (!fs::exists(path, ec)) fail(path, "no such mesh file", "check the path");
        fail(path, "unknown mesh format '" + ext + "'", "use an .obj, .gltf, .glb, .fbx, .dae, .stl, .ply or .3ds file");
    }
    Mesh mesh;
    {  // the file's bytes are gone before the finishing step needs its memory
        std::string bytes = readFileCapped(path, kMaxFileBytes, "mesh file");
        if (ext == ".obj") mesh = readObj(bytes, path);
        else if (ext == ".gltf" || ext == ".glb") mesh = readGltf(bytes, path, ext == ".glb");
        else mesh = readAssimp(std::move(bytes), path);
    }
    return finish(std::move(mesh), path);
}

}  // namespace spheremap
