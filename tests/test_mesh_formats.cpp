// glTF 2.0 as exporters write it (strips, fans, sparse and quantised accessors, meshopt,
// files without a scene, glTF 1.0 named as such) and the formats read through assimp.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cstdlib>
#include <fstream>
#include <random>

#include "base64.hpp"
#include "errors.hpp"
#include "mesh.hpp"
#include "skip.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;
using testing::base64;

class MeshFormats : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap_test_formats_" + std::to_string(std::random_device{}()));
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    fs::path write(const std::string& name, const std::string& bytes)
    {
        std::ofstream(dir / name, std::ios::binary) << bytes;
        return dir / name;
    }

    static std::string errorOf(const fs::path& path)
    {
        try {
            loadMesh(path);
        } catch (const InputError& e) {
            return e.what();
        }
        return "(loaded)";
    }

    fs::path dir;
};

template <class T>
void append(std::string& bytes, std::initializer_list<T> values)
{
    for (T v : values) bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string dataUri(const std::string& bytes) { return "data:application/octet-stream;base64," + base64(bytes); }

// One primitive over one buffer; `accessors` and `views` are JSON arrays' contents.
std::string gltf(const std::string& buffer, const std::string& views, const std::string& accessors,
                 const std::string& primitive, const std::string& sceneAndNodes)
{
    return R"({"asset": {"version": "2.0"}, )" + sceneAndNodes + R"("meshes": [{"primitives": [)" + primitive +
           R"(]}], "buffers": [{"byteLength": )" + std::to_string(buffer.size()) + R"(, "uri": ")" + dataUri(buffer) +
           R"("}], "bufferViews": [)" + views + R"(], "accessors": [)" + accessors + "]}";
}

const char* kOneNode = R"("scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], )";

// The geometric normal of triangle t.
glm::vec3 faceNormal(const Mesh& mesh, std::size_t t)
{
    const glm::vec3 a = mesh.vertices[mesh.indices[3 * t]].position;
    const glm::vec3 b = mesh.vertices[mesh.indices[3 * t + 1]].position;
    const glm::vec3 c = mesh.vertices[mesh.indices[3 * t + 2]].position;
    return glm::normalize(glm::cross(b - a, c - a));
}

TEST_F(MeshFormats, GltfStripAndFanBecomeTrianglesFacingTheSameWay)
{
    // A unit square as a strip of 4 corners; a diamond as a fan of 5 (centre first). Both
    // lie in z = 0 and face +z.
    std::string strip;
    append<float>(strip, {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
    const std::string views = R"({"buffer": 0, "byteLength": )" + std::to_string(strip.size()) + "}";
    const std::string accessor = R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"})";
    const Mesh square = loadMesh(write("strip.gltf", gltf(strip, views, accessor,
                                                          R"({"attributes": {"POSITION": 0}, "mode": 5})", kOneNode)));
    ASSERT_EQ(square.indices.size(), 6u);
    for (std::size_t t = 0; t < 2; ++t) EXPECT_NEAR(faceNormal(square, t).z, 1.0f, 1e-6f) << t;

    std::string fan;
    append<float>(fan, {0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0});
    const std::string fanViews = R"({"buffer": 0, "byteLength": )" + std::to_string(fan.size()) + "}";
    const Mesh diamond = loadMesh(
        write("fan.gltf", gltf(fan, fanViews, R"({"bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3"})",
                               R"({"attributes": {"POSITION": 0}, "mode": 6})", kOneNode)));
    ASSERT_EQ(diamond.indices.size(), 9u);
    for (std::size_t t = 0; t < 3; ++t) {
        EXPECT_NEAR(faceNormal(diamond, t).z, 1.0f, 1e-6f) << t;
        EXPECT_EQ(diamond.indices[3 * t + 2], 0u) << t;  // every triangle meets at the centre
    }
}

TEST_F(MeshFormats, GltfSparseAccessorsReplaceTheirElements)
{
    // Base: three copies of (5, 5, 5); the sparse part moves vertices 1 and 2.
    std::string bytes;
    append<float>(bytes, {5, 5, 5, 5, 5, 5, 5, 5, 5});      // 36 bytes: base
    append<std::uint16_t>(bytes, {1, 2});                   // 4 bytes: sparse indices
    append<float>(bytes, {6, 5, 5, 5, 6, 5});               // 24 bytes: sparse values
    const std::string views = R"({"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 4},
                                 {"buffer": 0, "byteOffset": 40, "byteLength": 24})";
    auto accessor = [](const std::string& base) {
        return R"({)" + base + R"("componentType": 5126, "count": 3, "type": "VEC3", "sparse": {"count": 2,
                   "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 2}}})";
    };
    const std::string primitive = R"({"attributes": {"POSITION": 0}})";
    const Mesh withBase = loadMesh(write("sparse.gltf", gltf(bytes, views, accessor(R"("bufferView": 0, )"), primitive, kOneNode)));
    ASSERT_EQ(withBase.vertices.size(), 3u);
    EXPECT_EQ(withBase.vertices[0].position, glm::vec3(5, 5, 5));
    EXPECT_EQ(withBase.vertices[1].position, glm::vec3(6, 5, 5));
    EXPECT_EQ(withBase.vertices[2].position, glm::vec3(5, 6, 5));
    // Without a buffer view the base is zeros.
    const Mesh zeros = loadMesh(write("zeros.gltf", gltf(bytes, views, accessor(""), primitive, kOneNode)));
    ASSERT_EQ(zeros.vertices.size(), 3u);
    EXPECT_EQ(zeros.vertices[0].position, glm::vec3(0, 0, 0));
    EXPECT_EQ(zeros.vertices[2].position, glm::vec3(5, 6, 5));

    // A sparse index past the end is refused, naming it.
    std::string bad = bytes;
    bad[36] = 9;
    const std::string message = errorOf(write("badsparse.gltf", gltf(bad, views, accessor(""), primitive, kOneNode)));
    EXPECT_NE(message.find("sparse index 9"), std::string::npos) << message;
}

TEST_F(MeshFormats, GltfQuantisedAttributesAreScaledAsKhrMeshQuantizationSays)
{
    // Positions as int16 (stride 8) undone by the node's scale, normals as normalised int8
    // (stride 4), UVs as normalised uint16.
    std::string bytes;
    append<std::int16_t>(bytes, {0, 0, 0, 0, 100, 0, 0, 0, 0, 100, 0, 0});         // 24
    append<std::int8_t>(bytes, {0, 0, 127, 0, 0, 0, 127, 0, 0, 0, -127, 0});        // 12
    append<std::uint16_t>(bytes, {0, 0, 65535, 65535, 0, 65535});                   // 12
    const std::string views = R"({"buffer": 0, "byteLength": 24, "byteStride": 8},
                                 {"buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4},
                                 {"buffer": 0, "byteOffset": 36, "byteLength": 12})";
    const std::string accessors = R"({"bufferView": 0, "componentType": 5122, "count": 3, "type": "VEC3"},
        {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC2"})";
    const Mesh mesh = loadMesh(write(
        "quantised.gltf",
        gltf(bytes, views, accessors, R"({"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}})",
             R"("extensionsRequired": ["KHR_mesh_quantization"], "extensionsUsed": ["KHR_mesh_quantization"],
                "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "scale": [0.01, 0.01, 0.01]}], )")));
    ASSERT_EQ(mesh.vertices.size(), 3u);
    EXPECT_NEAR(glm::distance(mesh.vertices[1].position, glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(mesh.vertices[2].position, glm::vec3(0, 1, 0)), 0.0f, 1e-6f);
    EXPECT_EQ(mesh.vertices[0].normal, glm::vec3(0, 0, 1));
    EXPECT_EQ(mesh.vertices[2].normal, glm::vec3(0, 0, -1));
    EXPECT_EQ(mesh.vertices[1].uv, glm::vec2(1, 0));  // glTF's v runs down
    EXPECT_EQ(mesh.vertices[2].uv, glm::vec2(0, 0));
}

TEST_F(MeshFormats, GltfMeshesOutsideAnySceneAreShown)
{
    std::string bytes;
    append<float>(bytes, {0, 0, 0, 1, 0, 0, 0, 1, 0});
    const std::string views = R"({"buffer": 0, "byteLength": 36})";
    const std::string accessor = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})";
    const std::string primitive = R"({"attributes": {"POSITION": 0}})";
    // No scene: the node trees, with their transforms.
    const Mesh noScene = loadMesh(
        write("noscene.gltf", gltf(bytes, views, accessor, primitive, R"("nodes": [{"mesh": 0, "translation": [5, 0, 0]}], )")));
    ASSERT_EQ(noScene.vertices.size(), 3u);
    EXPECT_EQ(noScene.vertices[1].position, glm::vec3(6, 0, 0));
    // A scene without nodes, and no nodes at all: every mesh as it is.
    const Mesh empty = loadMesh(write("empty.gltf", gltf(bytes, views, accessor, primitive, R"("scene": 0, "scenes": [{}], )")));
    ASSERT_EQ(empty.vertices.size(), 3u);
    EXPECT_EQ(empty.vertices[1].position, glm::vec3(1, 0, 0));
}

TEST_F(MeshFormats, Gltf1IsNamedWithWhatToDo)
{
    const std::string message = errorOf(write("old.gltf", R"({"asset": {"version": "1.0"}, "meshes": {"box": {"primitives": []}},
        "buffers": {"b": {"uri": "missing.bin", "byteLength": 4}}})"));
    EXPECT_NE(message.find("old.gltf: is glTF 1.0 (re-export as glTF 2.0)"), std::string::npos) << message;
}

// ---- gltfpack: meshopt-compressed and quantised files from a plain one ----

// A regular tetrahedron with normals, as a plain glTF.
std::string tetrahedronGltf()
{
    std::string bytes;
    const float p[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    const int faces[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
    for (const auto& f : faces) {  // unshared corners, each with its face's normal
        const glm::vec3 a(p[f[0]][0], p[f[0]][1], p[f[0]][2]), b(p[f[1]][0], p[f[1]][1], p[f[1]][2]),
            c(p[f[2]][0], p[f[2]][1], p[f[2]][2]);
        const glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
        for (const glm::vec3& v : {a, b, c}) append<float>(bytes, {v.x, v.y, v.z, n.x, n.y, n.z});
    }
    const std::string views = R"({"buffer": 0, "byteLength": 288, "byteStride": 24, "target": 34962})";
    const std::string accessors = R"({"bufferView": 0, "componentType": 5126, "count": 12, "type": "VEC3",
                                      "min": [-1, -1, -1], "max": [1, 1, 1]},
                                     {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 12, "type": "VEC3"})";
    return gltf(bytes, views, accessors, R"({"attributes": {"POSITION": 0, "NORMAL": 1}})", kOneNode);
}

void expectSameTetrahedron(const Mesh& mesh, const std::string& what)
{
    ASSERT_EQ(mesh.indices.size(), 12u) << what;
    const BoundingSphere sphere = boundingSphere(mesh);
    EXPECT_NEAR(sphere.radius, std::sqrt(3.0), 1e-3) << what;
    for (std::size_t t = 0; t < 4; ++t) {
        const glm::vec3 centre = (mesh.vertices[mesh.indices[3 * t]].position + mesh.vertices[mesh.indices[3 * t + 1]].position +
                                  mesh.vertices[mesh.indices[3 * t + 2]].position) / 3.0f;
        EXPECT_GT(glm::dot(faceNormal(mesh, t), glm::normalize(centre)), 0.99f) << what << " face " << t;
        EXPECT_GT(glm::dot(mesh.vertices[mesh.indices[3 * t]].normal, faceNormal(mesh, t)), 0.99f) << what << " face " << t;
    }
}

TEST_F(MeshFormats, GltfpackMeshoptAndQuantisedFilesLoad)
{
    if (std::system("command -v gltfpack > /dev/null") != 0)
        SPHEREMAP_SKIP("gltfpack is not installed (apt-get install gltfpack)");
    const fs::path plain = write("plain.gltf", tetrahedronGltf());
    expectSameTetrahedron(loadMesh(plain), "plain");
    // -c: EXT_meshopt_compression; without it only KHR_mesh_quantization. -noq: floats.
    for (const auto& [name, flags] : std::vector<std::pair<std::string, std::string>>{
             {"meshopt.gltf", "-c"}, {"meshopt.glb", "-c"}, {"quantised.gltf", ""}, {"filters.glb", "-cc"}}) {
        const std::string command = "gltfpack -i '" + plain.string() + "' -o '" + (dir / name).string() + "' " + flags +
                                    " > /dev/null 2>&1";
        ASSERT_EQ(std::system(command.c_str()), 0) << command;
        std::ifstream file(dir / name, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(file)), {});
        EXPECT_NE(bytes.find(flags.empty() ? "KHR_mesh_quantization" : "EXT_meshopt_compression"), std::string::npos)
            << name;
        expectSameTetrahedron(loadMesh(dir / name), name);
    }
}

// ---- assimp: STL, PLY ----

std::string binaryStl(std::uint32_t declared, const std::vector<glm::vec3>& corners)
{
    std::string bytes(80, ' ');
    append<std::uint32_t>(bytes, {declared});
    for (std::size_t i = 0; i + 2 < corners.size(); i += 3) {
        append<float>(bytes, {0, 0, 0});  // no facet normal: computed, flat
        for (std::size_t k = 0; k < 3; ++k) append<float>(bytes, {corners[i + k].x, corners[i + k].y, corners[i + k].z});
        append<std::uint16_t>(bytes, {0});
    }
    return bytes;
}

TEST_F(MeshFormats, StlStandsUprightWithFlatNormals)
{
    // A tetrahedron four units tall along z, CAD's up, wound outward.
    const glm::vec3 o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), top(0, 0, 4);
    const std::vector<glm::vec3> corners = {o, y, x, o, x, top, o, top, y, x, y, top};
    const Mesh mesh = loadMesh(write("tall.stl", binaryStl(4, corners)));
    ASSERT_EQ(mesh.indices.size(), 12u);
    glm::vec3 low(1e9f), high(-1e9f);
    for (const Vertex& v : mesh.vertices) low = glm::min(low, v.position), high = glm::max(high, v.position);
    EXPECT_NEAR(high.y - low.y, 4.0f, 1e-5f);  // z up became y up
    EXPECT_NEAR(high.z - low.z, 1.0f, 1e-5f);
    for (std::size_t t = 0; t < 4; ++t)
        for (std::size_t k = 0; k < 3; ++k)
            EXPECT_GT(glm::dot(mesh.vertices[mesh.indices[3 * t + k]].normal, faceNormal(mesh, t)), 0.9999f) << t;
}

TEST_F(MeshFormats, DeclaredSizesOverTheBudgetAreRefusedBeforeDecoding)
{
    const std::string stl = errorOf(write("huge.stl", binaryStl(50'000'000, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}})));
    EXPECT_NE(stl.find("huge.stl: has 150000000 vertices, over the limit"), std::string::npos) << stl;
    const std::string ply = errorOf(write("huge.ply", "ply\nformat ascii 1.0\nelement vertex 90000000\nproperty float x\n"
                                                      "property float y\nproperty float z\nend_header\n0 0 0\n"));
    EXPECT_NE(ply.find("huge.ply: has 90000000 vertices, over the limit"), std::string::npos) << ply;
}

// COLLADA: one mesh of `triangles` triangles, placed by `instances` nodes.
std::string instancedCollada(int triangles, int instances)
{
    std::string indices;
    for (int t = 0; t < triangles; ++t) indices += "0 1 2 ";
    std::string nodes;
    for (int n = 0; n < instances; ++n)
        nodes += "<node id=\"n" + std::to_string(n) + "\"><instance_geometry url=\"#g\"/></node>";
    return R"(<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
<technique_common><accessor source="#pa" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/>
<param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count=")" + std::to_string(triangles) + R"("><input semantic="VERTEX" source="#v" offset="0"/><p>)" + indices +
           R"(</p></triangles></mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s">)" + nodes + R"(</visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene></COLLADA>)";
}

// A small file that places one mesh many times is counted as the flattened scene it would
// make, and refused before it is made (400 copies of a 100k-triangle mesh took 2.7 GB).
TEST_F(MeshFormats, InstancesAreCountedBeforeTheyArePlaced)
{
    const Mesh twice = loadMesh(write("twice.dae", instancedCollada(1000, 2)));
    EXPECT_EQ(twice.indices.size(), 2u * 1000 * 3);
    const fs::path manyFile = write("many.dae", instancedCollada(20'000, 400));
    rusage before{}, after{};
    getrusage(RUSAGE_SELF, &before);
    const std::string many = errorOf(manyFile);
    getrusage(RUSAGE_SELF, &after);
    EXPECT_NE(many.find("many.dae: has 24000000 vertices, over the limit"), std::string::npos) << many;
    // Flattened first, the 24 million vertices took gigabytes before the count refused them.
    EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 256 * 1024) << "peak RSS grew by " << (after.ru_maxrss - before.ru_maxrss) << " KB";
}

TEST_F(MeshFormats, PlyLoadsItsFaces)
{
    const Mesh mesh = loadMesh(write("tetra.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                                                  "property float y\nproperty float z\nelement face 4\n"
                                                  "property list uchar int vertex_indices\nend_header\n"
                                                  "1 1 1\n1 -1 -1\n-1 1 -1\n-1 -1 1\n3 1 3 2\n3 0 2 3\n3 0 3 1\n3 0 1 2\n"));
    ASSERT_EQ(mesh.indices.size(), 12u);
    for (std::size_t t = 0; t < 4; ++t) {
        const glm::vec3 centre = (mesh.vertices[mesh.indices[3 * t]].position + mesh.vertices[mesh.indices[3 * t + 1]].position +
                                  mesh.vertices[mesh.indices[3 * t + 2]].position) / 3.0f;
        EXPECT_GT(glm::dot(faceNormal(mesh, t), glm::normalize(centre)), 0.99f) << t;  // winding kept
    }
}

TEST_F(MeshFormats, BrokenAssimpFilesAreOneLineNamingTheFile)
{
    for (const char* name : {"broken.fbx", "broken.dae", "broken.3ds", "broken.ply"}) {
        const std::string message = errorOf(write(name, "this is not a model\n"));
        EXPECT_NE(message.find(name), std::string::npos) << message;
        EXPECT_NE(message.find("re-export"), std::string::npos) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
}

}  // namespace
}  // namespace spheremap
