// The child decoder: the real binary as the child, decoding for real, and spheremap-faulty
// (the program with the test faults, decoder_misbehaviour.hpp) misbehaving on request
// (crash, CPU spin, sleep past the wall clock, flood of output). Each ends in one
// InputError naming the file, and the process that asked survives; through the binary,
// the show goes on with the built-in picture. The product binary acts out no fault.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "background_job.hpp"
#include "decoder.hpp"
#include "decoder_misbehaviour.hpp"
#include "decoder_server.hpp"
#include "headless.hpp"
#include "run_binary.hpp"

using namespace spheremap;
using spheremap::testing::DecoderFault;
using spheremap::testing::ScopedDecoderFault;

namespace {

namespace fs = std::filesystem;

class ChildDecoder : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap-decoder-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                                           "-" + std::to_string(getpid()));  // two suites at once (CI) never share it
        fs::remove_all(dir);
        fs::create_directories(dir);
        setenv("SPHEREMAP_CACHE", "off", 1);
        spheremap::testing::useTestDecoderFaults();  // this process asks for $SPHEREMAP_DECODER_TEST's fault
        Image image(6, 4);
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 6; ++x) {
                std::uint8_t* p = image.pixel(x, y);
                p[0] = std::uint8_t(40 * x), p[1] = std::uint8_t(60 * y), p[2] = 7, p[3] = 255;
            }
        picture = dir / "map.png";
        writeImage(picture, image);
        std::ofstream(dir / "tetra.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    }
    void TearDown() override
    {
        unsetenv("SPHEREMAP_CACHE");
        fs::remove_all(dir);
    }

    // The error a child told to act out `fault` ends in, and how long the parent waited for it.
    std::string failureOf(DecoderFault fault, const DecoderLimits& limits, double& seconds)
    {
        const ScopedDecoderFault asked(fault);
        const auto start = std::chrono::steady_clock::now();
        std::string what = "(no error)";
        try {
            decodeImageInChild(SPHEREMAP_FAULTY_BINARY, picture, limits);
        } catch (const InputError& e) {
            what = e.what();
        }
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        EXPECT_NE(what.find(picture.string()), std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
        return what;
    }

    fs::path dir, picture;
};

}  // namespace

TEST_F(ChildDecoder, DecodesTheSamePixelsAsThisProcess)
{
    const Image here = decodeImageFile(picture);
    const Image there = decodeImageInChild(SPHEREMAP_BINARY, picture, DecoderLimits{});
    ASSERT_EQ(there.width, 6);
    ASSERT_EQ(there.height, 4);
    EXPECT_TRUE(here.rgba == there.rgba);
}

TEST_F(ChildDecoder, DecodesTheSameMeshAsThisProcess)
{
    const Mesh here = makeNamedMesh((dir / "tetra.obj").string());
    const Mesh there = decodeMeshInChild(SPHEREMAP_BINARY, dir / "tetra.obj", DecoderLimits{});
    ASSERT_EQ(there.vertices.size(), here.vertices.size());
    ASSERT_EQ(there.indices, here.indices);
    EXPECT_EQ(there.closed, here.closed);
    for (std::size_t i = 0; i < here.vertices.size(); ++i) EXPECT_EQ(there.vertices[i].position, here.vertices[i].position);
}

#ifndef SPHEREMAP_SANITIZE  // the sanitizers reserve terabytes: the child has no address-space limit there
// The child's memory limit counts what the decoding maps, beyond its libraries (the image
// module's alone are ~0.4 GB): a tetrahedron decodes in 16 MB, a 300k-triangle grid does
// not, and says so in one line naming the file and the limit.
TEST_F(ChildDecoder, TheMemoryLimitCountsTheDecodingNotTheLibraries)
{
    DecoderLimits tight;
    tight.addressSpaceBytes = std::uint64_t(16) << 20;
    EXPECT_EQ(decodeMeshInChild(SPHEREMAP_BINARY, dir / "tetra.obj", tight).indices.size(), 12u);
    {
        std::ofstream grid(dir / "grid.obj");
        constexpr int side = 400;
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x) grid << "v " << x << " " << y << " " << (x * y % 7) << "\n";
        for (int y = 0; y + 1 < side; ++y)
            for (int x = 0; x + 1 < side; ++x) {
                const int a = y * side + x + 1;
                grid << "f " << a << " " << a + 1 << " " << a + side << "\nf " << a + 1 << " " << a + side + 1 << " " << a + side << "\n";
            }
    }
    try {
        decodeMeshInChild(SPHEREMAP_BINARY, dir / "grid.obj", tight);
        FAIL() << "decoded in 16 MB";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find((dir / "grid.obj").string() + ": needs more memory than the decoder may use (16 MB)"),
                  std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_EQ(decodeMeshInChild(SPHEREMAP_BINARY, dir / "grid.obj", DecoderLimits{}).indices.size(), 399u * 399 * 6);
}
#endif

// A model's decoder may use 32 times its file's size, at least 256 MiB, at most half the
// machine's memory.
TEST(MeshDecoderMemory, ScalesWithTheFileWithinTheMachine)
{
    constexpr std::uint64_t MiB = std::uint64_t(1) << 20, GiB = std::uint64_t(1) << 30;
    EXPECT_EQ(meshDecoderMemory(0, 8 * GiB), 256 * MiB);
    EXPECT_EQ(meshDecoderMemory(3 * MiB, 8 * GiB), 256 * MiB);
    EXPECT_EQ(meshDecoderMemory(10 * MiB, 8 * GiB), 320 * MiB);
    EXPECT_EQ(meshDecoderMemory(100 * MiB, 1 * GiB), 512 * MiB);  // a 1 GB board
    EXPECT_EQ(meshDecoderMemory(~std::uint64_t(0), 8 * GiB), 4 * GiB);
    EXPECT_EQ(meshDecoderMemory(10 * MiB, 256 * MiB), 256 * MiB);  // never under the floor
}

// A model decode that a reload abandoned is stopped at once, its child killed, instead of
// finishing for nobody (a burst of reloads left four decoders running, 857 MB).
TEST_F(ChildDecoder, AnAbandonedDecodeStopsItsChild)
{
    std::atomic<bool> abandoned{false};
    std::thread reload([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        abandoned = true;
    });
    const auto start = std::chrono::steady_clock::now();
    std::string what = "(no error)";
    try {
        const ScopedDecoderFault sleeping(DecoderFault::Sleep);
        decodeMeshInChild(SPHEREMAP_FAULTY_BINARY, dir / "tetra.obj", DecoderLimits{}, &abandoned);
    } catch (const InputError& e) {
        what = e.what();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    reload.join();
    EXPECT_NE(what.find("tetra.obj: no longer wanted"), std::string::npos) << what;
    EXPECT_LT(seconds, 10.0) << "the sleeping child was waited for (its window is 30 s)";
    // Its owner gone, a background job's work sees the flag.
    std::atomic<bool> seen{false};
    {
        using Work = std::function<int(const std::atomic<bool>&)>;
        BackgroundJob<int> job(Work([&](const std::atomic<bool>& gone) {
            while (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(5));
            seen = true;
            return 0;
        }));
    }
    for (int i = 0; i < 400 && !seen; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_TRUE(seen);
}

TEST_F(ChildDecoder, ABadFileIsTheDecodersOwnOneLine)
{
    std::ofstream(dir / "notes.png") << "not an image\n";
    try {
        decodeImageInChild(SPHEREMAP_BINARY, dir / "notes.png", DecoderLimits{});
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find((dir / "notes.png").string()), std::string::npos) << e.what();
    }
}

TEST_F(ChildDecoder, ACrashIsOneLine)
{
    double seconds = 0;
    const std::string what = failureOf(DecoderFault::Crash, DecoderLimits{}, seconds);
    EXPECT_NE(what.find("crashed (SEGV"), std::string::npos) << what;
}

TEST_F(ChildDecoder, ACpuSpinIsStoppedByItsCpuLimit)
{
    DecoderLimits limits;
    limits.cpuSeconds = 1;
    limits.wallSeconds = 20;
    double seconds = 0;
    const std::string what = failureOf(DecoderFault::Spin, limits, seconds);
    EXPECT_NE(what.find("more than 1 s of CPU"), std::string::npos) << what;
    EXPECT_LT(seconds, 15);
}

// The limit is the decoding's: loading the libraries first (here 2.5 s of CPU, as the image
// module takes in an emulated board on a loaded host) does not count against it.
TEST_F(ChildDecoder, TheCpuLimitCountsTheDecodingNotTheLibrariesLoading)
{
    DecoderLimits limits;
    limits.cpuSeconds = 2;
    const ScopedDecoderFault slowStart(DecoderFault::SlowStart);
    const Image image = decodeImageInChild(SPHEREMAP_FAULTY_BINARY, picture, limits);
    EXPECT_TRUE(image.rgba == decodeImageFile(picture).rgba);
}

TEST_F(ChildDecoder, ASleepIsStoppedAtTheWallClockLimit)
{
    DecoderLimits limits;
    limits.wallSeconds = 1;
    double seconds = 0;
    const std::string what = failureOf(DecoderFault::Sleep, limits, seconds);
    EXPECT_NE(what.find("made no progress for 1 s"), std::string::npos) << what;
    EXPECT_LT(seconds, 5);
}

// A child that keeps working past the window is starved, not hung (a busy machine): it is
// waited for, and its pixels arrive.
TEST_F(ChildDecoder, AWorkingChildIsGivenMoreTimeThanTheWindow)
{
    DecoderLimits limits;
    limits.wallSeconds = 1;  // the child works for 2.5 s
    const ScopedDecoderFault busy(DecoderFault::Busy);
    const auto start = std::chrono::steady_clock::now();
    const Image image = decodeImageInChild(SPHEREMAP_FAULTY_BINARY, picture, limits);
    EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.5);
    EXPECT_TRUE(image.rgba == decodeImageFile(picture).rgba);
}

// ... but not for ever: past its windows a child is stopped, however hard it works.
TEST_F(ChildDecoder, AWorkingChildIsStoppedAfterItsLastWindow)
{
    DecoderLimits limits;
    limits.cpuSeconds = 60;
    limits.wallSeconds = 1;
    limits.wallWindows = 3;
    double seconds = 0;
    const std::string what = failureOf(DecoderFault::Spin, limits, seconds);
    EXPECT_NE(what.find("did not finish within 3 s"), std::string::npos) << what;
    EXPECT_GE(seconds, 2.9);
    EXPECT_LT(seconds, 10);
}

TEST_F(ChildDecoder, AFloodOfOutputIsRefusedAtItsLimit)
{
    DecoderLimits limits;
    limits.maxOutputBytes = 1 << 20;
    double seconds = 0;
    const std::string what = failureOf(DecoderFault::Flood, limits, seconds);
    EXPECT_NE(what.find("larger than its limit"), std::string::npos) << what;
    EXPECT_LT(seconds, 5);
}

// The seccomp filter: the child can neither create a file nor open a socket.
TEST_F(ChildDecoder, TheChildCannotWriteFilesOrUseTheNetwork)
{
    const fs::path target = dir / "escaped.png";
    try {
        const ScopedDecoderFault escape(DecoderFault::Escape);
        decodeImageInChild(SPHEREMAP_FAULTY_BINARY, target, DecoderLimits{});
        FAIL() << "no reply";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), target.string() + ": escape: file Operation not permitted, socket Operation not permitted");
    }
    EXPECT_FALSE(fs::exists(target));
}

// Through the binary: every file's child crashes, and still the object is on screen, each
// file named in one line, and --strict says something fell back.
TEST_F(ChildDecoder, TheShowSurvivesCrashingDecoders)
{
    spheremap::testing::Headless probe("surfaceless", {8, 8});
    SPHEREMAP_REQUIRE(probe);
    const fs::path frame = dir / "frame.ppm";
    const auto r = spheremap::testing::runProgram(SPHEREMAP_FAULTY_BINARY,
                                                  "render --display surfaceless --size 96x72 --assets " +
                                                      std::string(SPHEREMAP_SOURCE_ASSETS) + " --mesh " +
                                                      (dir / "tetra.obj").string() + " --output " + frame.string() + " --strict",
                                                  dir, "SPHEREMAP_DECODER_TEST=crash");
    EXPECT_EQ(r.status, 3) << r.err;
    int lines = 0;
    bool namedMesh = false;
    for (const std::string& line : r.errLines()) {
        ++lines;
        EXPECT_NE(line.find("crashed (SEGV"), std::string::npos) << line;
        namedMesh = namedMesh || line.find("tetra.obj") != std::string::npos;
    }
    EXPECT_GE(lines, 2);  // the mesh and at least one map
    EXPECT_TRUE(namedMesh);
    std::ifstream ppm(frame, std::ios::binary);
    std::string magic;
    int width = 0, height = 0, maxValue = 0;
    ppm >> magic >> width >> height >> maxValue;
    ppm.get();
    ASSERT_EQ(magic, "P6");
    std::vector<unsigned char> rgb(std::size_t(width) * height * 3);
    ppm.read(reinterpret_cast<char*>(rgb.data()), std::streamsize(rgb.size()));
    long lit = 0;
    for (std::size_t i = 0; i < rgb.size(); i += 3) lit += rgb[i] + rgb[i + 1] + rgb[i + 2] > 120;
    EXPECT_GT(double(lit) / (width * height), 0.1) << "the picture is (nearly) black";
}

// The product binary has no faults to act out (issue 20): asked for each one that would end
// the decode, its child decodes as always, and its server starts the child it was to refuse.
// (Busy and slow-start only delay a decode; no_faults_in_product.sh's scan covers them.)
TEST_F(ChildDecoder, TheProductsChildActsOutNoFault)
{
    const Image expected = decodeImageFile(picture);
    DecoderLimits limits;
    limits.cpuSeconds = 5;  // a spin or sleep acted out fails in seconds, not in 30
    limits.wallSeconds = 5;
    for (const DecoderFault fault :
         {DecoderFault::Crash, DecoderFault::Spin, DecoderFault::Sleep, DecoderFault::Flood, DecoderFault::Escape}) {
        const ScopedDecoderFault asked(fault);
        try {
            EXPECT_TRUE(decodeImageInChild(SPHEREMAP_BINARY, picture, limits).rgba == expected.rgba)
                << spheremap::testing::decoderFaultWord(fault);
        } catch (const InputError& e) {
            ADD_FAILURE() << spheremap::testing::decoderFaultWord(fault) << " was acted out: " << e.what();
        }
    }
    const ScopedDecoderFault noFork(DecoderFault::NoFork);
    EXPECT_TRUE(decodeImageInChild(SPHEREMAP_BINARY, picture, limits).rgba == expected.rgba);
    EXPECT_GT(decoderServer().serverPid(), 0) << "the product's server refused to start a child";
}

// ... and the product binary reads no $SPHEREMAP_DECODER_TEST: where spheremap-faulty's
// decoders all crash (TheShowSurvivesCrashingDecoders), its render is whole and silent.
TEST_F(ChildDecoder, TheProductBinaryIgnoresTheFaultVariable)
{
    spheremap::testing::Headless probe("surfaceless", {8, 8});
    SPHEREMAP_REQUIRE(probe);
    const fs::path frame = dir / "frame.ppm";
    const auto r = spheremap::testing::runBinary("render --display surfaceless --size 96x72 --assets " +
                                                     std::string(SPHEREMAP_SOURCE_ASSETS) + " --mesh " +
                                                     (dir / "tetra.obj").string() + " --output " + frame.string() + " --strict",
                                                 dir, "SPHEREMAP_DECODER_TEST=crash SPHEREMAP_CACHE=off");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_TRUE(fs::is_regular_file(frame));
}
