// Mesh files: OBJ through tinyobjloader, glTF / GLB through tinygltf. Neither library checks
// enough on its own, so every index and byte range is checked here before it is used.
#include "image.hpp"
#include "mesh.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <tuple>
#include <type_traits>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <tiny_gltf.h>
#include <tiny_obj_loader.h>

namespace spheremap {

namespace {

namespace fs = std::filesystem;
constexpr const char* kFix = "fix or re-export the mesh";

[[noreturn]] void fail(const fs::path& path, const std::string& what, const std::string& remedy)
{
    throw InputError(path.string() + ": " + what + " (" + remedy + ")");
}

// Library messages come as several lines; ours are one.
std::string oneLine(std::string text)
{
    std::replace_if(
        text.begin(), text.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
    while (!text.empty() && text.back() == ' ') text.pop_back();
    return text.empty() ? "cannot be read" : text;
}

// Loaders leave a missing normal zero and a missing UV NaN; finish() fills them in.
constexpr float kNoUv = std::numeric_limits<float>::quiet_NaN();

glm::vec3 unitOrZero(glm::vec3 n)
{
    const float length = glm::length(n);
    return length > 0.0f && std::isfinite(length) ? n / length : glm::vec3(0.0f);
}

Mesh finish(Mesh mesh, const fs::path& path)
{
    if (mesh.indices.empty())
        fail(path, "the file has no triangles", "export triangle faces, not points, lines or strips");
    auto noNormal = [](const Vertex& v) { return v.normal == glm::vec3(0.0f); };
    if (std::any_of(mesh.vertices.begin(), mesh.vertices.end(), noNormal)) {
        Mesh smooth = mesh;
        computeNormals(smooth);
        for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
            if (noNormal(mesh.vertices[i])) mesh.vertices[i].normal = smooth.vertices[i].normal;
    }
    // Missing UVs: longitude / latitude seen from the centroid, as on the built-in sphere.
    glm::dvec3 centroid(0.0);
    for (const Vertex& v : mesh.vertices) centroid += glm::dvec3(v.position);
    centroid /= double(mesh.vertices.size());
    for (Vertex& vertex : mesh.vertices) {
        if (!std::isnan(vertex.uv.x) && !std::isnan(vertex.uv.y)) continue;
        const glm::dvec3 d = glm::dvec3(vertex.position) - centroid;
        const double length = glm::length(d);
        const double u = std::atan2(-d.z, d.x) / (2.0 * std::numbers::pi);
        const double v = length > 0.0 ? std::asin(std::clamp(d.y / length, -1.0, 1.0)) : 0.0;
        vertex.uv = glm::vec2(u < 0.0 ? u + 1.0 : u, v / std::numbers::pi + 0.5);
    }
    mesh.closed = false;  // a file does not say whether its surface is closed
    return mesh;
}

// ---- OBJ ----

tinyobj::ObjReader parseObj(const std::string& text, bool triangulate, const fs::path& path)
{
    tinyobj::ObjReaderConfig config;
    config.triangulate = triangulate;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    // No material text: materials never matter here, and a missing .mtl is then no error.
    if (!reader.ParseFromString(text, "", config)) fail(path, oneLine(reader.Error()), kFix);
    return reader;
}

// tinyobjloader keeps out-of-range indices (a warning at most) and resolves negative ones
// that reach before the start to negative numbers, so each is checked against its array.
void checkIndex(const fs::path& path, std::size_t face, int index, std::size_t count, const char* what,
                const char* plural)
{
    if (index >= 0 && std::size_t(index) < count) return;
    // Back to the number in the file: 1-based, or negative counting back from the end.
    const long long written = index >= 0 ? index + 1LL : index - static_cast<long long>(count);
    fail(path,
         "face " + std::to_string(face) + " uses " + what + " index " + std::to_string(written) +
             " but the file has " + std::to_string(count) + " " + plural,
         kFix);
}

// Checks the faces as written, so errors can name the face.
bool checkObjFaces(const tinyobj::ObjReader& reader, const fs::path& path)
{
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    std::size_t face = 0;
    bool polygons = false;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& indices = shape.mesh.indices;
        std::size_t at = 0;
        for (unsigned char corners : shape.mesh.num_face_vertices) {
            ++face;
            // The library counts corners in a byte: a bigger face makes the counts not add up.
            if (corners == 0 || at + corners > indices.size()) break;
            polygons = polygons || corners > 3;
            for (std::size_t k = at; k < at + corners; ++k) {
                const tinyobj::index_t& i = indices[k];
                checkIndex(path, face, i.vertex_index, attrib.vertices.size() / 3, "vertex", "vertices");
                if (i.texcoord_index != -1)  // -1: none given
                    checkIndex(path, face, i.texcoord_index, attrib.texcoords.size() / 2,
                               "texture coordinate", "texture coordinates");
                if (i.normal_index != -1)
                    checkIndex(path, face, i.normal_index, attrib.normals.size() / 3, "normal", "normals");
            }
            at += corners;
        }
        if (at != indices.size())
            fail(path, "face " + std::to_string(face) + " has more than 255 corners",
                 "split it or export triangles");
    }
    return polygons;
}

Mesh loadObj(const fs::path& path)
{
    std::ifstream file(path, std::ios::binary);
    std::ostringstream text;
    text << file.rdbuf();
    if (!file) fail(path, "cannot read the file", "check its permissions");
    tinyobj::ObjReader reader = parseObj(text.str(), false, path);
    // Parsed untriangulated first: with bad indices the library silently drops quads.
    if (checkObjFaces(reader, path)) reader = parseObj(text.str(), true, path);

    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    Mesh mesh;
    std::map<std::tuple<int, int, int>, std::uint32_t> corners;  // one vertex per distinct corner
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        for (const tinyobj::index_t& i : shape.mesh.indices) {
            const auto [it, added] = corners.try_emplace({i.vertex_index, i.normal_index, i.texcoord_index},
                                                         std::uint32_t(mesh.vertices.size()));
            mesh.indices.push_back(it->second);
            if (!added) continue;
            Vertex& v =
                mesh.vertices.emplace_back(Vertex{glm::vec3(0.0f), glm::vec3(0.0f), glm::vec2(kNoUv)});
            v.position = glm::make_vec3(&attrib.vertices[3 * std::size_t(i.vertex_index)]);
            if (!std::isfinite(v.position.x + v.position.y + v.position.z))
                fail(path, "vertex " + std::to_string(i.vertex_index + 1) + " is not finite", kFix);
            if (i.normal_index >= 0)
                v.normal = unitOrZero(glm::make_vec3(&attrib.normals[3 * std::size_t(i.normal_index)]));
            if (i.texcoord_index >= 0)
                v.uv = glm::make_vec2(&attrib.texcoords[2 * std::size_t(i.texcoord_index)]);
        }
    }
    return finish(std::move(mesh), path);
}

// ---- glTF ----

template <class T>
double number(const unsigned char* p, bool normalized)
{
    T value;
    std::memcpy(&value, p, sizeof value);
    if constexpr (std::is_integral_v<T>) {
        if (normalized) return std::max(double(value) / std::numeric_limits<T>::max(), -1.0);
    }
    return double(value);
}

// An accessor checked to lie inside its buffer view and buffer.
struct Elements {
    const unsigned char* data = nullptr;
    std::size_t stride = 0, count = 0, componentSize = 0;
    int componentType = 0;
    bool normalized = false;

    // Component c of element i; normalized integers map to 0..1 or -1..1 as glTF says.
    double get(std::size_t i, std::size_t c) const
    {
        const unsigned char* p = data + i * stride + c * componentSize;
        switch (componentType) {
            case TINYGLTF_COMPONENT_TYPE_BYTE: return number<std::int8_t>(p, normalized);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return number<std::uint8_t>(p, normalized);
            case TINYGLTF_COMPONENT_TYPE_SHORT: return number<std::int16_t>(p, normalized);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return number<std::uint16_t>(p, normalized);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return number<std::uint32_t>(p, normalized);
            default: return number<float>(p, normalized);
        }
    }
    glm::dvec3 vec3(std::size_t i) const { return {get(i, 0), get(i, 1), get(i, 2)}; }
};

Elements elements(const tinygltf::Model& model, int id, int type, bool isIndex, const fs::path& path,
                  const std::string& what)
{
    auto check = [&](bool ok, const std::string& problem) {
        if (!ok) fail(path, what + " " + problem, kFix);
    };
    check(id >= 0 && std::size_t(id) < model.accessors.size(), "names a missing accessor");
    const tinygltf::Accessor& a = model.accessors[std::size_t(id)];
    if (a.sparse.isSparse) fail(path, what + " is sparse", "re-export without sparse accessors");
    check(a.type == type, "has the wrong accessor type");
    const int c = a.componentType;
    check(isIndex
              ? c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                    c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT
              : c == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                    (c >= TINYGLTF_COMPONENT_TYPE_BYTE && c <= TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT),
          "has unsupported component type " + std::to_string(c));
    check(a.bufferView >= 0 && std::size_t(a.bufferView) < model.bufferViews.size(), "has no buffer view");
    const tinygltf::BufferView& view = model.bufferViews[std::size_t(a.bufferView)];
    check(view.buffer >= 0 && std::size_t(view.buffer) < model.buffers.size(), "has no buffer");
    const std::vector<unsigned char>& buffer = model.buffers[std::size_t(view.buffer)].data;
    const int stride = a.ByteStride(view);
    check(stride > 0, "has an invalid byte stride");
    const auto componentSize = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(c)));
    const auto size = componentSize * std::size_t(tinygltf::GetNumComponentsInType(std::uint32_t(type)));
    // Written so nothing overflows: the view fits the buffer, the elements fit the view.
    check(view.byteOffset <= buffer.size() && view.byteLength <= buffer.size() - view.byteOffset,
          "has a buffer view past the end of its buffer");
    const std::size_t room = view.byteLength - std::min(a.byteOffset, view.byteLength);
    check(a.count == 0 || (size <= room && a.count - 1 <= (room - size) / std::size_t(stride)),
          "reads past the end of its buffer view");
    const unsigned char* data = buffer.data() + view.byteOffset + a.byteOffset;
    return Elements{data, std::size_t(stride), a.count, componentSize, c, a.normalized};
}

glm::dmat4 nodeMatrix(const tinygltf::Node& node)
{
    if (node.matrix.size() == 16) return glm::make_mat4(node.matrix.data());
    glm::dmat4 m(1.0);
    if (node.translation.size() == 3) m = glm::translate(m, glm::make_vec3(node.translation.data()));
    if (const auto& r = node.rotation; r.size() == 4) m *= glm::mat4_cast(glm::dquat(r[3], r[0], r[1], r[2]));
    if (node.scale.size() == 3) m = glm::scale(m, glm::make_vec3(node.scale.data()));
    return m;
}

// Gathers the triangles of a node tree, in world space.
struct GltfReader {
    const tinygltf::Model& model;
    const fs::path& path;
    Mesh mesh;

    int attribute(const tinygltf::Primitive& prim, const char* key) const
    {
        const auto it = prim.attributes.find(key);
        return it == prim.attributes.end() ? -1 : it->second;
    }

    void addPrimitive(const tinygltf::Primitive& prim, const std::string& name, const glm::dmat4& world)
    {
        if (prim.mode != TINYGLTF_MODE_TRIANGLES) return;  // points, lines and strips are skipped
        if (attribute(prim, "POSITION") < 0) fail(path, name + " has no POSITION", kFix);
        const Elements pos =
            elements(model, attribute(prim, "POSITION"), TINYGLTF_TYPE_VEC3, false, path, name + " POSITION");
        Elements normal, uv, index;
        if (int id = attribute(prim, "NORMAL"); id >= 0)
            normal = elements(model, id, TINYGLTF_TYPE_VEC3, false, path, name + " NORMAL");
        if (int id = attribute(prim, "TEXCOORD_0"); id >= 0)
            uv = elements(model, id, TINYGLTF_TYPE_VEC2, false, path, name + " TEXCOORD_0");
        if (prim.indices >= 0)
            index = elements(model, prim.indices, TINYGLTF_TYPE_SCALAR, true, path, name + " indices");
        if ((normal.data && normal.count != pos.count) || (uv.data && uv.count != pos.count))
            fail(path, name + " has attributes of different lengths", kFix);

        const std::size_t base = mesh.vertices.size();
        if (pos.count > std::numeric_limits<std::uint32_t>::max() - base)
            fail(path, "the mesh has more than 2^32 vertices", "decimate it");
        const glm::dmat3 normalMatrix = glm::inverseTranspose(glm::dmat3(world));
        for (std::size_t i = 0; i < pos.count; ++i) {
            Vertex& v =
                mesh.vertices.emplace_back(Vertex{glm::vec3(0.0f), glm::vec3(0.0f), glm::vec2(kNoUv)});
            v.position = glm::vec3(world * glm::dvec4(pos.vec3(i), 1.0));
            if (!std::isfinite(v.position.x + v.position.y + v.position.z))
                fail(path, name + " vertex " + std::to_string(i) + " is not finite", kFix);
            if (normal.data) v.normal = unitOrZero(glm::vec3(normalMatrix * normal.vec3(i)));
            if (uv.data) v.uv = glm::vec2(uv.get(i, 0), 1.0 - uv.get(i, 1));  // glTF's v runs down
        }

        const std::size_t count = index.data ? index.count : pos.count;
        if (count % 3 != 0)
            fail(path, name + " has " + std::to_string(count) + " corners, not whole triangles", kFix);
        // A mirroring transform turns the winding around; swapping two corners turns it back.
        const bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
        for (std::size_t i = 0; i < count; i += 3) {
            std::uint32_t t[3];
            for (std::size_t k = 0; k < 3; ++k) {
                t[k] = index.data ? std::uint32_t(index.get(i + k, 0)) : std::uint32_t(i + k);
                if (t[k] >= pos.count)
                    fail(path,
                         name + " uses vertex index " + std::to_string(t[k]) + " but has " +
                             std::to_string(pos.count) + " vertices",
                         kFix);
            }
            if (mirrored) std::swap(t[1], t[2]);
            for (std::uint32_t corner : t) mesh.indices.push_back(std::uint32_t(base) + corner);
        }
    }

    void addMesh(int id, const glm::dmat4& world)
    {
        if (id < 0 || std::size_t(id) >= model.meshes.size())
            fail(path, "a node names mesh " + std::to_string(id) + ", which does not exist", kFix);
        const auto& prims = model.meshes[std::size_t(id)].primitives;
        for (std::size_t k = 0; k < prims.size(); ++k)
            addPrimitive(prims[k], "mesh " + std::to_string(id) + " primitive " + std::to_string(k), world);
    }

    void addNode(int id, const glm::dmat4& parent, std::size_t depth)
    {
        if (id < 0 || std::size_t(id) >= model.nodes.size())
            fail(path, "node " + std::to_string(id) + " does not exist", kFix);
        if (depth > model.nodes.size()) fail(path, "the node hierarchy has a cycle", kFix);
        const tinygltf::Node& node = model.nodes[std::size_t(id)];
        const glm::dmat4 world = parent * nodeMatrix(node);
        if (node.mesh >= 0) addMesh(node.mesh, world);
        for (int child : node.children) addNode(child, world, depth + 1);
    }
};

bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                 void*)
{
    return true;  // textures never matter for the shape
}

Mesh loadGltf(const fs::path& path, bool binary)
{
    tinygltf::TinyGLTF gltf;
    gltf.SetImageLoader(ignoreImage, nullptr);
    tinygltf::Model model;
    std::string error, warning;
    bool ok = false;
    try {
        ok = binary ? gltf.LoadBinaryFromFile(&model, &error, &warning, path.string())
                    : gltf.LoadASCIIFromFile(&model, &error, &warning, path.string());
    } catch (const std::exception& e) {
        error = e.what();
    }
    if (!ok) fail(path, oneLine(error), kFix);
    for (const std::string& ext : model.extensionsRequired)
        if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression")
            fail(path, "needs " + ext + ", which is not supported", "re-export without mesh compression");

    GltfReader reader{model, path, {}};
    if (model.scenes.empty()) {
        for (std::size_t m = 0; m < model.meshes.size(); ++m) reader.addMesh(int(m), glm::dmat4(1.0));
    } else {
        const std::size_t scene = model.defaultScene >= 0 ? std::size_t(model.defaultScene) : 0;
        if (scene >= model.scenes.size()) fail(path, "the default scene does not exist", kFix);
        for (int node : model.scenes[scene].nodes) reader.addNode(node, glm::dmat4(1.0), 0);
    }
    return finish(std::move(reader.mesh), path);
}

}  // namespace

Mesh loadMesh(const std::filesystem::path& path)
{
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail(path, "no such mesh file", "check the path");
    std::string ext = path.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".obj") return loadObj(path);
    if (ext == ".gltf" || ext == ".glb") return loadGltf(path, ext == ".glb");
    fail(path, "unknown mesh format '" + ext + "'", "use an .obj, .gltf or .glb file");
}

}  // namespace spheremap
