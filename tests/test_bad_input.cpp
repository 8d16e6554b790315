// Bad input through the real binary: each case prints one clear line naming the file or
// key, and the picture falls back to something built in, never black.
#include <fstream>
#include <map>

#include "decoder.hpp"
#include "headless.hpp"
#include "usage_error.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using namespace spheremap::testing;

namespace {

namespace fs = std::filesystem;

using Result = BinaryRun;

void spit(const fs::path& path, const std::string& text)
{
    std::ofstream(path, std::ios::binary) << text;
}

class BadInput : public ::testing::Test {
protected:
    void SetUp() override
    {
        Headless probe("surfaceless", {8, 8});
        SPHEREMAP_REQUIRE(probe);
        dir = fs::temp_directory_path() / ("spheremap-bad-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }

    Result render(const std::string& args, const std::string& size = "160x120")
    {
        return runBinary("render --display surfaceless --size " + size + " --assets " + SPHEREMAP_SOURCE_ASSETS +
                             " --output " + (dir / "frame.png").string() + " " + args,
                         dir);
    }

    // The object shows: a good share of pixels is well above the dark background.
    void expectPicture() const
    {
        const Image picture = loadImage(dir / "frame.png");
        long lit = 0;
        for (int y = 0; y < picture.height; ++y)
            for (int x = 0; x < picture.width; ++x)
                lit += picture.pixel(x, y)[0] + picture.pixel(x, y)[1] + picture.pixel(x, y)[2] > 120;
        EXPECT_GT(double(lit) / (picture.width * picture.height), 0.1) << "the picture is (nearly) black";
    }

    // Exactly one line on stderr, mentioning every word given.
    static void expectOneLine(const Result& r, std::initializer_list<std::string> words)
    {
        const auto lines = r.errLines();
        ASSERT_EQ(lines.size(), 1u) << r.err;
        for (const auto& word : words) EXPECT_NE(lines[0].find(word), std::string::npos) << lines[0] << " lacks " << word;
    }

    fs::path dir;
};

// A config with one environment whose image is `image` (relative to the config).
std::string environmentConfig(const std::string& image) { return "[[environments]]\nname = \"mine\"\nimage = \"" + image + "\"\n"; }

}  // namespace

TEST_F(BadInput, MissingEnvironmentFile)
{
    spit(dir / "config.toml", environmentConfig("missing.png"));
    const Result r = render("--config " + (dir / "config.toml").string() + " --strict");
    EXPECT_EQ(r.status, 3);  // --strict: fell back
    expectOneLine(r, {"missing.png", "no such file", "built-in"});
    expectPicture();
}

TEST_F(BadInput, TruncatedPng)
{
    const std::string whole = readFile(fs::path(SPHEREMAP_SOURCE_ASSETS) / "lights.png");
    ASSERT_GT(whole.size(), 4000u);
    spit(dir / "truncated.png", whole.substr(0, 3000));
    spit(dir / "config.toml", environmentConfig("truncated.png"));
    const Result r = render("--config " + (dir / "config.toml").string());
    EXPECT_EQ(r.status, 0);
    expectOneLine(r, {"truncated.png", "built-in"});
    expectPicture();
}

TEST_F(BadInput, ZeroSizeImage)
{
    // A PNG signature and an IHDR chunk claiming 0x0 pixels.
    static const char bytes[] = "\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\0\0\0\0\0\x08\x06\0\0\0\0\0\0\0\0\0\0\0\0IEND\xae\x42\x60\x82";
    const std::string png(bytes, sizeof bytes - 1);
    spit(dir / "empty.png", png);
    spit(dir / "config.toml", environmentConfig("empty.png"));
    const Result r = render("--config " + (dir / "config.toml").string());
    expectOneLine(r, {"empty.png", "built-in"});
    expectPicture();
}

TEST_F(BadInput, ObjWithOutOfRangeIndices)
{
    spit(dir / "broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n");
    const Result r = render("--mesh " + (dir / "broken.obj").string());
    EXPECT_EQ(r.status, 0);
    expectOneLine(r, {"broken.obj", "torus knot"});
    expectPicture();
}

TEST_F(BadInput, GltfWithoutNormalsGetsComputedNormals)
{
    // A tetrahedron: positions and indices only, in an embedded base64 buffer.
    const float positions[] = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
    const unsigned short indices[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};  // counter-clockwise from outside
    std::string bytes(reinterpret_cast<const char*>(positions), sizeof positions);
    bytes.append(reinterpret_cast<const char*>(indices), sizeof indices);
    static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string base64;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const unsigned n = (unsigned char)bytes[i] << 16 | (i + 1 < bytes.size() ? (unsigned char)bytes[i + 1] << 8 : 0) |
                           (i + 2 < bytes.size() ? (unsigned char)bytes[i + 2] : 0);
        base64 += alphabet[n >> 18 & 63];
        base64 += alphabet[n >> 12 & 63];
        base64 += i + 1 < bytes.size() ? alphabet[n >> 6 & 63] : '=';
        base64 += i + 2 < bytes.size() ? alphabet[n & 63] : '=';
    }
    std::ostringstream gltf;
    gltf << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
         << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
         << R"("buffers":[{"byteLength":)" << bytes.size() << R"(,"uri":"data:application/octet-stream;base64,)" << base64 << R"("}],)"
         << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24}],)"
         << R"("accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,-1],"max":[1,1,1]},)"
         << R"({"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}]})";
    spit(dir / "tetra.gltf", gltf.str());
    const Result r = render("--mesh " + (dir / "tetra.gltf").string() + " --strict");
    EXPECT_EQ(r.status, 0) << r.err;  // no normals is valid glTF: computed, no fallback
    EXPECT_TRUE(r.errLines().empty()) << r.err;
    expectPicture();
}

TEST_F(BadInput, WrongTomlType)
{
    spit(dir / "config.toml", "[scene]\nmesh = \"sphere\"\nrotation_speed = \"fast\"\n");
    const Result r = render("--config " + (dir / "config.toml").string());
    EXPECT_EQ(r.status, 0);
    expectOneLine(r, {"config.toml:3", "scene.rotation_speed", "expected a number", "using its default"});
    expectPicture();
}

TEST_F(BadInput, BadFlagsAreRefusedInOneLine)
{
    const Result size = render("", "0x0");
    EXPECT_EQ(size.status, 2);
    expectOneLine(size, {"--size", "WIDTHxHEIGHT"});
    const Result environment = render("--environment nowhere");
    EXPECT_EQ(environment.status, 2);
    expectOneLine(environment, {"--environment", "nowhere", "lights"});
    const Result script = render("--script 5:Explode");
    EXPECT_EQ(script.status, 2);
    expectOneLine(script, {"5:Explode", "NextEnvironment"});
    const Result fps = render("--fps nan");
    EXPECT_EQ(fps.status, 2);
    expectOneLine(fps, {"--fps", "expected a number from 1"});
    for (const char* seconds : {"nan", "-5", "1e300", "0"}) {
        const Result r = render(std::string("--seconds ") + seconds);
        EXPECT_EQ(r.status, 2) << seconds;
        expectOneLine(r, {"--seconds", seconds, "at most 86400"});
    }
    const Result huge = render("", "16384x16384");
    EXPECT_EQ(huge.status, 2);
    expectOneLine(huge, {"--size", "16384x16384", "8192"});
    // The display's words are the schema's, as the settings file's display key is checked.
    const Result display = runBinary("render --display wayland --output " + (dir / "frame.png").string(), dir);
    EXPECT_EQ(display.status, 2);
    expectOneLine(display, {"--display", "wayland", "auto, kms, surfaceless or osmesa"});
}

// The parser's mistakes in our words, naming what was typed (CLI11 said "The following
// arguments were not expected: red --colour", "Value many not in range 1 to 10000000").
TEST_F(BadInput, CommandLineMistakesNameWhatWasTyped)
{
    const std::string help = " (spheremap --help lists the commands and options)";
    const std::map<std::string, std::string> said = {
        {"render --colour red", "spheremap: --colour: no such option for spheremap render" + help},
        {"render --frames many", "spheremap: --frames many: expected a number from 1 to 10000000" + help},
        {"render --frames", "spheremap: --frames: expected a value after it" + help},
        {"frobnicate", "spheremap: frobnicate: no such command" + help},
        {"run extra words", "spheremap: extra: spheremap run takes no such argument" + help},
        {"convert", "spheremap: spheremap convert needs inputs" + help},
    };
    for (const auto& [args, line] : said) {
        const Result r = runBinary(args, dir);
        EXPECT_EQ(r.status, 2) << args;
        EXPECT_EQ(r.errLines(), std::vector<std::string>{line}) << args;
    }
}

// CLI11's range message as each Debian's CLI11 words it: 2.3 (Debian 12) and 2.4 (Debian 13).
TEST(UsageErrorText, RangesInEitherCli11sWords)
{
    for (const char* range : {"1 to 10000000", "[1 - 10000000]"}) {
        const CLI::ValidationError error("--frames", std::string("Value many not in range ") + range);
        EXPECT_EQ(usageErrorText(error, {"render", "--frames", "many"}, "render"),
                  "--frames many: expected a number from 1 to 10000000")
            << range;
    }
}

// render with the kiosk display is refused at once, card or no card (it used to wait for
// one without end on a machine that has none: the timeout ends it then).
TEST_F(BadInput, RenderOnTheKioskDisplayIsRefusedAtOnce)
{
    const Result r = runProgram("timeout", "20 " SPHEREMAP_BINARY " render --display kms --output " + (dir / "frame.png").string(), dir);
    EXPECT_EQ(r.status, 2);
    expectOneLine(r, {"render", "--display kms", "surfaceless"});
    EXPECT_FALSE(fs::exists(dir / "frame.png"));
}

// A full disk: the frame is not written, and render says so in one line and fails (it
// used to exit 0 and leave a truncated PNG). A tmpfs of one 4 KB page, in a mount namespace
// of the test's own, is the full disk; where no namespace may mount one (a build root's
// chroot), a file-size limit of 4 KB is: the same failed write, as EFBIG.
TEST_F(BadInput, AFullDiskIsAnErrorAndLeavesNoFile)
{
    const fs::path full = dir / "full";
    fs::create_directories(full);
    const auto inTmpfs = [&](const std::string& command) {
        return runProgram("unshare", "--map-root-user --mount sh -c 'mount -t tmpfs -o size=4k tmpfs " + full.string() +
                                         " || exit 99; exec " + command + "' 2>/dev/null", dir);
    };
    const bool tmpfs = inTmpfs("true").status == 0;
    const auto inFullDisk = [&](const std::string& command) {
        if (tmpfs) return inTmpfs(command);
        // SIGXFSZ ignored (and so across exec): the write past the limit fails instead.
        return runProgram("sh", "-c 'trap \"\" XFSZ; ulimit -f 8; exec " + command + "'", dir);
    };
    const Result r = inFullDisk(std::string(SPHEREMAP_BINARY) + " render --strict --display surfaceless --size 640x480 --assets " +
                                SPHEREMAP_SOURCE_ASSETS + " --output " + (full / "frame.png").string());
    EXPECT_EQ(r.status, 2) << r.err;
    expectOneLine(r, {(full / "frame.png").string(), tmpfs ? "No space left on device" : "File too large"});
    const Result listing = inFullDisk("ls -A " + full.string());
    EXPECT_EQ(listing.out, "") << "left in the full disk";
}

// Every {frame} in the output name is the frame's number.
TEST_F(BadInput, EveryFrameMarkInTheOutputNameIsReplaced)
{
    const Result r = runBinary("render --display surfaceless --size 32x24 --frames 2 --assets " SPHEREMAP_SOURCE_ASSETS
                               " --output " + (dir / "f{frame}-{frame}.png").string(), dir);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / "f0-0.png"));
    EXPECT_TRUE(fs::exists(dir / "f1-1.png"));
}

// The parser's own errors (unknown flag, a value that is not a number, a missing value)
// are in our style too: one line, "spheremap: ", a pointer to --help, status 2.
TEST_F(BadInput, CommandLineMistakesAreOneLineWithStatusTwo)
{
    for (const char* args : {"--colour red", "--frames many", "--frames", "--frames 0", "--frame -1"}) {
        const Result r = render(args);
        EXPECT_EQ(r.status, 2) << args;
        expectOneLine(r, {"spheremap: ", "--help"});
        EXPECT_EQ(r.err.rfind("spheremap: ", 0), 0u) << r.err;
    }
    const Result help = render("--help");
    EXPECT_EQ(help.status, 0);
    EXPECT_NE(help.out.find("--seconds"), std::string::npos);
}

// The settings file's start environment beyond the list: one line, the first one shown.
TEST_F(BadInput, StartEnvironmentBeyondTheListIsReported)
{
    spit(dir / "config.toml", "[scene]\nmesh = \"sphere\"\nenvironment = 1000\n");
    const Result r = render("--config " + (dir / "config.toml").string());
    EXPECT_EQ(r.status, 0);
    expectOneLine(r, {"scene.environment = 1000", "4 environments", "starting with 0"});
    expectPicture();
    EXPECT_EQ(render("--strict --config " + (dir / "config.toml").string()).status, 3);
}
