// FBX, COLLADA, STL, PLY and 3DS through assimp, and Draco-compressed glTF (Debian's assimp
// decodes KHR_draco_mesh_compression with libdraco; tinygltf refuses such files). Files are
// opened only through our own IOSystem: read-only, inside the model's folder, size-capped.
// The node tree is flattened by assimp (pre-transformed vertices) once what it would make
// is counted and within the budget; only triangles are kept.
// STL facets without a normal get a flat one (a smooth guess would round a CAD part's edges).
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "errors.hpp"
#include "mesh_formats.hpp"

namespace spheremap::mesh_formats {

namespace {

namespace fs = std::filesystem;

class MemoryStream : public Assimp::IOStream {
public:
    explicit MemoryStream(std::string bytes) : bytes_(std::move(bytes)) {}
    size_t Read(void* out, size_t size, size_t count) override
    {
        if (size == 0) return 0;
        const std::size_t items = std::min(count, (bytes_.size() - at_) / size);
        std::memcpy(out, bytes_.data() + at_, items * size);
        at_ += items * size;
        return items;
    }
    size_t Write(const void*, size_t, size_t) override { return 0; }
    aiReturn Seek(size_t offset, aiOrigin origin) override
    {
        const std::size_t base = origin == aiOrigin_SET ? 0 : origin == aiOrigin_CUR ? at_ : bytes_.size();
        if (offset > bytes_.size() - std::min(base, bytes_.size())) return aiReturn_FAILURE;
        at_ = base + offset;
        return aiReturn_SUCCESS;
    }
    size_t Tell() const override { return at_; }
    size_t FileSize() const override { return bytes_.size(); }
    void Flush() override {}

private:
    std::string bytes_;
    std::size_t at_ = 0;
};

// Only files inside the model's folder, only for reading; the first refused name is kept
// for the error.
class ConfinedFiles : public Assimp::IOSystem {
public:
    ConfinedFiles(const fs::path& model, std::string bytes)
        : model_(fs::absolute(model).lexically_normal()), folder_(model_.parent_path()), bytes_(std::move(bytes))
    {
    }
    bool Exists(const char* name) const override
    {
        std::error_code ec;
        const auto p = inside(name);
        return p && fs::is_regular_file(*p, ec);
    }
    char getOsSeparator() const override { return '/'; }
    Assimp::IOStream* Open(const char* name, const char* mode) override
    {
        if (std::strchr(mode, 'w') || std::strchr(mode, 'a') || std::strchr(mode, '+')) return nullptr;
        const auto p = inside(name);
        if (!p) return nullptr;
        if (*p == model_) return new MemoryStream(bytes_);  // already read, and capped
        try {
            return new MemoryStream(readFileCapped(*p, kMaxFileBytes, "file"));
        } catch (const InputError&) {
            return nullptr;
        }
    }
    void Close(Assimp::IOStream* stream) override { delete stream; }

    mutable std::string refused;  // Exists() is const

private:
    std::optional<fs::path> inside(const char* name) const
    {
        const fs::path p = (folder_ / name).lexically_normal();  // a relative name is the folder's
        const auto [end, _] = std::mismatch(folder_.begin(), folder_.end(), p.begin(), p.end());
        if (p == model_) return p;  // the model itself, read already
        const auto resolved = end == folder_.end() ? resolveInside(folder_, p.lexically_relative(folder_)) : std::nullopt;
        if (!resolved) {
            if (refused.empty()) refused = name;
            return std::nullopt;
        }
        return resolved;
    }

    fs::path model_, folder_;
    std::string bytes_;
};

std::string lower(std::string text)
{
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

// Sizes the file states before any decoding: binary STL's triangle count, PLY's header.
void checkDeclaredSize(const std::string& bytes, const fs::path& path, const std::string& ext)
{
    if (ext == ".stl" && bytes.size() >= 84 && bytes.compare(0, 5, "solid") != 0) {
        std::uint32_t triangles = 0;
        std::memcpy(&triangles, bytes.data() + 80, sizeof triangles);
        checkBudget(path, std::size_t(triangles) * 3, triangles);
    }
    if (ext == ".ply" && bytes.compare(0, 3, "ply") == 0) {
        const std::size_t end = bytes.find("end_header");
        const std::string header = bytes.substr(0, std::min(end, std::size_t(1) << 16));
        auto declared = [&](const char* element) -> std::size_t {
            const std::size_t at = header.find(std::string("element ") + element + " ");
            if (at == std::string::npos) return 0;
            return std::strtoull(header.c_str() + at + std::strlen("element ") + std::strlen(element), nullptr, 10);
        };
        checkBudget(path, declared("vertex"), declared("face"));
    }
}

// FBX says which of its axes is up and which way it faces; turn that into y up, z forward.
aiMatrix4x4 fbxAxes(const aiScene& scene)
{
    int up = 1, upSign = 1, front = 2, frontSign = 1, coord = 0, coordSign = 1;
    if (const aiMetadata* m = scene.mMetaData) {
        m->Get("UpAxis", up);
        m->Get("UpAxisSign", upSign);
        m->Get("FrontAxis", front);
        m->Get("FrontAxisSign", frontSign);
        m->Get("CoordAxis", coord);
        m->Get("CoordAxisSign", coordSign);
    }
    if (up < 0 || up > 2 || front < 0 || front > 2 || coord < 0 || coord > 2) return aiMatrix4x4();
    aiVector3D x, y, z;
    x[unsigned(coord)] = float(coordSign);
    y[unsigned(up)] = float(upSign);
    z[unsigned(front)] = float(frontSign);
    // Rows: the file's axes expressed in ours.
    return aiMatrix4x4(x.x, x.y, x.z, 0, y.x, y.y, y.z, 0, z.x, z.y, z.z, 0, 0, 0, 0, 1);
}

// STL corners belong to one facet each; one without a normal gets the facet's.
void flatNormal(Mesh& mesh, std::uint32_t base, const std::uint32_t (&t)[3])
{
    Vertex* v[3] = {&mesh.vertices[base + t[0]], &mesh.vertices[base + t[1]], &mesh.vertices[base + t[2]]};
    const glm::vec3 n = glm::cross(v[1]->position - v[0]->position, v[2]->position - v[0]->position);
    const float length = glm::length(n);
    if (!(length > 0.0f) || !std::isfinite(length)) return;
    for (Vertex* corner : v)
        if (corner->normal == glm::vec3(0.0f)) corner->normal = n / length;
}

// Refuses a scene whose flattening would be over the budget: each mesh counted as many
// times as nodes name it (sums that saturate), the tree walked without recursion (a deep
// one must not exhaust the stack), and at most kMaxNodes nodes (a cycle would be endless).
void checkInstancedBudget(const aiScene& scene, const fs::path& path)
{
    constexpr std::size_t kMaxNodes = std::size_t(1) << 22;
    const auto add = [](std::size_t& total, std::size_t more) {
        total = more > std::numeric_limits<std::size_t>::max() - total ? std::numeric_limits<std::size_t>::max() : total + more;
    };
    std::size_t vertices = 0, triangles = 0, visited = 0;
    std::vector<const aiNode*> pending;
    if (scene.mRootNode) pending.push_back(scene.mRootNode);
    while (!pending.empty()) {
        if (++visited + pending.size() > kMaxNodes)
            fail(path, "has over " + std::to_string(kMaxNodes) + " nodes, or nodes that contain themselves", kFix);
        const aiNode* node = pending.back();
        pending.pop_back();
        for (unsigned i = 0; i < node->mNumMeshes; ++i) {
            if (node->mMeshes[i] >= scene.mNumMeshes) continue;  // ValidateDataStructure refuses these
            add(vertices, scene.mMeshes[node->mMeshes[i]]->mNumVertices);
            add(triangles, scene.mMeshes[node->mMeshes[i]]->mNumFaces);
        }
        for (unsigned i = 0; i < node->mNumChildren; ++i) pending.push_back(node->mChildren[i]);
    }
    checkBudget(path, vertices, triangles);
}

}  // namespace

bool readByAssimp(const std::string& extension)
{
    return extension == ".fbx" || extension == ".dae" || extension == ".stl" || extension == ".ply" ||
           extension == ".3ds";
}

Mesh readAssimp(std::string bytes, const fs::path& path)
{
    const std::string ext = lower(path.extension().string());
    checkDeclaredSize(bytes, path, ext);

    Assimp::Importer importer;
    auto* files = new ConfinedFiles(path, std::move(bytes));
    importer.SetIOHandler(files);  // the importer owns it
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    // Flattening (PreTransformVertices) copies a mesh once for each node that instances it:
    // a small file can name one mesh thousands of times. So it comes after the count.
    const unsigned steps = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
    const aiScene* scene = nullptr;
    const auto importerFailed = [&](std::string reason) {
        if (reason.find("bad_alloc") != std::string::npos) throw std::bad_alloc();  // the decoder's memory message
        fail(path, oneLine(std::move(reason)), kFix);
    };
    try {
        scene = importer.ReadFile(fs::absolute(path).lexically_normal().string(), steps);
        if (!files->refused.empty())
            fail(path, "refers to '" + files->refused + "', outside the model's folder",
                 "keep its textures and parts beside it and name them without .. or a leading /");
        if (!scene) importerFailed(importer.GetErrorString());
        checkInstancedBudget(*scene, path);
        scene = importer.ApplyPostProcessing(aiProcess_PreTransformVertices);
    } catch (const InputError&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        importerFailed(e.what());
    }
    if (!scene) importerFailed(importer.GetErrorString());

    aiMatrix4x4 axes;  // identity: assimp's COLLADA, 3DS and glTF readers turn the scene y-up
    if (ext == ".fbx") axes = fbxAxes(*scene);
    if (ext == ".stl") axes = aiMatrix4x4(1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1);  // CAD's z up
    const aiMatrix3x3 normalAxes(axes);
    const bool mirrored = axes.Determinant() < 0.0f;

    Mesh mesh;
    std::size_t vertices = 0, triangles = 0;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        vertices += scene->mMeshes[m]->mNumVertices;
        triangles += scene->mMeshes[m]->mNumFaces;
    }
    checkBudget(path, vertices, triangles);
    mesh.vertices.reserve(vertices);
    mesh.indices.reserve(triangles * 3);
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        const aiMesh& part = *scene->mMeshes[m];
        if (!(part.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        const auto base = std::uint32_t(mesh.vertices.size());
        for (unsigned i = 0; i < part.mNumVertices; ++i) {
            const aiVector3D p = axes * part.mVertices[i];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                fail(path, "mesh " + std::to_string(m) + " vertex " + std::to_string(i) + " is not finite", kFix);
            Vertex v{glm::vec3(p.x, p.y, p.z), glm::vec3(0.0f), glm::vec2(std::numeric_limits<float>::quiet_NaN())};
            if (part.HasNormals()) {
                const aiVector3D n = normalAxes * part.mNormals[i];
                const float length = n.Length();
                if (length > 0.0f && std::isfinite(length)) v.normal = glm::vec3(n.x, n.y, n.z) / length;
            }
            if (part.HasTextureCoords(0) && std::isfinite(part.mTextureCoords[0][i].x) &&
                std::isfinite(part.mTextureCoords[0][i].y))
                v.uv = glm::vec2(part.mTextureCoords[0][i].x, part.mTextureCoords[0][i].y);
            mesh.vertices.push_back(v);
        }
        for (unsigned f = 0; f < part.mNumFaces; ++f) {
            const aiFace& face = part.mFaces[f];
            if (face.mNumIndices != 3) continue;
            std::uint32_t t[3] = {face.mIndices[0], face.mIndices[1], face.mIndices[2]};
            if (mirrored) std::swap(t[1], t[2]);
            for (std::uint32_t corner : t) {
                if (corner >= part.mNumVertices)
                    fail(path, "mesh " + std::to_string(m) + " uses vertex index " + std::to_string(corner), kFix);
                mesh.indices.push_back(base + corner);
            }
            if (ext == ".stl") flatNormal(mesh, base, t);
        }
    }
    return mesh;
}

}  // namespace spheremap::mesh_formats
