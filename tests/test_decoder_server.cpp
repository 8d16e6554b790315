// The decoder server (app/decode/decoder_server.hpp): one process loads the image module and starts
// every decoder child as a copy of itself, each the show's own child. Through the real
// binary, and spheremap-faulty where a child must sleep or the server refuse
// (decoder_misbehaviour.hpp); test_decoder.cpp's misbehaviours go through it too.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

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

// Processes whose parent is `parent`, by their state letter (Z: a zombie nobody reaped).
std::vector<std::pair<pid_t, char>> childrenOf(pid_t parent)
{
    std::vector<std::pair<pid_t, char>> found;
    for (const auto& entry : fs::directory_iterator("/proc")) {
        const std::string name = entry.path().filename();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        std::ifstream in(entry.path() / "stat");
        std::string line;
        if (!std::getline(in, line) || line.rfind(')') == std::string::npos) continue;
        std::istringstream fields(line.substr(line.rfind(')') + 2));
        char state = '?';
        pid_t ppid = 0;
        fields >> state >> ppid;
        if (ppid == parent) found.emplace_back(std::stoi(name), state);
    }
    return found;
}

std::string mapsOf(pid_t pid)
{
    std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
    return std::string((std::istreambuf_iterator<char>(maps)), std::istreambuf_iterator<char>());
}

// True once `pid` has ended: no such process, or a zombie (dead, waiting for whoever
// inherited it to reap it, which a busy or minimal init may take a while to do).
bool gone(pid_t pid, double seconds)
{
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    const auto alive = [&] {
        std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
        std::string line;
        if (!std::getline(stat, line)) return false;
        const auto close = line.rfind(')');  // "pid (comm) S ...": the state after the name
        return close == std::string::npos || line.compare(close, 3, ") Z") != 0;
    };
    while (alive()) {
        if (std::chrono::steady_clock::now() > deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

class DecoderServerTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap-server-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                                           "-" + std::to_string(getpid()));  // two suites at once (CI) never share it
        fs::remove_all(dir);
        fs::create_directories(dir);
        spheremap::testing::useTestDecoderFaults();  // this process asks for $SPHEREMAP_DECODER_TEST's fault
        for (int i = 0; i < 3; ++i) {
            Image image(5 + i, 3);
            for (int y = 0; y < 3; ++y)
                for (int x = 0; x < image.width; ++x) {
                    std::uint8_t* p = image.pixel(x, y);
                    p[0] = std::uint8_t(50 * x), p[1] = std::uint8_t(80 * y), p[2] = std::uint8_t(i), p[3] = 255;
                }
            pictures.push_back(dir / ("map" + std::to_string(i) + ".png"));
            writeImage(pictures.back(), image);
            expected.push_back(decodeImageFile(pictures.back()));  // as this process reads it
        }
        decoderServer().setIdleSeconds(10);  // the default; the next decode starts a server
        startedBefore = decoderServer().serversStarted();
    }
    int serversStartedHere() const { return decoderServer().serversStarted() - startedBefore; }
    void TearDown() override { fs::remove_all(dir); }

    fs::path dir;
    std::vector<fs::path> pictures;
    std::vector<Image> expected;
    int startedBefore = 0;
};

}  // namespace

// Three maps, one server: the module is loaded once. Each child is this process's own (it
// is waited for here), so none is left behind as the server's, nor as a zombie of ours.
TEST_F(DecoderServerTest, OneServerStartsEveryChildAndEachIsTheShowsOwn)
{
    DecoderServer& server = decoderServer();
    for (std::size_t i = 0; i < pictures.size(); ++i) {
        const Image image = decodeImageInChild(SPHEREMAP_BINARY, pictures[i], DecoderLimits{});
        EXPECT_TRUE(image.rgba == expected[i].rgba) << pictures[i];
    }
    EXPECT_EQ(serversStartedHere(), 1);
    const pid_t serverPid = server.serverPid();
    ASSERT_GT(serverPid, 0);
    EXPECT_TRUE(childrenOf(serverPid).empty()) << "a decoder child is the server's, not the show's";
    EXPECT_NE(mapsOf(serverPid).find("OpenImageIO"), std::string::npos) << "the server has not loaded the module for its children";
    for (const auto& [pid, state] : childrenOf(getpid()))
        EXPECT_TRUE(pid == serverPid || state != 'Z') << "zombie " << pid;
}

// Idle, it leaves and is reaped at once (no zombie waits for the next decode); the next
// decode starts another.
TEST_F(DecoderServerTest, AnIdleServerLeavesIsReapedAndIsStartedAgain)
{
    DecoderServer& server = decoderServer();
    server.setIdleSeconds(1);
    decodeImageInChild(SPHEREMAP_BINARY, pictures[0], DecoderLimits{});
    const pid_t first = server.serverPid();
    ASSERT_GT(first, 0);
    EXPECT_TRUE(gone(first, 10)) << "the idle server is still there (or a zombie)";
    const Image image = decodeImageInChild(SPHEREMAP_BINARY, pictures[1], DecoderLimits{});
    EXPECT_TRUE(image.rgba == expected[1].rgba);
    EXPECT_EQ(serversStartedHere(), 2);
    EXPECT_NE(server.serverPid(), first);
}

// The show's first decode runs on a worker thread that ends soon after; the server it
// started must not end with it (a parent-death signal would come with the thread's end).
TEST_F(DecoderServerTest, AServerOutlivesTheThreadThatStartedIt)
{
    std::thread([&] { decodeImageInChild(SPHEREMAP_BINARY, pictures[0], DecoderLimits{}); }).join();
    const pid_t first = decoderServer().serverPid();
    ASSERT_GT(first, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const Image image = decodeImageInChild(SPHEREMAP_BINARY, pictures[1], DecoderLimits{});
    EXPECT_TRUE(image.rgba == expected[1].rgba);
    EXPECT_EQ(serversStartedHere(), 1) << "the server ended with the thread that started it";
    EXPECT_EQ(decoderServer().serverPid(), first);
}

// A show that ends leaves nothing behind: not its server (it reads the end of the show's
// socket), not a decoder child hung asleep (its death signal, asked for once it is the
// show's). Here the show is a copy of this process that ends while its child sleeps.
TEST_F(DecoderServerTest, NothingOutlivesTheShow)
{
    const pid_t show = fork();
    if (show == 0) {
        const ScopedDecoderFault sleeping(DecoderFault::Sleep);
        std::thread([&] {
            DecoderLimits limits;
            limits.wallSeconds = 60;
            try {
                decodeImageInChild(SPHEREMAP_FAULTY_BINARY, pictures[0], limits);
            } catch (...) {
            }
        }).detach();
        std::this_thread::sleep_for(std::chrono::milliseconds(2500));
        _exit(0);
    }
    ASSERT_GT(show, 0);
    std::vector<pid_t> left;
    for (int tries = 0; tries < 200 && left.size() < 2; ++tries) {  // the server and its child
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        left.clear();
        for (const auto& [pid, state] : childrenOf(show)) left.push_back(pid);
    }
    int status = 0;
    waitpid(show, &status, 0);
    EXPECT_EQ(left.size(), 2u) << "the show's server and sleeping child were not both seen";
    for (const pid_t pid : left) EXPECT_TRUE(gone(pid, 5)) << pid << " outlived the show";
}

// A show that exits waits for its server to leave, so the server is never left to init
// (whose shell, in vm_kms's VM, lost a line of input to such an end). The copy of this
// process ends as the show's exit does, with the decoder server's destructor, shutDown()
// (not exit(): the copy has OpenImageIO's pool without its threads).
TEST_F(DecoderServerTest, AShowThatExitsWaitsForItsServer)
{
    int report[2];
    ASSERT_EQ(pipe(report), 0);
    const pid_t show = fork();
    if (show == 0) {
        decodeImageInChild(SPHEREMAP_BINARY, pictures[0], DecoderLimits{});
        const pid_t server = decoderServer().serverPid();
        if (write(report[1], &server, sizeof server) != sizeof server) _exit(2);
        decoderServer().shutDown();
        _exit(0);
    }
    close(report[1]);
    pid_t server = -1;
    const bool reported = read(report[0], &server, sizeof server) == sizeof server;
    close(report[0]);
    int status = 0;
    waitpid(show, &status, 0);
    ASSERT_TRUE(reported && server > 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
    EXPECT_FALSE(fs::exists("/proc/" + std::to_string(server))) << "the server outlived the show that started it";
}

// A server killed from outside (out of memory, an operator) is replaced on the next decode.
TEST_F(DecoderServerTest, AKilledServerIsReplaced)
{
    DecoderServer& server = decoderServer();
    decodeImageInChild(SPHEREMAP_BINARY, pictures[0], DecoderLimits{});
    const pid_t first = server.serverPid();
    ASSERT_GT(first, 0);
    kill(first, SIGKILL);
    ASSERT_TRUE(gone(first, 10));
    const Image image = decodeImageInChild(SPHEREMAP_BINARY, pictures[2], DecoderLimits{});
    EXPECT_TRUE(image.rgba == expected[2].rgba);
    EXPECT_EQ(serversStartedHere(), 2);
}

// Meshes go through it too, and a mesh first does not load the image module for nothing
// (the server loads it on the first image).
TEST_F(DecoderServerTest, AMeshAndAnImageFromOneServer)
{
    std::ofstream(dir / "tetra.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    const Mesh mesh = decodeMeshInChild(SPHEREMAP_BINARY, dir / "tetra.obj", DecoderLimits{});
    EXPECT_EQ(mesh.indices.size(), 12u);
    const pid_t serverPid = decoderServer().serverPid();
    ASSERT_GT(serverPid, 0);
    EXPECT_EQ(mapsOf(serverPid).find("OpenImageIO"), std::string::npos) << "the module was loaded for a mesh";
    const Image image = decodeImageInChild(SPHEREMAP_BINARY, pictures[0], DecoderLimits{});
    EXPECT_TRUE(image.rgba == expected[0].rgba);
    EXPECT_EQ(serversStartedHere(), 1);
}

// Where it cannot start children (fork refused: a sandbox), the show starts them itself,
// and does not ask that server again (last here: no later test in this process has one).
TEST_F(DecoderServerTest, WhereTheServerCannotStartChildrenTheShowDoes)
{
    DecoderServer& server = decoderServer();
    const Image refused = [&] {
        const ScopedDecoderFault noFork(DecoderFault::NoFork);
        return decodeImageInChild(SPHEREMAP_FAULTY_BINARY, pictures[0], DecoderLimits{});
    }();
    EXPECT_TRUE(refused.rgba == expected[0].rgba);
    const Image next = decodeImageInChild(SPHEREMAP_FAULTY_BINARY, pictures[1], DecoderLimits{});
    EXPECT_TRUE(next.rgba == expected[1].rgba);
    EXPECT_EQ(serversStartedHere(), 1);
    EXPECT_LT(server.serverPid(), 0) << "the server that refused is still asked";
}
