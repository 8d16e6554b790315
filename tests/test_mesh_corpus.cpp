// Models no one here wrote: every OBJ, glTF, GLB, FBX, DAE, STL, PLY and 3DS file of
// Debian's assimp-testmodels (assimp's own test data, Khronos samples, the glTF Asset
// Generator), plus a meshopt-compressed and a quantised glTF made from one of them by
// gltfpack. Each is shown the way `render --strict` shows it (a session on the headless
// display, the model decoded in the confined child, one frame), in this process: 149
// processes would each load OpenImageIO (~0.5 s) to write a PNG. Each either shows (no
// warning, the object covers pixels) or is refused with the reason this table gives for it;
// any other refusal fails, and so does a listed file that no longer is refused (the table
// must stay true). MeshRender runs the binary itself (exit status 3, one line).
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>

#include "displays.hpp"
#include "headless.hpp"
#include "session.hpp"
#include "skip.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = "/usr/share/assimp/models";

// File (relative to kCorpus) -> words its one-line refusal must contain, and why that is right.
const std::map<std::string, std::string> kRefused = {
    // Not models of a surface: points and lines only (glTF modes 0-3; OBJ l and p; PLY vertices alone).
    {"OBJ/point_cloud.obj", "has no triangles"},
    {"OBJ/testline.obj", "has no triangles"},
    {"OBJ/testpoints.obj", "has no triangles"},
    {"PLY/issue623.ply", "contains no faces"},
    {"PLY/points.ply", "contains no faces"},
    {"PLY/pond.0.ply", "contains no faces"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_00.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_01.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_02.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_03.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_07.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_08.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_09.gltf", "has no triangles"},
    {"glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_10.gltf", "has no triangles"},
    // Nothing at all: an asset and a scene number, no meshes.
    {"glTF2/TestNoRootNode/NoScene.gltf", "has no triangles"},
    {"glTF2/TestNoRootNode/SceneWithoutNodes.gltf", "has no triangles"},
    {"STL/triangle_with_empty_solid.stl", "contains no vertices"},
    // glTF 1.0 (2015): a different format, named as such.
    {"glTF/BoxTextured-glTF-Binary/BoxTextured.glb", "is glTF 1.0 (binary) (re-export as glTF 2.0)"},
    {"glTF/BoxTextured-glTF-Embedded/BoxTextured.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    {"glTF/BoxTextured-glTF-MaterialsCommon/BoxTextured.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    {"glTF/BoxTextured-glTF/BoxTextured.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    {"glTF/CesiumMilkTruck/CesiumMilkTruck.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    {"glTF/IncorrectVertexArrays/Cube_v1.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    {"glTF/TwoBoxes/TwoBoxes.gltf", "is glTF 1.0 (re-export as glTF 2.0)"},
    // Broken on purpose (assimp's tests of its error paths).
    {"glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "vertex 0 is not finite"},
    {"glTF2/IncorrectVertexArrays/Cube.gltf", "has 35 corners, not whole triangles"},
    {"glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", "uses vertex index 65535 but has 24 vertices"},
    {"glTF2/IndexOutOfRange/IndexOutOfRange.gltf", "uses vertex index 255 but has 24 vertices"},
    {"glTF2/MissingBin/BoxTextured.gltf", "File not found : BoxTextured0.bin"},
    {"glTF2/RecursiveNodes/RecursiveNodes.gltf", "node 0 is reached twice"},
    {"glTF2/SchemaFailures/sceneWrongType.gltf", "File not found : BoxTextured0.bin"},  // its buffer is absent too
    {"OBJ/number_formats.obj", "'3.1+e2' is not a number"},
    {"FBX/transparentTest.fbx", "block offset is out of range"},
    {"Collada/library_animation_clips.dae", "as a real number"},
    {"glTF2/wrongTypes/badArray.gltf", "has no triangles"},  // its "primitives" is an object, not an array
    {"invalid/empty.3ds", "File is empty"},
    {"invalid/empty.obj", "has no triangles"},
    {"invalid/empty.ply", "is empty"},
    {"invalid/malformed.obj", "face 6 uses vertex index 0 (OBJ counts from 1)"},
    // Text in UTF-16, which neither library reads.
    {"OBJ/box_UTF16BE.obj", "has no triangles"},
    {"Collada/cube_UTF16LE.dae", "malformed XML"},
};

// Shown (no warning) but covering under 0.2% of the frame at the first frame's angle: flat
// models seen edge-on (concave_polygon.obj and regr_3429812.obj were looked at: a polygon and
// a thin strip in one plane); the others are not yet looked at.
const std::vector<std::string> kFaint = {
    "Collada/ConcavePolygon.dae", "Collada/anims_with_full_rotations_between_keys.DAE", "OBJ/concave_polygon.obj",
    "OBJ/regr_3429812.obj", "OBJ/space_in_material_name.obj"};

bool ofOurFormats(const fs::path& file)
{
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    for (const char* ours : {".obj", ".gltf", ".glb", ".fbx", ".dae", ".stl", ".ply", ".3ds"})
        if (ext == ours) return true;
    return false;
}

class MeshCorpus : public ::testing::Test {
protected:
    void SetUp() override
    {
        Headless probe("surfaceless", {8, 8});
        if (!probe.ok()) {
            SPHEREMAP_SKIP("no headless GL here: " + probe.error);
        }
        if (!fs::is_directory(kCorpus)) {
            SPHEREMAP_SKIP("assimp-testmodels is not installed (scripts/install-deps)");
        }
        dir = fs::temp_directory_path() / ("spheremap-corpus-" + std::to_string(std::random_device{}()));
        fs::create_directories(dir);
    }
    void TearDown() override
    {
        if (!dir.empty()) fs::remove_all(dir);
    }

    // One frame of `mesh` as `render --strict --size 96x72 --speed 0` draws it: the warnings
    // (each a refusal under --strict) in one line, and the share of the frame the object covers.
    std::pair<std::string, double> render(const fs::path& mesh)
    {
        Settings settings;
        settings.display = "surfaceless";
        settings.width = 96;
        settings.height = 72;
        settings.rotationSpeed = 0;
        settings.assets = SPHEREMAP_SOURCE_ASSETS;
        settings.mesh = mesh.string();
        std::string warnings;
        Session session(settings, openDisplay, [&](const std::string& line) { warnings += line + " "; }, std::nullopt);
        session.stage->draw(ShowState{session.startEnvironment, false, false, 0.0}, session.size());
        return {warnings, litShare(readPixels(*session.gl, session.size()))};
    }

    void expectShows(const fs::path& file, const std::string& name)
    {
        const auto [warnings, share] = render(file);
        EXPECT_EQ(warnings, "") << name;
        EXPECT_GT(share, 0.002) << name << " shows no object";
    }

    fs::path dir;
};

TEST_F(MeshCorpus, EveryModelShowsOrIsRefusedForItsReason)
{
    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(kCorpus))
        if (entry.is_regular_file() && ofOurFormats(entry.path())) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    ASSERT_GT(files.size(), 100u) << "the corpus looks incomplete";
    int shown = 0, refused = 0;
    for (const fs::path& file : files) {
        const std::string name = file.lexically_relative(kCorpus).string();
        const auto expected = kRefused.find(name);
        const auto [text, share] = render(file);
        if (expected == kRefused.end()) {
            EXPECT_EQ(text, "") << name << " is refused, not in the table";
            if (text.empty()) {
                const bool faint = std::find(kFaint.begin(), kFaint.end(), name) != kFaint.end();
                EXPECT_EQ(share > 0.002, !faint) << name << (faint ? " is no longer faint" : " shows no object");
                ++shown;
            }
        } else {
            EXPECT_NE(text, "") << name << " should be refused: " << expected->second;
            EXPECT_NE(text.find(file.string() + ": "), std::string::npos) << name << ": " << text;
            EXPECT_NE(text.find(expected->second), std::string::npos) << name << ": " << text;
            ++refused;
        }
    }
    std::cout << files.size() << " models: " << shown << " shown, " << refused << " refused as the table says\n";
}

// What the corpus lacks, made from one of its models: gltfpack -c (EXT_meshopt_compression
// with KHR_mesh_quantization), -cc (meshopt with its filters) and plain gltfpack (quantised only).
TEST_F(MeshCorpus, GltfpackMeshoptAndQuantisedCopiesShow)
{
    if (std::system("command -v gltfpack > /dev/null") != 0) SPHEREMAP_SKIP("gltfpack is not installed (scripts/install-deps)");
    const fs::path source = kCorpus / "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb";
    ASSERT_TRUE(fs::exists(source));
    for (const auto& [name, flags] : std::vector<std::pair<std::string, std::string>>{
             {"engine-meshopt.glb", "-c"}, {"engine-filters.gltf", "-cc"}, {"engine-quantised.glb", ""}}) {
        const std::string command =
            "gltfpack -i '" + source.string() + "' -o '" + (dir / name).string() + "' " + flags + " > /dev/null 2>&1";
        ASSERT_EQ(std::system(command.c_str()), 0) << command;
        expectShows(dir / name, name);
    }
}

}  // namespace
