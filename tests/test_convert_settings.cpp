// A panorama named in the settings ([[environments]] panorama = ...): converted on the
// first run, from the texture cache on the next, and a bad one still leaves a picture.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <sys/stat.h>
#include <sys/wait.h>

#include "convert_inputs.hpp"
#include "headless.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

class PanoramaSetting : public ::testing::Test {
protected:
    void SetUp() override
    {
        Headless probe("surfaceless", {8, 8});
        SPHEREMAP_REQUIRE(probe);
        dir = fs::temp_directory_path() /
              ("spheremap-panorama-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    // Renders one frame with `config`, roughness on, by `program`; returns the exit status,
    // stderr in `err`.
    int render(const std::string& config, std::string& err, const std::string& environment = "",
               const fs::path& program = SPHEREMAP_BINARY)
    {
        std::ofstream(dir / "config.toml") << config;
        const BinaryRun r = runProgram(program,
                                       "render --display surfaceless --size 96x72 --strict --roughness true --config " +
                                           (dir / "config.toml").string() + " --output " + (dir / "frame.png").string(),
                                       dir, environment + " SPHEREMAP_CACHE=" + (dir / "cache").string());
        err = r.err;
        return r.status;
    }

    // Each entry's inode: an entry written again is a new file renamed into place (a read
    // only touches its mtime).
    std::map<std::string, ino_t> cacheEntries() const
    {
        std::map<std::string, ino_t> entries;
        std::error_code error;
        for (const auto& entry : fs::directory_iterator(dir / "cache", error)) {
            struct stat info {};
            if (stat(entry.path().c_str(), &info) == 0) entries[entry.path().string()] = info.st_ino;
        }
        return entries;
    }

    double litShare() const { return spheremap::testing::litShare(decodeImageFile(dir / "frame.png")); }

    fs::path dir;
};

const char* kConfig =
    "[[environments]]\nname = \"hall\"\npanorama = \"hall.hdr\"\nexposure = \"auto\"\nyaw = 30\nroughness = 12\n";

TEST_F(PanoramaSetting, ConvertedOnceThenFromTheCache)
{
    writeFloatImage(dir / "hall.hdr", equirectOf([](glm::vec3 d) { return glm::vec3(d.y > 0 ? 3.0f : 0.4f, 1.0f, 0.5f); }, 256));
    std::string err;
    ASSERT_EQ(render(kConfig, err), 0) << err;
    EXPECT_GT(litShare(), 0.1);
    const auto first = cacheEntries();
    EXPECT_GE(first.size(), 2u);  // the sharp and the rough layer (and the mask's entry)
    const std::string firstFrame = [&] { std::ifstream in(dir / "frame.png", std::ios::binary); return std::string(std::istreambuf_iterator<char>(in), {}); }();
    ASSERT_EQ(render(kConfig, err), 0) << err;
    EXPECT_EQ(cacheEntries(), first);  // read, not written again
    std::ifstream in(dir / "frame.png", std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), firstFrame);
    // Other settings are another conversion.
    ASSERT_EQ(render(std::string(kConfig) + "pitch = 10\n", err), 0) << err;
    EXPECT_EQ(cacheEntries().size(), first.size() + 2);
}

TEST_F(PanoramaSetting, BadPanoramaLeavesAPicture)
{
    writeFloatImage(dir / "hall.hdr", blankImage(300, 100));
    std::string err;
    EXPECT_EQ(render(kConfig, err), 3) << err;  // --strict: something fell back
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find("hall.hdr"), std::string::npos) << err;
    EXPECT_NE(err.find("2:1"), std::string::npos) << err;
    EXPECT_GT(litShare(), 0.1);
}

// The same hostile values through the settings: a 3e38 'sun' is a highlight in a lit
// world (not black maps at -inf EV), and a panorama whose every pixel is NaN is one line
// naming it, with the built-in map shown, not a black object.
TEST_F(PanoramaSetting, FiniteExtremesAreNotBlack)
{
    writeFloatImage(dir / "hall.exr", equirectOf(
                                          [](glm::vec3 d) {
                                              if (d.z > 0.999f) return glm::vec3(3e38f);
                                              return glm::vec3(d.y > 0 ? 3.0f : 0.4f, 1.0f, 0.5f);
                                          },
                                          256));
    std::string err;
    ASSERT_EQ(render("[[environments]]\nname = \"hall\"\npanorama = \"hall.exr\"\n", err), 0) << err;
    EXPECT_TRUE(err.empty()) << err;
    EXPECT_GT(litShare(), 0.1);
}

TEST_F(PanoramaSetting, PanoramaThatCarriesNothingLeavesAPicture)
{
    writeFloatImage(dir / "hall.exr", filled(blankImage(128, 64), std::nanf("")));
    std::string err;
    EXPECT_EQ(render("[[environments]]\nname = \"hall\"\npanorama = \"hall.exr\"\n", err), 3) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find("hall.exr: every pixel is NaN, infinite or negative"), std::string::npos) << err;
    EXPECT_GT(litShare(), 0.1);
}

// The panorama is decoded by the confined child: a decoder that crashes (spheremap-faulty's,
// told to) costs one line naming the file, and the built-in map is shown.
TEST_F(PanoramaSetting, DecodedAtArmsLength)
{
    writeFloatImage(dir / "hall.hdr", equirectOf([](glm::vec3 d) { return glm::vec3(d.y > 0 ? 3.0f : 0.4f); }, 64));
    std::string err;
    EXPECT_EQ(render(kConfig, err, "SPHEREMAP_DECODER_TEST=crash", SPHEREMAP_FAULTY_BINARY), 3) << err;
    EXPECT_NE(err.find("hall.hdr"), std::string::npos) << err;
    EXPECT_GT(litShare(), 0.1);
}

}  // namespace
