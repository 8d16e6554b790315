// Hostile meshes through the real binary with --strict: a mesh that would draw nothing is
// refused in one line, the built-in torus knot is on screen and the exit status is 3 (never
// exit 0 with the background alone); meshes that are odd but valid show and exit 0.
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "decoder.hpp"
#include "headless.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

class MeshRender : public ::testing::Test {
protected:
    void SetUp() override
    {
        Headless probe("surfaceless", {8, 8});
        if (!probe.ok()) GTEST_SKIP() << "no headless GL here: " << probe.error;
        dir = fs::temp_directory_path() /
              ("spheremap-mesh-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    fs::path write(const std::string& name, const std::string& text)
    {
        std::ofstream(dir / name, std::ios::binary) << text;
        return dir / name;
    }

    // Renders one frame of `mesh` with --strict: the exit status and the stderr lines.
    std::pair<int, std::vector<std::string>> render(const fs::path& mesh)
    {
        const BinaryRun r = runBinary("render --strict --display surfaceless --size 160x120 --speed 0 --assets " +
                                          std::string(SPHEREMAP_SOURCE_ASSETS) + " --output " + (dir / "frame.png").string() +
                                          " --mesh " + mesh.string(),
                                      dir);
        return {r.status, r.errLines()};
    }

    double objectShare() const { return spheremap::testing::litShare(loadImage(dir / "frame.png")); }

    fs::path dir;
};

TEST_F(MeshRender, NothingVisibleIsRefusedWithTheBuiltInOnScreen)
{
    const std::pair<const char*, const char*> cases[] = {
        {"collinear.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n"},
        {"denormal.obj", "v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n"},
        {"nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"zeros.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "matrix": [0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,0]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]})"},
    };
    for (const auto& [name, text] : cases) {
        SCOPED_TRACE(name);
        const auto [status, lines] = render(write(name, text));
        EXPECT_EQ(status, 3);
        ASSERT_EQ(lines.size(), 1u);
        EXPECT_NE(lines[0].find(name), std::string::npos) << lines[0];
        EXPECT_NE(lines[0].find("torus knot"), std::string::npos) << lines[0];
        EXPECT_GT(objectShare(), 0.02) << "the built-in object is not on screen";
    }
}

TEST_F(MeshRender, CoordinatesNearTheFloatLimitShow)
{
    // A tetrahedron with corners at +-3e38: centred and scaled like any other.
    const auto [status, lines] = render(write("vast.obj", "v 3e38 3e38 3e38\nv 3e38 -3e38 -3e38\nv -3e38 3e38 -3e38\n"
                                                          "v -3e38 -3e38 3e38\nf 2 4 3\nf 1 3 4\nf 1 4 2\nf 1 2 3\n"));
    EXPECT_EQ(status, 0) << (lines.empty() ? "" : lines[0]);
    EXPECT_TRUE(lines.empty());
    EXPECT_GT(objectShare(), 0.02) << "the tetrahedron is not on screen";
}

}  // namespace
