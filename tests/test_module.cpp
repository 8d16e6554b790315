// The image module as an installed binary finds it: relative to the binary, never in the
// build tree. The binary is copied out of its build tree; with the module missing or
// broken, the show goes on with the built-in maps and says so in one line.
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "headless.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

struct Result {
    int status = -1;
    std::vector<std::string> errLines;
};

// Share of pixels well above the dark background in a binary PPM (P6, maxval 255).
double litShare(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    std::string magic;
    int width = 0, height = 0, maxValue = 0;
    in >> magic >> width >> height >> maxValue;
    in.get();
    EXPECT_EQ(magic, "P6");
    EXPECT_EQ(maxValue, 255);
    std::vector<unsigned char> rgb(std::size_t(width) * height * 3);
    in.read(reinterpret_cast<char*>(rgb.data()), std::streamsize(rgb.size()));
    if (!in || width <= 0) return 0;
    long lit = 0;
    for (std::size_t i = 0; i < rgb.size(); i += 3) lit += rgb[i] + rgb[i + 1] + rgb[i + 2] > 120;
    return double(lit) / (double(width) * height);
}

class ModuleLookup : public ::testing::Test {
protected:
    void SetUp() override
    {
        Headless probe("surfaceless", {8, 8});
        if (!probe.ok()) GTEST_SKIP() << "no headless GL here: " << probe.error;
        root = fs::temp_directory_path() / ("spheremap-module-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(root);
        fs::create_directories(root / "bin");
        binary = root / "bin/spheremap";
        fs::copy_file(SPHEREMAP_BINARY, binary);
        moduleFolder = (root / "bin" / SPHEREMAP_MODULE_FROM_BINDIR).lexically_normal();
        modulePath = moduleFolder / "libspheremap_oiio.so";
    }
    void TearDown() override { fs::remove_all(root); }

    void placeModule(const fs::path& from)
    {
        fs::create_directories(moduleFolder);
        fs::copy_file(from, modulePath, fs::copy_options::overwrite_existing);
    }

    // Renders with no texture cache, so every map must be decoded.
    Result render(const std::string& output, const std::string& extra = "")
    {
        const BinaryRun r = runProgram(binary,
                                       "render --display surfaceless --size 96x72 --assets " SPHEREMAP_SOURCE_ASSETS
                                       " --output " + (root / output).string() + " " + extra,
                                       root, "SPHEREMAP_CACHE=off");
        return {r.status, r.errLines()};
    }

    // Exit 0, one line on stderr that names the module's path and the remedy, and the
    // object on screen with the built-in maps.
    void expectShowGoesOn(const std::string& why)
    {
        const Result result = render("frame.ppm");
        EXPECT_EQ(result.status, 0);
        ASSERT_EQ(result.errLines.size(), 1u) << ::testing::PrintToString(result.errLines);
        const std::string& line = result.errLines[0];
        EXPECT_NE(line.find(modulePath.string()), std::string::npos) << line;
        EXPECT_NE(line.find(why), std::string::npos) << line;
        EXPECT_NE(line.find("reinstall the"), std::string::npos) << line;
        EXPECT_NE(line.find("built-in maps"), std::string::npos) << line;
        EXPECT_EQ(line.find(SPHEREMAP_BUILD_TREE), std::string::npos) << "looked in the build tree: " << line;
        EXPECT_GT(litShare(root / "frame.ppm"), 0.1) << "the picture is (nearly) black";
        EXPECT_EQ(render("frame.ppm", "--strict").status, 3);
    }

    fs::path root, binary, moduleFolder, modulePath;
};

}  // namespace

TEST_F(ModuleLookup, InstalledBesideTheBinaryIsFound)
{
    placeModule(SPHEREMAP_MODULE);
    const Result result = render("frame.png", "--strict");
    EXPECT_EQ(result.status, 0) << ::testing::PrintToString(result.errLines);
    EXPECT_TRUE(result.errLines.empty()) << ::testing::PrintToString(result.errLines);
    EXPECT_TRUE(fs::is_regular_file(root / "frame.png"));
}

TEST_F(ModuleLookup, MissingModuleIsOneLineAndTheShowGoesOn)
{
    expectShowGoesOn("no such file");
}

TEST_F(ModuleLookup, GarbageModuleIsOneLineAndTheShowGoesOn)
{
    fs::create_directories(moduleFolder);
    {
        std::ofstream garbage(modulePath);
        for (int i = 0; i < 20; ++i) garbage << "this is not a shared object\n";  // longer than an ELF header
    }
    expectShowGoesOn("invalid ELF header");
}

TEST_F(ModuleLookup, ModuleWithoutTheEntryIsOneLineAndTheShowGoesOn)
{
    placeModule(SPHEREMAP_NOT_A_MODULE);
    expectShowGoesOn("no spheremap_image_codec");
}

// A PNG needs the module: the frame is still rendered, and the write fails in one line
// that names the file.
TEST_F(ModuleLookup, WritingAPngWithoutTheModuleSaysSo)
{
    const Result result = render("frame.png");
    EXPECT_EQ(result.status, 2);
    ASSERT_FALSE(result.errLines.empty());
    const std::string& last = result.errLines.back();
    EXPECT_NE(last.find((root / "frame.png").string()), std::string::npos) << last;
    EXPECT_NE(last.find(".ppm"), std::string::npos) << last;
    EXPECT_FALSE(fs::exists(root / "frame.png"));
}
