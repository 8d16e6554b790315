// Meshes: the procedural ones against their analytic surfaces, winding against normals, the
// unit-sphere fit, and OBJ / glTF / GLB files written here at test time (good and broken).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "image.hpp"
#include "mesh.hpp"
#include "base64.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;
using testing::base64;
constexpr float kTau = 2.0f * std::numbers::pi_v<float>;

// Indices in range, unit normals, UVs in [0, uvMax].
void expectWellFormed(const Mesh& mesh, glm::vec2 uvMax = {1.0f, 1.0f})
{
    ASSERT_FALSE(mesh.indices.empty());
    ASSERT_EQ(mesh.indices.size() % 3, 0u);
    for (std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.vertices.size());
    for (const Vertex& v : mesh.vertices) {
        ASSERT_NEAR(glm::length(v.normal), 1.0f, 1e-5f);
        ASSERT_GE(v.uv.x, 0.0f);
        ASSERT_LE(v.uv.x, uvMax.x);
        ASSERT_GE(v.uv.y, 0.0f);
        ASSERT_LE(v.uv.y, uvMax.y);
    }
}

// Every triangle is counter-clockwise seen from the side its vertex normals point to.
void expectWindingFollowsNormals(const Mesh& mesh)
{
    int bad = 0;
    for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
        const Vertex& a = mesh.vertices[mesh.indices[t]];
        const Vertex& b = mesh.vertices[mesh.indices[t + 1]];
        const Vertex& c = mesh.vertices[mesh.indices[t + 2]];
        const glm::vec3 face = glm::cross(b.position - a.position, c.position - a.position);
        for (const Vertex* v : {&a, &b, &c}) bad += glm::dot(face, v->normal) > 0.0f ? 0 : 1;
    }
    EXPECT_EQ(bad, 0) << "corners whose normal disagrees with the winding";
}

void expectSeamsReachOne(const Mesh& mesh)
{
    float maxU = 0.0f, maxV = 0.0f;
    for (const Vertex& v : mesh.vertices) {
        maxU = std::max(maxU, v.uv.x);
        maxV = std::max(maxV, v.uv.y);
    }
    EXPECT_EQ(maxU, 1.0f);
    EXPECT_EQ(maxV, 1.0f);
}

TEST(ProceduralMesh, SphereNormalIsThePosition)
{
    const Mesh mesh = makeSphere(24, 12);
    expectWellFormed(mesh);
    expectWindingFollowsNormals(mesh);
    expectSeamsReachOne(mesh);
    EXPECT_TRUE(mesh.closed);
    for (const Vertex& v : mesh.vertices) {
        EXPECT_NEAR(glm::length(v.position), 1.0f, 1e-5f);
        EXPECT_NEAR(glm::distance(v.normal, glm::normalize(v.position)), 0.0f, 1e-5f);
        // v is the latitude: 0 at the south pole, 1 at the north.
        EXPECT_NEAR(v.position.y, -std::cos(v.uv.y * kTau / 2.0f), 1e-5f);
    }
}

TEST(ProceduralMesh, TorusNormalIsTheAnalyticOne)
{
    const float R = 1.0f, r = 0.4f;
    const Mesh mesh = makeTorus(R, r, 40, 16);
    expectWellFormed(mesh);
    expectWindingFollowsNormals(mesh);
    expectSeamsReachOne(mesh);
    EXPECT_TRUE(mesh.closed);
    for (const Vertex& v : mesh.vertices) {
        // The tube's centre circle lies in y = 0 with radius R; the normal points away from it.
        const glm::vec3 centre = R * glm::normalize(glm::vec3(v.position.x, 0.0f, v.position.z));
        EXPECT_NEAR(glm::distance(v.position, centre), r, 1e-5f);
        EXPECT_NEAR(glm::distance(v.normal, (v.position - centre) / r), 0.0f, 1e-5f);
        // u runs around the y axis.
        const float theta = kTau * v.uv.x;
        EXPECT_NEAR(glm::distance(centre, R * glm::vec3(std::cos(theta), 0.0f, -std::sin(theta))), 0.0f,
                    1e-5f);
    }
}

// The (p, q) knot's curve on the torus with radii 1 and 0.5, and its derivative, written
// out again so the test does not trust the mesh code.
glm::dvec3 knotPoint(int p, int q, double t)
{
    const double rho = 1.0 + 0.5 * std::cos(q * t);
    return {rho * std::cos(p * t), 0.5 * std::sin(q * t), -rho * std::sin(p * t)};
}

glm::vec3 knotTangent(int p, int q, double t)
{
    const double h = 1e-5;  // a central difference: independent of the analytic one in the code
    return glm::vec3(glm::normalize(knotPoint(p, q, t + h) - knotPoint(p, q, t - h)));
}

TEST(ProceduralMesh, TorusKnotIsATubeAroundTheCurve)
{
    for (auto [p, q] : {std::pair{2, 3}, std::pair{3, 5}, std::pair{3, 2}}) {
        const float r = 0.2f;
        const Mesh mesh = makeTorusKnot(p, q, r, 256, 12);
        expectWellFormed(mesh);
        expectWindingFollowsNormals(mesh);
        expectSeamsReachOne(mesh);
        EXPECT_TRUE(mesh.closed);
        for (const Vertex& v : mesh.vertices) {
            const double t = 2.0 * std::numbers::pi * v.uv.x;
            const glm::vec3 offset = v.position - glm::vec3(knotPoint(p, q, t));
            EXPECT_NEAR(glm::length(offset), r, 1e-5f);
            EXPECT_NEAR(glm::dot(v.normal, knotTangent(p, q, t)), 0.0f, 1e-3f);
            EXPECT_NEAR(glm::distance(v.normal, offset / r), 0.0f, 1e-4f);
        }
    }
    // The shipped default too: its tube must not fold over where the curve bends most.
    const Mesh knot = makeTorusKnot();
    expectWellFormed(knot);
    expectWindingFollowsNormals(knot);
}

TEST(ProceduralMesh, NamedMeshes)
{
    // Named meshes repeat their UVs along the longer direction, for the mask.
    const std::pair<const char*, float> named[] = {{"sphere", 2.0f}, {"torus", 3.0f}, {"torus-knot", 8.0f}};
    for (const auto& [name, repeat] : named) {
        const Mesh mesh = makeNamedMesh(name);
        expectWellFormed(mesh, {repeat, 1.0f});
        float uMax = 0.0f;
        for (const Vertex& v : mesh.vertices) uMax = std::max(uMax, v.uv.x);
        EXPECT_FLOAT_EQ(uMax, repeat) << name;
        EXPECT_TRUE(mesh.closed) << name;
    }
}

TEST(FitToUnitSphere, CentresTheBoxAndScalesToRadiusOne)
{
    Mesh mesh = makeTorusKnot();
    for (Vertex& v : mesh.vertices) v.position = 7.0f * v.position + glm::vec3(3.0f, -2.0f, 5.0f);
    fitToUnitSphere(mesh);
    glm::vec3 lo(1e9f), hi(-1e9f);
    float radius = 0.0f;
    for (const Vertex& v : mesh.vertices) {
        lo = glm::min(lo, v.position);
        hi = glm::max(hi, v.position);
        radius = std::max(radius, glm::length(v.position));
    }
    EXPECT_NEAR(radius, 1.0f, 1e-5f);
    EXPECT_NEAR(glm::length(lo + hi), 0.0f, 1e-5f);
}

TEST(ComputeNormals, AreaWeightedAndSharedByPosition)
{
    // A big triangle facing +z and a small one facing +x meet at the origin, which appears
    // twice (as at a UV seam): both copies get the area-weighted mix.
    Mesh mesh;
    for (glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(2, 0, 0), glm::vec3(0, 2, 0), glm::vec3(0, 0, 0),
                        glm::vec3(0, 1, 0), glm::vec3(0, 0, 1)})
        mesh.vertices.push_back({p, {}, {}});
    mesh.indices = {0, 1, 2, 3, 4, 5};
    computeNormals(mesh);
    const glm::vec3 mixed = glm::normalize(glm::vec3(0.5f, 0.0f, 2.0f));  // areas 0.5 and 2
    EXPECT_NEAR(glm::distance(mesh.vertices[0].normal, mixed), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(mesh.vertices[3].normal, mixed), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(mesh.vertices[1].normal, glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(mesh.vertices[5].normal, glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
}

TEST(ComputeNormals, RegularTetrahedronPointsAwayFromTheCentre)
{
    Mesh mesh;
    for (glm::vec3 p : {glm::vec3(1, 1, 1), glm::vec3(1, -1, -1), glm::vec3(-1, 1, -1), glm::vec3(-1, -1, 1)})
        mesh.vertices.push_back({p, {}, {}});
    mesh.indices = {1, 3, 2, 0, 2, 3, 0, 3, 1, 0, 1, 2};
    computeNormals(mesh);
    for (const Vertex& v : mesh.vertices)
        EXPECT_NEAR(glm::distance(v.normal, glm::normalize(v.position)), 0.0f, 1e-6f);
    expectWindingFollowsNormals(mesh);
}

TEST(ComputeNormals, SameAsGroupingEveryPairByHand)
{
    // Random triangles over a small set of positions (so most repeat, as at seams), -0 next
    // to 0: each normal must equal, bit for bit, the one from comparing every vertex with
    // every other and summing its group's triangles in order.
    std::mt19937 random(7);
    const std::vector<float> coordinates{0.0f, -0.0f, 1.0f, -2.5f, 3e-3f, 1e30f};
    auto pick = [&] { return coordinates[random() % coordinates.size()]; };
    Mesh mesh;
    for (int i = 0; i < 600; ++i) mesh.vertices.push_back({{pick(), pick(), pick()}, {}, {}});
    for (int t = 0; t < 900; ++t)
        for (int k = 0; k < 3; ++k) mesh.indices.push_back(std::uint32_t(random() % mesh.vertices.size()));
    auto samePlace = [](glm::vec3 a, glm::vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; };  // -0 == 0
    std::vector<glm::dvec3> sums(mesh.vertices.size(), glm::dvec3(0.0));
    for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
        const glm::dvec3 a(mesh.vertices[mesh.indices[t]].position);
        const glm::dvec3 n = glm::cross(glm::dvec3(mesh.vertices[mesh.indices[t + 1]].position) - a,
                                        glm::dvec3(mesh.vertices[mesh.indices[t + 2]].position) - a);
        for (std::size_t k = 0; k < 3; ++k)
            for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
                if (samePlace(mesh.vertices[i].position, mesh.vertices[mesh.indices[t + k]].position)) sums[i] += n;
    }
    const std::vector<glm::vec3> normals = smoothNormals(mesh);
    ASSERT_EQ(normals.size(), mesh.vertices.size());
    for (std::size_t i = 0; i < normals.size(); ++i) {  // 600 vertices over 216 places: many shared
        const double length = glm::length(sums[i]);
        const glm::vec3 expected =
            length > 0.0 && std::isfinite(length) ? glm::vec3(sums[i] / length) : glm::vec3(0.0f, 0.0f, 1.0f);
        ASSERT_EQ(normals[i], expected) << "vertex " << i;
    }
}

// ---- files ----

class MeshFile : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap_test_mesh_" + std::to_string(std::random_device{}()));
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    fs::path write(const std::string& name, const std::string& bytes)
    {
        std::ofstream(dir / name, std::ios::binary) << bytes;
        return dir / name;
    }

    // Loading fails with one line that names the file and has `words` in it.
    static void expectInputError(const fs::path& path, const std::string& words)
    {
        std::string message;
        try {
            loadMesh(path);
        } catch (const InputError& e) {
            message = e.what();
        }
        EXPECT_NE(message.find(path.filename().string()), std::string::npos) << path << ": " << message;
        EXPECT_NE(message.find(words), std::string::npos) << path << ": " << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }

    fs::path dir;
};

const char* kCubeVertices =
    "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n";

TEST_F(MeshFile, ObjCubeOfQuads)
{
    const fs::path path =
        write("cube.obj", std::string("# quads, counter-clockwise from outside\n") + kCubeVertices +
                              "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
    const Mesh mesh = loadMesh(path);
    EXPECT_EQ(mesh.indices.size(), 36u);
    EXPECT_EQ(mesh.vertices.size(), 8u);  // corners are shared, not split per face
    EXPECT_FALSE(mesh.closed);
    expectWellFormed(mesh);  // computed normals, spherical UVs
    expectWindingFollowsNormals(mesh);
    // Each corner's normal mixes its three faces, weighted by the triangles that touch it
    // (one or two per face, by the diagonal): it points into the corner's octant.
    for (const Vertex& v : mesh.vertices) {
        EXPECT_GT(glm::dot(v.normal, glm::normalize(v.position)), 0.9f);
        for (int k = 0; k < 3; ++k) EXPECT_GT(v.normal[k] * v.position[k], 0.0f);
    }
}

TEST_F(MeshFile, ObjKeepsGivenNormalsAndUvsAndRelativeIndices)
{
    const fs::path path =
        write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.75\nvn 0 0 2\nf -3/1/1 -2/1/1 -1/1/1\n");
    const Mesh mesh = loadMesh(path);
    ASSERT_EQ(mesh.indices.size(), 3u);
    for (const Vertex& v : mesh.vertices) {
        EXPECT_EQ(v.normal, glm::vec3(0, 0, 1));
        EXPECT_EQ(v.uv, glm::vec2(0.25f, 0.75f));
    }
    EXPECT_EQ(mesh.vertices[mesh.indices[2]].position, glm::vec3(0, 1, 0));
}

TEST_F(MeshFile, ObjBadIndicesAreErrors)
{
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    expectInputError(write("big.obj", tri + "f 1 2 3\nf 1 2 9\n"),
                     "face 2 uses vertex index 9 but the file has 3 vertices");
    // A relative index reaching before the start: our check names it ("vertex index -5") on
    // tinyobjloader 2.0.0rc10 (Debian 12); rc13 (Debian 13) refuses the line itself ("invalid
    // relative vertex index").
    expectInputError(write("negative.obj", tri + "f 1 2 -5\n"), "vertex index");
    expectInputError(write("minus_one.obj", tri + "f 1 2 -4\n"), "vertex index");
    expectInputError(write("uv.obj", tri + "f 1/1 2/5 3/1\n"), "texture coordinate index 5");
    expectInputError(write("normal.obj", tri + "f 1//1 2//1 3//4\n"), "normal index 4");
    // tinyobjloader alone would drop this quad without an error.
    expectInputError(write("quad.obj", tri + "v 1 1 0\nf 1 2 4 7\n"), "vertex index 7");
    expectInputError(write("zero.obj", tri + "f 1 2 0\n"), "zero.obj");
    expectInputError(write("points.obj", tri), "no triangles");
}

// Messages count every face (a polygon is one face, a point too), however the triangles
// are stored; a file whose corners start bare and later name UVs keeps both kinds apart.
TEST_F(MeshFile, ObjFaceNumbersAndMixedCorners)
{
    const std::string quad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\n";
    expectInputError(write("polygons.obj", quad + "f 1 2 4 3\nf 1\nf 1 2 9\n"),
                     "face 3 uses vertex index 9 but the file has 4 vertices");
    expectInputError(write("triangles.obj", quad + "f 1 2 3\nf 2 4 3\nf 1 2 9\n"),
                     "face 3 uses vertex index 9 but the file has 4 vertices");
    const Mesh mesh = loadMesh(write("mixed.obj", quad + "f 1 2 3\nf 2/1 4/1 3/1\nf 1 2 3\n"));
    ASSERT_EQ(mesh.indices.size(), 9u);
    EXPECT_EQ(mesh.vertices.size(), 6u);  // (2, 3) bare and (2, 3) with the UV are different corners
    EXPECT_EQ(std::count_if(mesh.vertices.begin(), mesh.vertices.end(), [](const Vertex& v) { return v.uv == glm::vec2(0.5f); }), 3);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(mesh.indices[6 + k], mesh.indices[k]) << "the repeated bare triangle shares its vertices";
}

TEST_F(MeshFile, MissingAndUnknownFiles)
{
    expectInputError(dir / "missing.obj", "no such mesh file");
    EXPECT_THROW(makeNamedMesh((dir / "missing.gltf").string()), InputError);
    expectInputError(write("model.xyz", "solid"), "unknown mesh format");
    expectInputError(write("broken.gltf", "{ not json"), "broken.gltf");
    expectInputError(write("broken.glb", "glTF"), "broken.glb");
}

// ---- glTF: a regular tetrahedron with u16 indices and no normals ----

template <class T>
void append(std::string& bytes, std::initializer_list<T> values)
{
    for (T v : values) bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
}


// Positions (48 bytes), u16 indices (24 bytes), then constant UVs (32 bytes) with `badIndex`
// in the last index when it is not 0.
std::string tetrahedronBuffer(std::uint16_t badIndex = 0)
{
    std::string bytes;
    append<float>(bytes, {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1});
    const std::uint16_t last = badIndex ? badIndex : 2;
    append<std::uint16_t>(bytes, {1, 3, 2, 0, 2, 3, 0, 3, 1, 0, 1, last});
    append<float>(bytes, {0.25f, 0.25f, 0.25f, 0.25f, 0.25f, 0.25f, 0.25f, 0.25f});
    return bytes;
}

std::string tetrahedronJson(const std::string& bufferUri, const std::string& nodes, int positionCount = 4,
                            bool uvs = false)
{
    const std::string uv = uvs ? R"(, "TEXCOORD_0": 2)" : "";
    return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}], "nodes": )" + nodes +
           R"(, "meshes": [{"primitives": [{"attributes": {"POSITION": 0)" + uv + R"(}, "indices": 1},
                                           {"attributes": {"POSITION": 0}, "mode": 1}]}],
        "buffers": [{"byteLength": 104)" +
           bufferUri + R"(}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 24},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 32}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": )" +
           std::to_string(positionCount) +
           R"(, "type": "VEC3"},
                      {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"},
                      {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}]})";
}

const char* kTwoNodes =
    R"([{"mesh": 0, "translation": [5, 0, 0]}, {"children": [2]}, {"mesh": 0, "scale": [-1, 1, 1]}])";

std::string dataUri(const std::string& bytes)
{
    return R"(, "uri": "data:application/octet-stream;base64,)" + base64(bytes) + "\"";
}

// Each of the two copies (moved to x = 5, mirrored at x = 0) points away from its centre.
void expectTwoOutwardTetrahedra(const Mesh& mesh)
{
    ASSERT_EQ(mesh.vertices.size(), 8u);  // the line primitive is skipped
    ASSERT_EQ(mesh.indices.size(), 24u);
    expectWellFormed(mesh);
    expectWindingFollowsNormals(mesh);
    for (std::size_t i = 0; i < 8; ++i) {
        const Vertex& v = mesh.vertices[i];
        const glm::vec3 centre(i < 4 ? 5.0f : 0.0f, 0.0f, 0.0f);
        EXPECT_NEAR(glm::distance(v.normal, glm::normalize(v.position - centre)), 0.0f, 1e-5f) << i;
    }
    EXPECT_EQ(mesh.vertices[0].position, glm::vec3(6, 1, 1));
    EXPECT_EQ(mesh.vertices[4].position, glm::vec3(-1, 1, 1));
}

TEST_F(MeshFile, GltfWithoutNormalsGetsOutwardOnes)
{
    const fs::path path = write("tetra.gltf", tetrahedronJson(dataUri(tetrahedronBuffer()), kTwoNodes));
    const Mesh mesh = loadMesh(path);
    expectTwoOutwardTetrahedra(mesh);
    EXPECT_FALSE(mesh.closed);
}

TEST_F(MeshFile, GlbRoundTripWithUvs)
{
    std::string json = tetrahedronJson("", kTwoNodes, 4, true);
    json.resize((json.size() + 3) / 4 * 4, ' ');
    const std::string bin = tetrahedronBuffer();  // 104 bytes: already a multiple of 4
    std::string glb;
    append<std::uint32_t>(glb, {0x46546C67, 2, std::uint32_t(12 + 8 + json.size() + 8 + bin.size())});
    append<std::uint32_t>(glb, {std::uint32_t(json.size()), 0x4E4F534A});
    glb += json;
    append<std::uint32_t>(glb, {std::uint32_t(bin.size()), 0x004E4942});
    glb += bin;
    const Mesh mesh = loadMesh(write("tetra.glb", glb));
    expectTwoOutwardTetrahedra(mesh);
    for (const Vertex& v : mesh.vertices) EXPECT_EQ(v.uv, glm::vec2(0.25f, 0.75f));  // glTF's v runs down
}

TEST_F(MeshFile, GltfBadIndicesAndRangesAreErrors)
{
    expectInputError(write("index.gltf", tetrahedronJson(dataUri(tetrahedronBuffer(9)), kTwoNodes)),
                     "mesh 0 primitive 0 uses vertex index 9 but has 4 vertices");
    expectInputError(write("range.gltf", tetrahedronJson(dataUri(tetrahedronBuffer()), kTwoNodes, 40)),
                     "POSITION reads past the end of its buffer view");
    expectInputError(
        write("node.gltf", tetrahedronJson(dataUri(tetrahedronBuffer()), R"([{"mesh": 3}, {}])")), "mesh 3");
}

}  // namespace
}  // namespace spheremap
