// Hostile and odd mesh files, each class written here at test time: deep node chains and
// JSON nesting, shapes with no visible area, NaN/Inf words, overflowing indices, coordinates
// near the float limit, URIs outside the model's folder, unreadable files, the size budget.
// Each must load correctly or be refused with one line naming the file and the problem.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "errors.hpp"
#include "mesh.hpp"
#include "mesh_formats.hpp"
#include "base64.hpp"

namespace spheremap {
namespace {

namespace fs = std::filesystem;
using testing::base64;


template <class T>
void append(std::string& bytes, std::initializer_list<T> values)
{
    for (T v : values) bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A regular tetrahedron scaled by `scale`: 48 bytes of positions, 24 of u16 indices.
std::string tetrahedron(float scale = 1.0f)
{
    std::string bytes;
    for (float c : {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1}) append<float>(bytes, {c * scale});
    append<std::uint16_t>(bytes, {1, 3, 2, 0, 2, 3, 0, 3, 1, 0, 1, 2});
    return bytes;
}

std::string dataUri(const std::string& bytes) { return "data:application/octet-stream;base64," + base64(bytes); }

struct Gltf {
    std::string nodes = R"([{"mesh": 0}])";
    std::string sceneNodes = "[0]";
    std::string uri = dataUri(tetrahedron());
    std::string positionView = R"({"buffer": 0, "byteOffset": 0, "byteLength": 48})";
    std::string positionCount = "4";
    std::string extra;  // more top-level members, each with a leading comma
    std::string json() const
    {
        return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": )" + sceneNodes +
               R"(}], "nodes": )" + nodes + R"(, "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "buffers": [{"byteLength": 72, "uri": ")" + uri + R"("}],
            "bufferViews": [)" + positionView + R"(, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": )" + positionCount +
               R"(, "type": "VEC3"},
                          {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}])" + extra + "}";
    }
};

// The same JSON as a .glb with no binary chunk (its buffer is a data URI).
std::string glb(std::string json)
{
    json.resize((json.size() + 3) / 4 * 4, ' ');
    std::string bytes;
    append<std::uint32_t>(bytes, {0x46546C67, 2, std::uint32_t(12 + 8 + json.size())});
    append<std::uint32_t>(bytes, {std::uint32_t(json.size()), 0x4E4F534A});
    return bytes + json;
}

class HostileMesh : public ::testing::Test {
protected:
    void SetUp() override
    {
        root = fs::temp_directory_path() / ("spheremap_hostile_" + std::to_string(std::random_device{}()));
        dir = root / "model";
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(root); }

    fs::path write(const std::string& name, const std::string& bytes)
    {
        std::ofstream(dir / name, std::ios::binary) << bytes;
        return dir / name;
    }

    // The one-line message loading gives, or "" when it loads.
    static std::string refusal(const fs::path& path)
    {
        try {
            loadMesh(path);
        } catch (const InputError& e) {
            return e.what();
        }
        return "";
    }

    static void expectRefused(const fs::path& path, const std::string& words)
    {
        const std::string message = refusal(path);
        EXPECT_NE(message.find(path.filename().string()), std::string::npos) << path << ": " << message;
        EXPECT_NE(message.find(words), std::string::npos) << path << ": '" << message << "'";
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }

    fs::path root, dir;
};

TEST_F(HostileMesh, GltfParentChainTensOfThousandsDeepLoads)
{
    // Node i is the parent of node i + 1, each moving 0.001 along x; the last holds the mesh.
    const int depth = 40000;
    Gltf gltf;
    gltf.nodes = "[";
    for (int i = 0; i < depth; ++i)
        gltf.nodes += R"({"translation": [0.001, 0, 0], )" +
                      (i + 1 < depth ? R"("children": [)" + std::to_string(i + 1) + "]}," : std::string(R"("mesh": 0}])"));
    const Mesh mesh = loadMesh(write("chain.gltf", gltf.json()));
    ASSERT_EQ(mesh.vertices.size(), 4u);
    EXPECT_NEAR(mesh.vertices[0].position.x, 1.0f + 0.001f * depth, 1e-3f);
    EXPECT_NEAR(mesh.vertices[0].position.y, 1.0f, 1e-6f);
}

TEST_F(HostileMesh, GltfCyclesAndSecondParentsAreRefused)
{
    Gltf cycle;
    cycle.nodes = R"([{"mesh": 0, "children": [1]}, {"children": [2]}, {"children": [0]}])";
    expectRefused(write("cycle.gltf", cycle.json()), "node 0 is reached twice");
    Gltf shared;  // a diamond, doubling at every level, would otherwise take forever
    shared.nodes = R"([{"children": [1, 2]}, {"children": [3]}, {"children": [3]}, {"mesh": 0}])";
    expectRefused(write("shared.gltf", shared.json()), "node 3 is reached twice");
}

TEST_F(HostileMesh, GltfJsonNestedTensOfThousandsDeepIsRefused)
{
    Gltf gltf;
    gltf.extra = R"(, "extras": )" + std::string(50000, '[') + std::string(50000, ']');
    expectRefused(write("nested.gltf", gltf.json()), "nests more than 128 levels deep");
    expectRefused(write("nested.glb", glb(gltf.json())), "nests more than 128 levels deep");
    // Brackets inside strings are text, not nesting.
    Gltf text;
    text.extra = R"(, "extras": {"note": ")" + std::string(1000, '[') + R"(\"{"})";
    EXPECT_EQ(refusal(write("text.gltf", text.json())), "");
    EXPECT_EQ(refusal(write("text.glb", glb(text.json()))), "");
}

TEST_F(HostileMesh, NoVisibleAreaIsRefusedNotBlank)
{
    expectRefused(write("collinear.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nv 3 3 3\nf 1 2 3\nf 2 3 4\n"),
                  "no visible area");
    expectRefused(write("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 2 3 3\nf 1 2 1\n"),
                  "no visible area");
    expectRefused(write("denormal.obj", "v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n"), "no visible");
    Gltf stride;  // 4-byte stride under 12-byte positions: overlapping, collapsed
    stride.positionView = R"({"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 4})";
    expectRefused(write("stride.gltf", stride.json()), "byteStride 4, smaller than its 12-byte elements");
    Gltf zeros;
    zeros.nodes = R"([{"mesh": 0, "matrix": [0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0]}])";
    expectRefused(write("zeros.gltf", zeros.json()), "no visible");
    Gltf flat;  // flattened onto a plane by its scale: still visible, so it loads
    flat.nodes = R"([{"mesh": 0, "scale": [1, 1, 0]}])";
    EXPECT_EQ(refusal(write("flat.gltf", flat.json())), "");
    Gltf tiny;
    tiny.uri = dataUri(tetrahedron(1e-39f));
    expectRefused(write("tiny.gltf", tiny.json()), "no visible");
}

TEST_F(HostileMesh, ObjNanAndInfWordsAreCaught)
{
    const std::string rest = "v 1 0 0\nv 0 1 0\nf 1 2 3\n";
    expectRefused(write("nan.obj", "v nan 0 0\n" + rest), "line 1: 'nan' is not a finite number");
    expectRefused(write("inf.obj", "v 0 -inf 0\n" + rest), "'-inf' is not a finite number");
    expectRefused(write("infinity.obj", "# x\r\nv 0 0 Infinity\r\n" + rest), "line 2: 'Infinity'");
    expectRefused(write("huge.obj", "v 0 0 1e39\n" + rest), "1e39 is too large for a float");
    expectRefused(write("overflow.obj", "v 0 0 1e400\n" + rest), "1e400 is too large");
    expectRefused(write("word.obj", "v 0 zero 0\n" + rest), "'zero' is not a number");
    expectRefused(write("short.obj", "v 0 0\n" + rest), "a vertex needs x y z");
    expectRefused(write("normal.obj", rest + "vn NaN 0 1\n"), "line 4: 'NaN'");
    expectRefused(write("uv.obj", rest + "vt 0.5 inf\nf 1/1 2/1 3/1\n"), "line 4: 'inf'");
    // Words the library reads as numbers still load: signs, exponents, underflow, comments.
    const Mesh mesh = loadMesh(write("fine.obj", "v +0 -0. 1e-400\nv .5e1 0 0 # x\nv 0 1E+1 0\nf 1 2 3\n"));
    ASSERT_EQ(mesh.vertices.size(), 3u);
    EXPECT_EQ(mesh.vertices[1].position, glm::vec3(5, 0, 0));
    // Plain decimals skip the conversion: the edges of that shortcut say the same as before.
    const std::string nines38(38, '9'), nines39(39, '9');
    EXPECT_EQ(refusal(write("38.obj", "v -" + nines38 + ".5 0 0\nv 0 " + nines38 + " 0\nv 0 0 0\nf 1 2 3\n")), "");
    expectRefused(write("39.obj", "v 0 " + nines39 + " 0\n" + rest), nines39 + " is too large for a float");
    expectRefused(write("dots.obj", "v 0 1.2.3 0\n" + rest), "'1.2.3' is not a number");
    expectRefused(write("sign.obj", "v 0 - 0\n" + rest), "'-' is not a number");
    expectRefused(write("tail.obj", "v 0 12x 0\n" + rest), "'12x' is not a number");
}

TEST_F(HostileMesh, ALargeObjSaysTheFirstProblemWithItsLine)
{
    // Over 1 MB the scan runs in two halves at once: a problem in the second half still
    // names its line in the file, and one in the first half wins over it.
    auto lines = [](int count, const std::string& ending) {
        std::string text;
        for (int i = 0; i < count; ++i) text += "v 0.5 1 0" + ending;
        return text;
    };
    for (const std::string ending : {"\n", "\r\n"}) {
        const std::string before = lines(149999, ending), after = lines(50000, ending) + "f 1 2 3" + ending;
        expectRefused(write("late.obj", before + "v 0 nan 0" + ending + after), "line 150000: 'nan' is not a finite number");
        std::string early = before;
        early.insert(9 * (9 + ending.size()), "v 0 0" + ending);  // a new line 10, without its z
        expectRefused(write("both.obj", early + "v 0 nan 0" + ending + after), "line 10: a vertex needs x y z");
    }
}

TEST_F(HostileMesh, ObjFaceIndexOverflowIsRefused)
{
    // 2^32 + 2 wraps to 2 in an int: without the scan this would quietly use vertex 2.
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    expectRefused(write("wrap.obj", tri + "f 1 2 4294967298\n"), "line 4: face corner '4294967298': index 4294967298 is out of range");
    expectRefused(write("negative.obj", tri + "f 1 2 -99999999999999999999\n"), "is out of range");
    expectRefused(write("normal.obj", tri + "vn 0 0 1\nf 1//1 2//1 3//4294967297\n"), "3//4294967297");
    expectRefused(write("big.obj", tri + "f 1 2 2147483647\n"), "uses vertex index 2147483647");
    // Nine digits or fewer skip the range check: ten that fit an int are still only too far.
    expectRefused(write("ten.obj", tri + "f 1 2 0000000003/0000000001\n"), "texture coordinate index 1");
    expectRefused(write("ten-big.obj", tri + "f 1 2 2147483648\n"), "index 2147483648 is out of range");
}

TEST_F(HostileMesh, CoordinatesNearTheFloatLimitLoadAndFit)
{
    // The tetrahedron of tetrahedron(3e38), as OBJ.
    const fs::path obj = write("vast.obj", "v 3e38 3e38 3e38\nv 3e38 -3e38 -3e38\nv -3e38 3e38 -3e38\n"
                                           "v -3e38 -3e38 3e38\nf 2 4 3\nf 1 3 4\nf 1 4 2\nf 1 2 3\n");
    Gltf gltf;
    gltf.uri = dataUri(tetrahedron(3e38f));
    for (const fs::path& path : {obj, write("vast.gltf", gltf.json())}) {
        SCOPED_TRACE(path.filename());
        const Mesh mesh = makeNamedMesh(path.string());
        ASSERT_EQ(mesh.vertices.size(), 4u);
        for (const Vertex& v : mesh.vertices) {
            // A regular tetrahedron: every corner at distance 1 after the fit, normals outward.
            EXPECT_NEAR(glm::length(v.position), 1.0f, 1e-5f);
            EXPECT_NEAR(glm::dot(v.normal, v.position), 1.0f, 1e-5f);
        }
    }
    // Past the float limit only through a transform: said as such.
    Gltf scaled;
    scaled.uri = dataUri(tetrahedron(3e38f));
    scaled.nodes = R"([{"mesh": 0, "scale": [2, 2, 2]}])";
    expectRefused(write("scaled.gltf", scaled.json()), "too large for a float after its node's transform");
}

TEST_F(HostileMesh, GltfUrisAreConfinedToTheModelsFolder)
{
    std::ofstream(root / "outside.bin", std::ios::binary) << tetrahedron();
    std::ofstream(dir / "inside.bin", std::ios::binary) << tetrahedron();
    fs::create_directory(dir / "sub");
    Gltf gltf;
    for (const std::string uri : {"inside.bin", "sub/../inside.bin"}) {
        gltf.uri = uri;
        EXPECT_EQ(refusal(write("ok.gltf", gltf.json())), "") << uri;
    }
    const std::string refused = "outside the model's folder";
    gltf.uri = "../outside.bin";
    expectRefused(write("dotdot.gltf", gltf.json()), "refers to '../outside.bin', " + refused);
    gltf.uri = "%2e%2e/outside.bin";  // URI-decoded by the library
    expectRefused(write("encoded.gltf", gltf.json()), refused);
    gltf.uri = (root / "outside.bin").string();
    expectRefused(write("absolute.gltf", gltf.json()), refused);
    // A link beside the model is followed only while it stays inside the folder.
    fs::create_symlink(root / "outside.bin", dir / "link-out.bin");
    fs::create_symlink(dir / "inside.bin", dir / "link-in.bin");
    gltf.uri = "link-in.bin";
    EXPECT_EQ(refusal(write("link-in.gltf", gltf.json())), "");
    gltf.uri = "link-out.bin";
    expectRefused(write("link-out.gltf", gltf.json()), "refers to 'link-out.bin', " + refused);
    gltf.uri = dataUri(tetrahedron());
    gltf.extra = R"(, "images": [{"uri": "../outside.png"}])";
    expectRefused(write("image.gltf", gltf.json()), "refers to '../outside.png'");
    // Not looked for in the working folder either.
    gltf.extra.clear();
    gltf.uri = "only_in_cwd.bin";
    const fs::path model = write("cwd.gltf", gltf.json());
    const fs::path cwd = fs::current_path();
    fs::current_path(root);
    std::ofstream(root / "only_in_cwd.bin", std::ios::binary) << tetrahedron();
    const std::string message = refusal(model);
    fs::current_path(cwd);
    EXPECT_NE(message, "");
    EXPECT_NE(message.find("only_in_cwd.bin"), std::string::npos) << message;
}

TEST_F(HostileMesh, EmptyMeshSettingSaysSo)
{
    for (auto load : {+[] { loadMesh(""); }, +[] { makeNamedMesh(""); }}) {
        std::string message;
        try {
            load();
        } catch (const InputError& e) {
            message = e.what();
        }
        EXPECT_EQ(message.rfind("mesh: no file named (set mesh to sphere", 0), 0u) << message;
    }
}

TEST_F(HostileMesh, UnreadableFilesSayWhy)
{
    const fs::path path = write("locked.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    fs::permissions(path, fs::perms::none);
    // Root reads anything: the check runs in a child that has become nobody.
    int pipeFds[2];
    ASSERT_EQ(pipe(pipeFds), 0);
    const pid_t child = fork();
    if (child == 0) {
        close(pipeFds[0]);
        if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
        const std::string message = refusal(path);
        if (::write(pipeFds[1], message.data(), message.size()) < 0) _exit(4);
        _exit(0);
    }
    close(pipeFds[1]);
    std::string message;
    char buffer[512];
    for (ssize_t got; (got = read(pipeFds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, std::size_t(got));
    close(pipeFds[0]);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
    EXPECT_NE(message.find("locked.obj: permission denied"), std::string::npos) << message;

    ASSERT_EQ(mkfifo((dir / "pipe.obj").c_str(), 0644), 0);  // would block a plain read forever
    expectRefused(dir / "pipe.obj", "is not a regular file");
    fs::create_directory(dir / "folder.gltf");
    expectRefused(dir / "folder.gltf", "is a folder");
    expectRefused(dir / "missing.glb", "no such mesh file");
}

TEST_F(HostileMesh, SizeBudgetIsCheckedBeforeDecoding)
{
    using mesh_formats::kMaxTriangles;
    using mesh_formats::kMaxVertices;
    const std::string over = std::to_string(kMaxVertices + 1);
    // glTF: the accessor's count says it, whatever the buffer holds.
    Gltf gltf;
    gltf.positionCount = over;
    expectRefused(write("many.gltf", gltf.json()),
                  "has " + over + " vertices, over the limit of " + std::to_string(kMaxVertices));
    EXPECT_NE(refusal(dir / "many.gltf").find("Decimate"), std::string::npos);
    // OBJ: the scan counts vertex lines, and triangles as a fan of each face's corners.
    std::string vertices;
    vertices.reserve((kMaxVertices + 1) * 8);
    for (std::size_t i = 0; i <= kMaxVertices; ++i) vertices += "v 0 0 0\n";
    expectRefused(write("many.obj", vertices), "has " + over + " vertices");
    std::string fan = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf";
    fan.reserve(fan.size() + (kMaxTriangles + 3) * 2);
    for (std::size_t i = 0; i < kMaxTriangles + 3; ++i) fan += " 1";
    expectRefused(write("fan.obj", fan + "\n"), "has " + std::to_string(kMaxTriangles + 1) + " triangles");
}

}  // namespace
}  // namespace spheremap
