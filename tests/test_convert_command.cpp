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

// An --output that names another kind of picture is refused, not made a folder of that name;
// a missing input says so without pointing at settings there are none of.
TEST_F(ConvertCommand, OutputAndMissingInputSayWhatToDo)
{
    writeFloatImage(at("sky.exr"), sunnyPanorama(128));
    const Result jpeg = convert(at("sky.exr") + " --output " + at("maps/out.jpg"));
    EXPECT_EQ(jpeg.status, 2);
    ASSERT_EQ(jpeg.err.size(), 1u);
    EXPECT_NE(jpeg.err[0].find("--output " + at("maps/out.jpg") + ": the maps are PNG files; name a .png or a folder"),
              std::string::npos) << jpeg.err[0];
    EXPECT_FALSE(fs::exists(at("maps/out.jpg")));
    const Result missing = convert(at("nothere.png") + " --output " + at("out"));
    EXPECT_EQ(missing.status, 2);
    ASSERT_EQ(missing.err.size(), 1u);
    EXPECT_NE(missing.err[0].find(at("nothere.png") + ": no such file (check the path)"), std::string::npos) << missing.err[0];
    EXPECT_EQ(missing.err[0].find("settings"), std::string::npos) << missing.err[0];
}

TEST_F(ConvertCommand, BallCircleOutsideThePhoto)
{
    writeFloatImage(at("ball.exr"), filled(blankImage(100, 80), 0.5f));
    const Result r = convert(at("ball.exr") + " --ball 30,40,45 --output " + at("out"));
    EXPECT_EQ(r.status, 2);
    ASSERT_EQ(r.err.size(), 1u);
    EXPECT_NE(r.err[0].find("outside"), std::string::npos) << r.err[0];
    EXPECT_EQ(convert(at("ball.exr") + " --ball 50,40,39 --size 32 --output " + at("out")).status, 0);
}

TEST_F(ConvertCommand, BallDistanceInsideTheBallIsRefused)
{
    writeFloatImage(at("ball.exr"), filled(blankImage(64, 64), 0.5f));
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

// A 'sun' of 3e38 (finite, near the float's largest) in an EXR: a white highlight in a
// sky that keeps its colour, at an exposure in --exposure's range; no line on stderr.
TEST_F(ConvertCommand, FiniteExtremesAreAHighlightNotBlack)
{
    writeFloatImage(at("sun.exr"), equirectOf(
                                       [](glm::vec3 d) {
                                           if (d.z > 0.999f) return glm::vec3(3e38f);
                                           return d.y > 0 ? glm::vec3(0.4f, 0.6f, 1.0f) : glm::vec3(0.3f, 0.25f, 0.2f);
                                       },
                                       256));
    const Result r = convert(at("sun.exr") + " --size 64 --output " + at("out"));
    ASSERT_EQ(r.status, 0) << (r.err.empty() ? "" : r.err[0]);
    EXPECT_TRUE(r.err.empty()) << r.err[0];
    ASSERT_EQ(r.out.size(), 1u);
    const auto exposure = r.out[0].find("exposure ");
    ASSERT_NE(exposure, std::string::npos) << r.out[0];
    const double ev = std::strtod(r.out[0].c_str() + exposure + 9, nullptr);
    EXPECT_TRUE(std::isfinite(ev) && ev >= -30.0 && ev <= 30.0) << r.out[0];
    const Image sharp = decodeImageFile(at("out/sun.png"));
    EXPECT_EQ(sharp.pixel(32, 32)[0], 255);  // the sun
    EXPECT_GT(sharp.pixel(32, 56)[2], 60);   // the sky (rows bottom-up), not black
    EXPECT_GT(sharp.pixel(32, 56)[2], sharp.pixel(32, 56)[0]);
}

// A map that carries nothing is one line naming the file (exit status 2), not black maps:
// every pixel NaN or infinite, every pixel 0, or 0 once its NaN are set to 0; six faces
// are black only when all six are.
TEST_F(ConvertCommand, MapsThatCarryNothingAreOneLine)
{
    FloatImage mixed = filled(blankImage(64, 32), std::nanf(""));
    std::fill(mixed.rgb.begin(), mixed.rgb.begin() + 96 * 3, INFINITY);
    writeFloatImage(at("nan.exr"), mixed);
    writeFloatImage(at("black.exr"), blankImage(64, 32));
    FloatImage holes = blankImage(64, 32);
    holes.rgb[0] = holes.rgb[7] = std::nanf("");
    writeFloatImage(at("holes.exr"), holes);
    Image blackPng(64, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) blackPng.pixel(x, y)[0] = blackPng.pixel(x, y)[1] = blackPng.pixel(x, y)[2] = 0, blackPng.pixel(x, y)[3] = 255;
    writeImage(at("black.png"), blackPng);
    for (int f = 0; f < 6; ++f) writeFloatImage(at(std::string("c_") + kFaceNames[std::size_t(f)] + ".exr"), blankImage(8, 8));
    const std::vector<std::pair<std::string, std::string>> cases{
        {at("nan.exr"), "nan.exr: every pixel is NaN, infinite or negative"},
        {at("black.exr"), "black.exr: the picture is black everywhere"},
        {at("holes.exr"), "holes.exr: the picture is black everywhere once its 2 NaN, infinite or negative pixels are set to 0"},
        {at("black.png"), "black.png: the picture is black everywhere"},
        {"'" + at("c_{face}.exr") + "'", "c_{face}.exr: all six faces are black everywhere"},
    };
    for (const auto& [input, line] : cases) {
        const Result r = convert(input + " --size 32 --output " + at("out"));
        EXPECT_EQ(r.status, 2) << input;
        ASSERT_EQ(r.err.size(), 1u) << input;
        EXPECT_NE(r.err[0].find(line), std::string::npos) << r.err[0];
        EXPECT_TRUE(r.out.empty()) << input;
    }
    // One black face of six is a world (a dark floor).
    writeFloatImage(at("c_px.exr"), filled(blankImage(8, 8), 0.5f));
    EXPECT_EQ(convert("'" + at("c_{face}.exr") + "' --size 32 --output " + at("out")).status, 0);
}

// A layout asked for must fit the picture's shape (the same rule, and the same pixel or
// two of rounding, as the layout found from the shape): one line naming the file, its
// size, the layout asked for, the shape it needs and the layout that fits.
TEST_F(ConvertCommand, NamedLayoutMustFitThePicture)
{
    writeFloatImage(at("sky.exr"), sunnyPanorama(128));                                          // 128x64
    writeFloatImage(at("cross.exr"), layoutOf(directionColour, PanoramaLayout::CrossHorizontal, 16));  // 64x48
    writeFloatImage(at("odd.exr"), blankImage(96, 40));
    struct Case {
        std::string file, layout, size, needs, fits;
    };
    const std::vector<Case> cases{
        {"sky.exr", "cross", "128x64", "needs 4:3 or 3:4", "fits equirectangular 2:1 (--layout equirect or auto)"},
        {"sky.exr", "strip", "128x64", "needs 6:1 or 1:6", "fits equirectangular 2:1"},
        {"sky.exr", "ball", "128x64", "needs 1:1", "fits equirectangular 2:1"},
        {"cross.exr", "strip", "64x48", "needs 6:1 or 1:6", "fits cube cross 4:3 (--layout cross or auto)"},
        {"cross.exr", "equirect", "64x48", "needs 2:1", "fits cube cross 4:3"},
        {"odd.exr", "cross", "96x40", "needs 4:3 or 3:4", "fits no layout"},
    };
    for (const Case& c : cases) {
        const Result r = convert(at(c.file) + " --layout " + c.layout + " --size 32 --output " + at("out"));
        EXPECT_EQ(r.status, 2) << c.file << " --layout " << c.layout;
        ASSERT_EQ(r.err.size(), 1u) << c.file << " --layout " << c.layout;
        for (const std::string& part : {c.file + ": " + c.size, "--layout " + c.layout, c.needs, c.fits})
            EXPECT_NE(r.err[0].find(part), std::string::npos) << part << " in: " << r.err[0];
        EXPECT_TRUE(r.out.empty()) << r.out[0];
    }
    // --ball is a mirror ball's circle: it does not go with another layout.
    const Result ball = convert(at("sky.exr") + " --layout equirect --ball 64,32,30 --size 32 --output " + at("out"));
    EXPECT_EQ(ball.status, 2);
    ASSERT_EQ(ball.err.size(), 1u);
    EXPECT_NE(ball.err[0].find("--ball"), std::string::npos) << ball.err[0];
    // What fits is converted as asked, a pixel of rounding included (a 6:1 strip 33 high
    // and a column short, as a resize rounds it).
    const Result cross = convert(at("cross.exr") + " --layout cross --size 32 --output " + at("out"));
    ASSERT_EQ(cross.status, 0) << (cross.err.empty() ? "" : cross.err[0]);
    EXPECT_NE(cross.out[0].find("cube cross 4:3 64x48"), std::string::npos) << cross.out[0];
    writeFloatImage(at("strip.exr"), layoutOfSize(directionColour, PanoramaLayout::StripHorizontal, 197, 33));
    for (const char* layout : {"strip", "auto"}) {
        const Result strip = convert(at("strip.exr") + " --layout " + layout + " --size 32 --output " + at("out"));
        ASSERT_EQ(strip.status, 0) << (strip.err.empty() ? "" : strip.err[0]);
        EXPECT_NE(strip.out[0].find("cube strip 6:1 197x33"), std::string::npos) << strip.out[0];
    }
}

// --size stops at what the show can use: its decoder reduces every map to 4096 pixels on
// the longer side, so a larger one is only slower (8192: ~56 s and 2.2 GB here) for nothing.
TEST_F(ConvertCommand, SizeIsWhatTheShowCanUse)
{
    writeFloatImage(at("sky.exr"), sunnyPanorama(64));
    for (const char* size : {"4097", "100000", "8"}) {
        const Result r = convert(at("sky.exr") + " --size " + size + " --output " + at("out"));
        EXPECT_EQ(r.status, 2) << size;
        ASSERT_EQ(r.err.size(), 1u) << size;
        EXPECT_NE(r.err[0].find(std::string("--size ") + size + ": expected 16 to 4096"), std::string::npos) << r.err[0];
        EXPECT_FALSE(fs::exists(at("out/sky.png"))) << size;
    }
    EXPECT_EQ(convert(at("sky.exr") + " --size 16 --output " + at("out")).status, 0);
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
