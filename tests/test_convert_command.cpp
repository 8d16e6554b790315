// `spheremap convert` through the real binary: outputs, the summary line, determinism, and
// one clear line (exit status 2) for each bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "convert_inputs.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

class ConvertCommand : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() /
              ("spheremap-convert-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    struct Result {
        int status;
        std::vector<std::string> out, err;
    };
    Result convert(const std::string& args)
    {
        const BinaryRun r = runBinary("convert " + args, dir);
        return {r.status, r.outLines(), r.errLines()};
    }
    std::string at(const std::string& name) const { return (dir / name).string(); }

    fs::path dir;
};

// A sky over ground with a sun 10^4 times brighter, and the values an HDR file may hold.
FloatImage sunnyPanorama(int width)
{
    return equirectOf(
        [](glm::vec3 d) {
            if (d.z > 0.9995f) return glm::vec3(10000.0f);
            return d.y > 0 ? glm::vec3(0.4f, 0.6f, 1.0f) : glm::vec3(0.3f, 0.25f, 0.2f);
        },
        width);
}

TEST_F(ConvertCommand, HdrPanoramaToBothLayers)
{
    writeFloatImage(at("hall.hdr"), sunnyPanorama(256));
    const Result r = convert(at("hall.hdr") + " --size 64 --output " + at("out"));
    ASSERT_EQ(r.status, 0) << (r.err.empty() ? "" : r.err[0]);
    ASSERT_EQ(r.out.size(), 1u);
    EXPECT_NE(r.out[0].find("equirectangular 256x128 HDR"), std::string::npos) << r.out[0];
    EXPECT_NE(r.out[0].find("EV (auto)"), std::string::npos) << r.out[0];
    const Image sharp = decodeImageFile(at("out/hall.png")), rough = decodeImageFile(at("out/hall-blurred.png"));
    ASSERT_EQ(sharp.width, 64);
    ASSERT_EQ(rough.width, 64);
    // The centre shows the sun: a highlight in both layers. The sky beside it in the sharp
    // layer is not flooded white.
    EXPECT_GT(sharp.pixel(32, 32)[2], 250);
    EXPECT_GT(rough.pixel(32, 32)[0], 200);
    EXPECT_LT(sharp.pixel(32, 48)[0], 250);
    // Deterministic: the same bytes twice.
    const std::string first = readFile(at("out/hall.png")) + readFile(at("out/hall-blurred.png"));
    ASSERT_EQ(convert(at("hall.hdr") + " --size 64 --output " + at("out")).status, 0);
    EXPECT_EQ(first, readFile(at("out/hall.png")) + readFile(at("out/hall-blurred.png")));
}

TEST_F(ConvertCommand, FixedExposureAndFaces)
{
    for (int f = 0; f < 6; ++f)
        writeFloatImage(at(std::string("room_") + kFaceNames[std::size_t(f)] + ".exr"), faceOf(directionColour, f, 32));
    const Result r = convert("'" + at("room_{face}.exr") + "' --size 32 --exposure 1.5 --output " + at("room.png"));
    ASSERT_EQ(r.status, 0) << (r.err.empty() ? "" : r.err[0]);
    EXPECT_NE(r.out[0].find("six cube faces"), std::string::npos) << r.out[0];
    EXPECT_NE(r.out[0].find("+1.50 EV"), std::string::npos) << r.out[0];
    EXPECT_TRUE(fs::exists(at("room-blurred.png")));
}

TEST_F(ConvertCommand, WrongShapeSaysWhatIsUnderstood)
{
    writeFloatImage(at("wide.hdr"), blankImage(300, 100));
    const Result r = convert(at("wide.hdr") + " --output " + at("out"));
    EXPECT_EQ(r.status, 2);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("wide.hdr"), std::string::npos) << r.err[0];
    EXPECT_NE(r.err[0].find("2:1"), std::string::npos) << r.err[0];
    EXPECT_NE(r.err[0].find("4:3"), std::string::npos) << r.err[0];
}

TEST_F(ConvertCommand, MissingFaceIsNamed)
{
    for (int f = 0; f < 5; ++f) writeFloatImage(at(std::string("c_") + kFaceNames[std::size_t(f)] + ".hdr"), blankImage(8, 8));
    const Result r = convert("'" + at("c_{face}.hdr") + "' --output " + at("out"));
    EXPECT_EQ(r.status, 2);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("c_nz.hdr"), std::string::npos) << r.err[0];
    EXPECT_NE(r.err[0].find("missing cube face"), std::string::npos) << r.err[0];
}

TEST_F(ConvertCommand, UnreadableAndHugeFilesAreRefused)
{
    std::ofstream(at("junk.hdr"), std::ios::binary) << "not an image at all";
    // A Radiance header claiming 60000 x 60000 and no pixels: refused from the header.
    std::ofstream(at("huge.hdr"), std::ios::binary) << "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 60000 +X 60000\n";
    for (const char* name : {"junk.hdr", "huge.hdr", "absent.hdr"}) {
        const Result r = convert(at(name) + " --output " + at("out"));
        EXPECT_EQ(r.status, 2) << name;
        ASSERT_EQ(r.err.size(), 1u) << name;
        EXPECT_NE(r.err[0].find(name), std::string::npos) << r.err[0];
    }
}

TEST_F(ConvertCommand, BallCircleOutsideThePhoto)
{
    writeFloatImage(at("ball.exr"), blankImage(100, 80));
    const Result r = convert(at("ball.exr") + " --ball 30,40,45 --output " + at("out"));
    EXPECT_EQ(r.status, 2);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("outside"), std::string::npos) << r.err[0];
    EXPECT_EQ(convert(at("ball.exr") + " --ball 50,40,39 --size 32 --output " + at("out")).status, 0);
}

TEST_F(ConvertCommand, BallDistanceInsideTheBallIsRefused)
{
    writeFloatImage(at("ball.exr"), blankImage(64, 64));
    const Result r = convert(at("ball.exr") + " --ball-distance 0.5 --output " + at("out"));
    EXPECT_EQ(r.status, 2);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("--ball-distance"), std::string::npos) << r.err[0];
    EXPECT_EQ(convert(at("ball.exr") + " --ball-distance 20 --size 32 --output " + at("out")).status, 0);
}

TEST_F(ConvertCommand, NonFiniteAndNegativeValuesAreCounted)
{
    FloatImage image = sunnyPanorama(64);
    image.rgb[0] = std::nanf("");
    image.rgb[30] = -2.0f;
    image.rgb[60] = INFINITY;
    writeFloatImage(at("bad.exr"), image);
    const Result r = convert(at("bad.exr") + " --size 32 --output " + at("out"));
    EXPECT_EQ(r.status, 0);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("bad.exr: 3 pixels were NaN, infinite or negative"), std::string::npos) << r.err[0];
}

}  // namespace

// `spheremap bake --test-panorama`: the generated HDR panorama the bench and the README
// pictures convert, as a 2:1 float image with its 10^4 sun, and a quarter-size preview.
TEST_F(ConvertCommand, TestPanoramaForTheReadmePictures)
{
    const auto bake = [&](const std::string& file) {
        const std::string command = std::string(SPHEREMAP_BINARY) + " bake --test-panorama " + at(file) + " >/dev/null";
        const int status = std::system(command.c_str());
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    };
    ASSERT_EQ(bake("street.hdr"), 0);
    const FloatImage panorama = loadFloatImage(at("street.hdr"));
    ASSERT_EQ(panorama.width, 2048);
    ASSERT_EQ(panorama.height, 1024);
    EXPECT_TRUE(panorama.hdr);
    float brightest = 0;
    for (float v : panorama.rgb) brightest = std::max(brightest, v);
    EXPECT_GT(brightest, 1000.0f);  // the sun, not clamped
    ASSERT_EQ(bake("street.png"), 0);
    const Image preview = decodeImageFile(at("street.png"));
    EXPECT_EQ(preview.width, 512);
    EXPECT_EQ(preview.height, 256);
    EXPECT_GT(preview.pixel(256, 200)[2], preview.pixel(256, 200)[0]);  // sky above: blue
    // The same panorama, converted, is what the README shows: converting it works.
    const Result r = convert(at("street.hdr") + " --size 32 --output " + at("out"));
    EXPECT_EQ(r.status, 0) << (r.err.empty() ? "" : r.err[0]);
}
