// glTF / GLB through tinygltf. The library checks too little on its own, so here: a nesting
// limit before its JSON parse (which recurses per level), file access confined to the
// model's folder, every index and byte range checked before use, the node tree walked
// without recursion, and the vertex budget checked from the accessors before decoding.
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include <sys/stat.h>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "errors.hpp"
#include "mesh_gltf_extensions.hpp"

namespace spheremap::mesh_formats {

namespace {

namespace fs = std::filesystem;

// ---- file access: only files in the model's folder ----

struct Confinement {
    std::string folder;   // absolute, ending in '/'
    std::string refused;  // the first URI that pointed outside it
};

// tinygltf tries each URI joined to the model's folder, then to the working folder.
bool confinedExists(const std::string& candidate, void* user)
{
    auto& confinement = *static_cast<Confinement*>(user);
    if (candidate.rfind(confinement.folder, 0) != 0) return false;  // never the working folder
    const std::string uri = candidate.substr(confinement.folder.size());
    const fs::path relative = fs::path(uri).lexically_normal();
    const auto resolved = uri.empty() || uri.front() == '/' || (!relative.empty() && *relative.begin() == "..")
                              ? std::nullopt
                              : resolveInside(confinement.folder, relative);
    if (!resolved) {
        if (confinement.refused.empty()) confinement.refused = uri;
        return false;
    }
    struct stat info {};
    return stat(resolved->c_str(), &info) == 0;
}

std::string unexpanded(const std::string& path, void*) { return path; }  // no ~ or $VAR expansion

bool confinedRead(std::vector<unsigned char>* out, std::string* error, const std::string& path, void* user)
{
    const auto& confinement = *static_cast<Confinement*>(user);
    // Resolved again: a link may have been put in its place since confinedExists looked.
    const auto resolved = path.rfind(confinement.folder, 0) == 0
                              ? resolveInside(confinement.folder, path.substr(confinement.folder.size()))
                              : std::nullopt;
    if (!resolved) {
        *error = path + ": outside the model's folder";
        return false;
    }
    try {
        const std::string bytes = readFileCapped(*resolved, kMaxFileBytes, "file");
        out->assign(bytes.begin(), bytes.end());
        return true;
    } catch (const InputError& e) {
        *error = e.what();
        return false;
    }
}

bool noWrite(std::string* error, const std::string&, const std::vector<unsigned char>&, void*)
{
    *error = "writing is not allowed";
    return false;
}

[[maybe_unused]] bool fileSize(std::size_t* size, std::string* error, const std::string& path, void*)
{
    struct stat info {};
    if (stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
        *error = path + ": not a readable file";
        return false;
    }
    *size = std::size_t(info.st_size);
    return true;
}

// Our file callbacks, whichever tinygltf this is: newer ones (Debian 13) also ask for the
// size of a file, and refuse callbacks with that one missing.
template <typename Callbacks>
Callbacks confinedCallbacks(void* confinement)
{
    Callbacks callbacks{};
    callbacks.FileExists = confinedExists;
    callbacks.ExpandFilePath = unexpanded;
    callbacks.ReadWholeFile = confinedRead;
    callbacks.WriteWholeFile = noWrite;
    if constexpr (requires { callbacks.GetFileSizeInBytes; }) callbacks.GetFileSizeInBytes = fileSize;
    callbacks.user_data = confinement;
    return callbacks;
}

bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*)
{
    return true;  // textures never matter for the shape
}

// The JSON text of a .gltf, or the JSON chunk of a .glb (its header: magic, version,
// length, then the chunk's length and type).
std::string_view jsonText(const std::string& bytes, bool binary)
{
    if (!binary) return bytes;
    if (bytes.size() < 20) return {};  // the library reports the short header
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, sizeof length);
    return std::string_view(bytes).substr(20, length);
}

// ---- accessors ----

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

// `bytes` bytes at `offset` into buffer view `id`, checked to lie inside it and its buffer.
const unsigned char* viewBytes(const tinygltf::Model& model, int id, std::size_t offset, std::size_t bytes,
                               const fs::path& path, const std::string& what)
{
    auto check = [&](bool ok, const std::string& problem) {
        if (!ok) fail(path, what + " " + problem, kFix);
    };
    check(id >= 0 && std::size_t(id) < model.bufferViews.size(), "has no buffer view");
    const tinygltf::BufferView& view = model.bufferViews[std::size_t(id)];
    check(view.buffer >= 0 && std::size_t(view.buffer) < model.buffers.size(), "has no buffer");
    const std::vector<unsigned char>& buffer = model.buffers[std::size_t(view.buffer)].data;
    check(view.byteOffset <= buffer.size() && view.byteLength <= buffer.size() - view.byteOffset,
          "has a buffer view past the end of its buffer");
    check(offset <= view.byteLength && bytes <= view.byteLength - offset, "reads past the end of its buffer view");
    return buffer.data() + view.byteOffset + offset;
}

// Accessor `id` of glTF type `type`, checked to lie inside its buffer view and buffer. A
// sparse one is made dense in `storage` (its base, or zeros, with the listed elements replaced).
Elements elements(const tinygltf::Model& model, int id, int type, bool isIndex, const fs::path& path,
                  const std::string& what, std::vector<std::vector<unsigned char>>& storage)
{
    auto check = [&](bool ok, const std::string& problem) {
        if (!ok) fail(path, what + " " + problem, kFix);
    };
    check(id >= 0 && std::size_t(id) < model.accessors.size(), "names a missing accessor");
    const tinygltf::Accessor& a = model.accessors[std::size_t(id)];
    check(a.type == type, "has the wrong accessor type");
    const int c = a.componentType;
    check(isIndex ? c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                        c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT
                  : c == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                        (c >= TINYGLTF_COMPONENT_TYPE_BYTE && c <= TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT),
          "has unsupported component type " + std::to_string(c));
    const auto componentSize = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(c)));
    const auto size = componentSize * std::size_t(tinygltf::GetNumComponentsInType(std::uint32_t(type)));
    Elements dense{nullptr, size, a.count, componentSize, c, a.normalized};
    if (a.bufferView >= 0 || !a.sparse.isSparse) {
        check(a.bufferView >= 0 && std::size_t(a.bufferView) < model.bufferViews.size(), "has no buffer view");
        const tinygltf::BufferView& view = model.bufferViews[std::size_t(a.bufferView)];
        // Overlapping elements: the library would read them, and draw a collapsed shape.
        if (view.byteStride != 0 && view.byteStride < size)
            fail(path,
                 what + " has byteStride " + std::to_string(view.byteStride) + ", smaller than its " +
                     std::to_string(size) + "-byte elements",
                 kFix);
        const int stride = a.ByteStride(view);
        check(stride > 0, "has an invalid byte stride");
        // Written so nothing overflows: the elements fit the view.
        const std::size_t room = view.byteLength - std::min(a.byteOffset, view.byteLength);
        check(a.count == 0 || (size <= room && a.count - 1 <= (room - size) / std::size_t(stride)),
              "reads past the end of its buffer view");
        dense.stride = std::size_t(stride);
        dense.data = a.count == 0 ? nullptr : viewBytes(model, a.bufferView, a.byteOffset, room, path, what);
    }
    if (!a.sparse.isSparse) return dense;

    // Sparse: count indices (u8/u16/u32) and as many replacement elements.
    check(a.count <= kMaxVertices && a.sparse.count >= 0 && std::size_t(a.sparse.count) <= a.count,
          "has an invalid sparse count");
    const auto replaced = std::size_t(a.sparse.count);
    const int ic = a.sparse.indices.componentType;
    check(ic == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ic == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
              ic == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
          "has sparse indices of unsupported type " + std::to_string(ic));
    const auto indexSize = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(ic)));
    // int in Debian 12's tinygltf, size_t in Debian 13's (which cannot be negative).
    const auto negative = [](auto offset) {
        if constexpr (std::is_signed_v<decltype(offset)>) return offset < 0;
        return false;
    };
    check(!negative(a.sparse.indices.byteOffset) && !negative(a.sparse.values.byteOffset), "has a negative sparse offset");
    const Elements indices{viewBytes(model, a.sparse.indices.bufferView, std::size_t(a.sparse.indices.byteOffset),
                                     replaced * indexSize, path, what + " sparse indices"),
                           indexSize, replaced, indexSize, ic, false};
    const unsigned char* values = viewBytes(model, a.sparse.values.bufferView, std::size_t(a.sparse.values.byteOffset),
                                            replaced * size, path, what + " sparse values");
    std::vector<unsigned char>& bytes = storage.emplace_back(a.count * size, 0);
    if (dense.data)
        for (std::size_t i = 0; i < a.count; ++i) std::memcpy(bytes.data() + i * size, dense.data + i * dense.stride, size);
    for (std::size_t k = 0; k < replaced; ++k) {
        const auto i = std::size_t(indices.get(k, 0));
        check(i < a.count, "has sparse index " + std::to_string(i) + " past its " + std::to_string(a.count) + " elements");
        std::memcpy(bytes.data() + i * size, values + k * size, size);
    }
    dense.data = bytes.data();
    dense.stride = size;
    return dense;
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

// ---- the node tree ----

// Gathers the triangles of a scene, in world space.
struct GltfReader {
    const tinygltf::Model& model;
    const fs::path& path;
    Mesh mesh;
    std::vector<std::vector<unsigned char>> storage;  // sparse accessors made dense
    bool reachedPrimitive = false;                    // any mesh at all, triangles or not

    std::size_t accessorCount(int id) const  // 0 for a missing one: elements() reports it
    {
        return id >= 0 && std::size_t(id) < model.accessors.size() ? model.accessors[std::size_t(id)].count : 0;
    }

    int attribute(const tinygltf::Primitive& prim, const char* key) const
    {
        const auto it = prim.attributes.find(key);
        return it == prim.attributes.end() ? -1 : it->second;
    }

    void addPrimitive(const tinygltf::Primitive& prim, const std::string& name, const glm::dmat4& world)
    {
        reachedPrimitive = true;
        const int mode = prim.mode;  // strips and fans become triangles; points and lines are skipped
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
            return;
        if (attribute(prim, "POSITION") < 0) fail(path, name + " has no POSITION", kFix);
        // The accessors say the sizes: the budget is checked before anything else is read.
        const std::size_t vertices = accessorCount(attribute(prim, "POSITION"));
        const std::size_t corners = prim.indices >= 0 ? accessorCount(prim.indices) : vertices;
        checkBudget(path, mesh.vertices.size() + vertices, mesh.indices.size() / 3 + corners);
        const Elements pos = elements(model, attribute(prim, "POSITION"), TINYGLTF_TYPE_VEC3, false, path,
                                      name + " POSITION", storage);
        Elements normal, uv, index;
        if (int id = attribute(prim, "NORMAL"); id >= 0)
            normal = elements(model, id, TINYGLTF_TYPE_VEC3, false, path, name + " NORMAL", storage);
        if (int id = attribute(prim, "TEXCOORD_0"); id >= 0)
            uv = elements(model, id, TINYGLTF_TYPE_VEC2, false, path, name + " TEXCOORD_0", storage);
        if (prim.indices >= 0)
            index = elements(model, prim.indices, TINYGLTF_TYPE_SCALAR, true, path, name + " indices", storage);
        if ((normal.data && normal.count != pos.count) || (uv.data && uv.count != pos.count))
            fail(path, name + " has attributes of different lengths", kFix);
        const std::size_t count = prim.indices >= 0 ? index.count : pos.count;
        if (mode == TINYGLTF_MODE_TRIANGLES && count % 3 != 0)
            fail(path, name + " has " + std::to_string(count) + " corners, not whole triangles", kFix);

        const std::size_t base = mesh.vertices.size();
        mesh.vertices.reserve(base + pos.count);
        mesh.indices.reserve(mesh.indices.size() + count);
        const glm::dmat3 normalMatrix = glm::inverseTranspose(glm::dmat3(world));
        for (std::size_t i = 0; i < pos.count; ++i) {
            const glm::dvec3 p = glm::dvec3(world * glm::dvec4(pos.vec3(i), 1.0));
            for (int k = 0; k < 3; ++k)
                if (!(std::abs(p[k]) <= double(FLT_MAX)))
                    fail(path,
                         name + " vertex " + std::to_string(i) +
                             (std::isfinite(p[k]) ? " is too large for a float after its node's transform"
                                                  : " is not finite"),
                         kFix);
            Vertex& v = mesh.vertices.emplace_back(
                Vertex{glm::vec3(p), glm::vec3(0.0f), glm::vec2(std::numeric_limits<float>::quiet_NaN())});
            if (normal.data) {
                const glm::vec3 n(normalMatrix * normal.vec3(i));
                const float length = glm::length(n);
                if (length > 0.0f && std::isfinite(length)) v.normal = n / length;  // else computed
            }
            if (uv.data) v.uv = glm::vec2(uv.get(i, 0), 1.0 - uv.get(i, 1));  // glTF's v runs down
        }

        // A mirroring transform turns the winding around; swapping two corners turns it back.
        const bool mirrored = glm::determinant(glm::dmat3(world)) < 0.0;
        auto corner = [&](std::size_t i) {
            const auto v = prim.indices >= 0 ? std::uint32_t(index.get(i, 0)) : std::uint32_t(i);
            if (v >= pos.count)
                fail(path,
                     name + " uses vertex index " + std::to_string(v) + " but has " + std::to_string(pos.count) +
                         " vertices",
                     kFix);
            return v;
        };
        // Triangle i of a strip is corners i, i+1, i+2, every other one turned around to keep
        // the winding; of a fan, corners i+1, i+2 and 0 (glTF 2.0, section 3.7.2.1).
        const bool list = mode == TINYGLTF_MODE_TRIANGLES;
        const std::size_t triangles = list ? count / 3 : count >= 3 ? count - 2 : 0;
        for (std::size_t i = 0; i < triangles; ++i) {
            std::uint32_t t[3];
            if (list) t[0] = corner(3 * i), t[1] = corner(3 * i + 1), t[2] = corner(3 * i + 2);
            else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) t[0] = corner(i + 1), t[1] = corner(i + 2), t[2] = corner(0);
            else if (i % 2 == 0) t[0] = corner(i), t[1] = corner(i + 1), t[2] = corner(i + 2);
            else t[0] = corner(i + 1), t[1] = corner(i), t[2] = corner(i + 2);
            if (!list && (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])) continue;  // joins strips
            if (mirrored) std::swap(t[1], t[2]);
            for (std::uint32_t k : t) mesh.indices.push_back(std::uint32_t(base) + k);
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

    // Depth first with a stack of our own: a chain of nodes tens of thousands deep is valid.
    // glTF nodes form strict trees, so a node reached twice is a cycle or a second parent.
    void addScene(const std::vector<int>& roots)
    {
        struct Pending {
            int id;
            glm::dmat4 parent;
        };
        std::vector<char> reached(model.nodes.size(), 0);
        std::vector<Pending> stack;
        auto push = [&](int id, const glm::dmat4& parent) {
            if (id < 0 || std::size_t(id) >= model.nodes.size())
                fail(path, "node " + std::to_string(id) + " does not exist", kFix);
            if (reached[std::size_t(id)])
                fail(path, "node " + std::to_string(id) + " is reached twice (the node hierarchy has a cycle)", kFix);
            reached[std::size_t(id)] = 1;
            stack.push_back({id, parent});
        };
        for (auto it = roots.rbegin(); it != roots.rend(); ++it) push(*it, glm::dmat4(1.0));
        while (!stack.empty()) {
            const Pending next = stack.back();
            stack.pop_back();
            const tinygltf::Node& node = model.nodes[std::size_t(next.id)];
            const glm::dmat4 world = next.parent * nodeMatrix(node);
            if (node.mesh >= 0) addMesh(node.mesh, world);
            for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) push(*it, world);
        }
    }
};

}  // namespace

namespace {

// glTF 1.0 (2015) has no "asset.version" 2.x and keeps its meshes in a JSON object.
bool isGltf1(std::string_view json)
{
    const nlohmann::json document = nlohmann::json::parse(json, nullptr, false);
    if (!document.is_object()) return false;
    const auto asset = document.find("asset");
    if (asset != document.end() && asset->is_object() && asset->contains("version") && (*asset)["version"].is_string())
        return (*asset)["version"].get<std::string>().rfind("1.", 0) == 0;
    const auto meshes = document.find("meshes");
    return meshes != document.end() && meshes->is_object();
}

// Every primitive's declared sizes, before anything is decoded or decompressed.
void checkDeclaredBudget(const tinygltf::Model& model, const fs::path& path)
{
    auto count = [&](int id) {
        return id >= 0 && std::size_t(id) < model.accessors.size() ? model.accessors[std::size_t(id)].count : 0;
    };
    std::size_t vertices = 0, corners = 0;
    for (const tinygltf::Mesh& m : model.meshes)
        for (const tinygltf::Primitive& prim : m.primitives) {
            const auto position = prim.attributes.find("POSITION");
            const std::size_t v = position == prim.attributes.end() ? 0 : count(position->second);
            vertices += v;
            corners += prim.indices >= 0 ? count(prim.indices) : v;
        }
    checkBudget(path, vertices, corners / 3);
}

// The nodes no other node names as a child: the roots of every tree in the file.
std::vector<int> parentlessNodes(const tinygltf::Model& model)
{
    std::vector<char> isChild(model.nodes.size(), 0);
    for (const tinygltf::Node& node : model.nodes)
        for (int child : node.children)
            if (child >= 0 && std::size_t(child) < model.nodes.size()) isChild[std::size_t(child)] = 1;
    std::vector<int> roots;
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
        if (!isChild[i]) roots.push_back(int(i));
    return roots;
}

}  // namespace

Mesh readGltf(const std::string& fileBytes, const fs::path& path, bool binary)
{
    std::string_view json = jsonText(fileBytes, binary);
    if (jsonDepth(json, kMaxJsonDepth) > kMaxJsonDepth)
        fail(path, "its JSON nests more than " + std::to_string(kMaxJsonDepth) + " levels deep", kFix);
    if (binary && fileBytes.size() >= 8 && fileBytes.compare(0, 4, "glTF") == 0 && fileBytes[4] == 1)
        fail(path, "is glTF 1.0 (binary)", "re-export as glTF 2.0");
    // tinygltf cannot read Draco primitives (their accessors have no buffer views); assimp can.
    if (mentions(json, "KHR_draco_mesh_compression")) return readAssimp(fileBytes, path);
    const std::string patched =
        mentions(json, "EXT_meshopt_compression") ? withMeshoptPlaceholders(fileBytes, json, binary) : std::string();
    const std::string& bytes = patched.empty() ? fileBytes : patched;

    Confinement confinement{fs::absolute(path).parent_path().lexically_normal().string(), {}};
    if (confinement.folder.empty() || confinement.folder.back() != '/') confinement.folder += '/';
    tinygltf::TinyGLTF gltf;
    gltf.SetImageLoader(ignoreImage, nullptr);
    gltf.SetFsCallbacks(confinedCallbacks<tinygltf::FsCallbacks>(&confinement));
    tinygltf::Model model;
    std::string error, warning;
    bool ok = false;
    try {
        // The folder without its trailing '/': the library adds one when joining.
        const std::string folder = confinement.folder.substr(0, confinement.folder.size() - 1);
        ok = binary ? gltf.LoadBinaryFromMemory(&model, &error, &warning,
                                                reinterpret_cast<const unsigned char*>(bytes.data()),
                                                unsigned(bytes.size()), folder)
                    : gltf.LoadASCIIFromString(&model, &error, &warning, bytes.data(), unsigned(bytes.size()), folder);
    } catch (const std::exception& e) {
        error = e.what();
    }
    if (!confinement.refused.empty())
        fail(path, "refers to '" + confinement.refused + "', outside the model's folder",
             "keep its buffers and images beside it and name them without .. or a leading /");
    if ((!ok || model.meshes.empty()) && isGltf1(json)) fail(path, "is glTF 1.0", "re-export as glTF 2.0");
    if (!ok) fail(path, oneLine(error), kFix);
    checkDeclaredBudget(model, path);
    decodeMeshopt(model, path);

    GltfReader reader{model, path, {}, {}};
    const auto scene = std::size_t(std::max(model.defaultScene, 0));
    if (!model.scenes.empty() && scene >= model.scenes.size()) fail(path, "the default scene does not exist", kFix);
    if (!model.scenes.empty() && !model.scenes[scene].nodes.empty()) {
        reader.addScene(model.scenes[scene].nodes);
    } else {
        // No scene to show: what viewers show, every node tree, or else every mesh as it is.
        reader.addScene(parentlessNodes(model));
        if (!reader.reachedPrimitive)
            for (std::size_t m = 0; m < model.meshes.size(); ++m) reader.addMesh(int(m), glm::dmat4(1.0));
    }
    return std::move(reader.mesh);
}

}  // namespace spheremap::mesh_formats
