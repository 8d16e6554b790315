// The decoded-mesh cache (app/cache/mesh_cache.hpp): a mesh comes back bit for bit; a second
// load starts no decoder (counted through the decode seam, and shown with a child that
// would crash); a replaced file is decoded again; a damaged or planted entry (truncated,
// one byte flipped, a huge claimed size, a lying but checksummed index, a FIFO, a folder,
// a link to a device) is ignored, removed and rebuilt, without a hang; refusals and the
// built-in meshes are not stored; and a restart of the binary shows the model from it.
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>

#include "decoder.hpp"
#include "decoder_misbehaviour.hpp"
#include "errors.hpp"
#include "headless.hpp"
#include "mesh_cache.hpp"

using namespace spheremap;

namespace {

namespace fs = std::filesystem;

// A closed tetrahedron; `x` moves one corner so files of the same size differ.
std::string tetraObj(char x = '1')
{
    return std::string("v 0 0 0\nv ") + x + " 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
}

std::string slurp(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

void spit(const fs::path& file, const std::string& bytes) { std::ofstream(file, std::ios::binary) << bytes; }

bool sameBits(const Mesh& a, const Mesh& b)
{
    return a.closed == b.closed && a.vertices.size() == b.vertices.size() && a.indices == b.indices &&
           std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vertex)) == 0;
}

class MeshCache : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap-mesh-cache-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        cache = dir / "cache";
        model = dir / "tetra.obj";
        spit(model, tetraObj());
        decoded = makeNamedMesh(model.string());
    }
    void TearDown() override { fs::remove_all(dir); }

    // Through the cache, counting the decodes.
    Mesh load(const fs::path& file)
    {
        return loadMeshThroughCache(cache, file, [this](const fs::path& path) {
            ++decodes;
            return makeNamedMesh(path.string());
        });
    }
    fs::path entry() const { return cachedMeshPath(cache, meshCacheKey(model)); }

    // The entry is replaced by `bytes`; the next load must decode again, give the right
    // mesh and leave a good entry behind.
    void expectRebuiltFrom(const std::string& what)
    {
        const int before = decodes;
        EXPECT_TRUE(sameBits(load(model), decoded)) << what;
        EXPECT_EQ(decodes, before + 1) << what << ": the bad entry was used";
        EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(entry()))) << what << ": not rebuilt";
        EXPECT_TRUE(readCachedMesh(cache, meshCacheKey(model))) << what << ": the rebuilt entry is not good";
    }

    fs::path dir, cache, model;
    Mesh decoded;
    int decodes = 0;
};

}  // namespace

TEST_F(MeshCache, AMeshComesBackBitForBit)
{
    Mesh mesh = makeNamedMesh("torus-knot");  // thousands of vertices, every field used
    mesh.closed = true;
    const std::string key = "a key";
    writeCachedMesh(cache, key, mesh);
    const auto back = readCachedMesh(cache, key);
    ASSERT_TRUE(back);
    EXPECT_TRUE(sameBits(*back, mesh));
    mesh.closed = false;
    writeCachedMesh(cache, key, mesh);
    EXPECT_FALSE(readCachedMesh(cache, key)->closed);
    EXPECT_FALSE(readCachedMesh(cache, "another key")) << "nothing was stored for it";
}

TEST_F(MeshCache, ASecondLoadDecodesNothing)
{
    EXPECT_TRUE(sameBits(load(model), decoded));
    EXPECT_EQ(decodes, 1);
    EXPECT_TRUE(fs::is_regular_file(entry()));
    EXPECT_TRUE(sameBits(load(model), decoded));
    EXPECT_EQ(decodes, 1) << "the second load decoded again";
}

TEST_F(MeshCache, NoFolderMeansNoCache)
{
    cache.clear();
    load(model);
    load(model);
    EXPECT_EQ(decodes, 2);
}

TEST_F(MeshCache, AFileReplacedWithTheSameSizeAndMtimeIsDecodedAgain)
{
    load(model);
    struct stat before {};
    ASSERT_EQ(stat(model.c_str(), &before), 0);
    const fs::path other = dir / "other.obj";
    spit(other, tetraObj('2'));  // the same size, another shape, a new inode
    ASSERT_EQ(fs::file_size(other), fs::file_size(model));
    const Mesh otherMesh = makeNamedMesh(other.string());
    ASSERT_FALSE(sameBits(otherMesh, decoded));
    fs::rename(other, model);
    const timespec times[2] = {before.st_atim, before.st_mtim};  // the same mtime, to the nanosecond
    ASSERT_EQ(utimensat(AT_FDCWD, model.c_str(), times, 0), 0);
    EXPECT_TRUE(sameBits(load(model), otherMesh)) << "showed the old model";
    EXPECT_EQ(decodes, 2);
}

TEST_F(MeshCache, TheLoaderVersionIsPartOfTheKey)
{
    EXPECT_NE(meshCacheKey(model).find("mesh-loader-" + std::to_string(kMeshLoaderVersion)), std::string::npos)
        << meshCacheKey(model);
    EXPECT_EQ(meshCacheKey(dir / "missing.obj"), "");
}

// The pure steps the cache (and its fuzz target) reads an entry with.
TEST_F(MeshCache, TheHeaderIsCheckedAgainstTheSizeAndTheArraysAgainstTheChecksum)
{
    load(model);
    const std::string bytes = slurp(entry());
    const std::span<const std::uint8_t> all(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const auto start = all.first(std::min(all.size(), meshCacheHeaderBytes()));
    const auto header = parseMeshCacheHeader(start, all.size());
    ASSERT_TRUE(header);
    EXPECT_EQ(header->key, meshCacheKey(model));
    EXPECT_EQ(header->vertexCount, decoded.vertices.size());
    EXPECT_EQ(header->indexCount, decoded.indices.size());
    EXPECT_EQ(header->closed, decoded.closed);
    EXPECT_EQ(all.size() - header->payloadOffset, decoded.vertices.size() * sizeof(Vertex) + decoded.indices.size() * 4);
    EXPECT_TRUE(meshCacheEntryMatches(*header, decoded));
    EXPECT_FALSE(parseMeshCacheHeader(start, all.size() - 1)) << "one byte short";
    EXPECT_FALSE(parseMeshCacheHeader(start, all.size() + 4)) << "four bytes over";
    EXPECT_FALSE(parseMeshCacheHeader(start.first(header->payloadOffset - 1), all.size())) << "the header cut short";
    Mesh moved = decoded;
    moved.vertices[1].uv.x += 0.5f;
    EXPECT_FALSE(meshCacheEntryMatches(*header, moved)) << "another mesh passed the checksum";
}

TEST_F(MeshCache, ATruncatedEntryIsRemovedAndRebuilt)
{
    load(model);
    const std::string bytes = slurp(entry());
    spit(entry(), bytes.substr(0, bytes.size() - 5));
    expectRebuiltFrom("truncated");
}

TEST_F(MeshCache, AFlippedByteFailsTheChecksumAndIsRebuilt)
{
    load(model);
    std::string bytes = slurp(entry());
    bytes[bytes.size() - 30] ^= 0x40;  // inside the vertices, the entry's size unchanged
    spit(entry(), bytes);
    expectRebuiltFrom("flipped byte");
}

// Counts claiming far more than the file holds are refused from the header, before any
// allocation (a 2^40-vertex claim would be 32 TB), and the entry is rebuilt.
TEST_F(MeshCache, AnEntryClaimingAHugeSizeIsRemovedAndRebuilt)
{
    load(model);
    std::string bytes = slurp(entry());
    const auto header = parseMeshCacheHeader(
        std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), bytes.size());
    ASSERT_TRUE(header);
    const std::size_t countsAt = header->payloadOffset - 32;  // vertex count, index count, flags, checksum
    for (const std::uint64_t huge : {std::uint64_t(1) << 40, std::uint64_t(6) << 20}) {
        std::memcpy(bytes.data() + countsAt, &huge, 8);
        spit(entry(), bytes);
        expectRebuiltFrom("claims " + std::to_string(huge) + " vertices");
    }
}

// A checksum is no signature: an entry someone wrote with an index past the vertices and a
// matching checksum is refused as the decoder's reply would be.
TEST_F(MeshCache, AnEntryWithABadIndexIsRefusedEvenWithItsChecksum)
{
    Mesh bad = decoded;
    bad.indices[4] = std::uint32_t(bad.vertices.size());
    writeCachedMesh(cache, meshCacheKey(model), bad);
    ASSERT_TRUE(fs::is_regular_file(entry()));
    expectRebuiltFrom("index out of range");
    bad = decoded;
    bad.vertices[2].normal.y = std::numeric_limits<float>::infinity();
    writeCachedMesh(cache, meshCacheKey(model), bad);
    expectRebuiltFrom("infinite normal");
}

TEST_F(MeshCache, AFifoInPlaceOfAnEntryDoesNotHang)
{
    fs::create_directories(cache);
    ASSERT_EQ(mkfifo(entry().c_str(), 0644), 0);
    expectRebuiltFrom("FIFO");
}

TEST_F(MeshCache, AFolderOrALinkToADeviceInPlaceOfAnEntryIsReplaced)
{
    fs::create_directories(entry() / "inside");
    expectRebuiltFrom("folder");
    fs::remove(entry());
    fs::create_symlink("/dev/zero", entry());
    expectRebuiltFrom("link to /dev/zero");
    EXPECT_TRUE(fs::exists("/dev/zero"));
}

TEST_F(MeshCache, ARefusedModelIsNotStored)
{
    const fs::path flat = dir / "flat.obj";
    spit(flat, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");  // collinear: no visible area
    EXPECT_THROW(load(flat), InputError);
    EXPECT_THROW(load(flat), InputError);
    EXPECT_EQ(decodes, 2);
    EXPECT_FALSE(fs::exists(cachedMeshPath(cache, meshCacheKey(flat))));
}

// The start-up worker and a reload may load the same file at once: each gets the mesh,
// and the entry left behind is whole.
TEST_F(MeshCache, LoadsFromSeveralThreadsAtOnce)
{
    std::atomic<int> good = 0;
    std::vector<std::thread> threads;
    for (int i = 0; i < 4; ++i)
        threads.emplace_back([&] {
            const Mesh mesh = loadMeshThroughCache(cache, model, [](const fs::path& path) { return makeNamedMesh(path.string()); });
            if (sameBits(mesh, decoded)) ++good;
        });
    for (auto& thread : threads) thread.join();
    EXPECT_EQ(good, 4);
    EXPECT_TRUE(readCachedMesh(cache, meshCacheKey(model)));
    for (const auto& file : fs::directory_iterator(cache))
        EXPECT_EQ(file.path(), entry()) << "a temporary file was left behind";
}

// The hook: loadNamedMeshAtArmsLength with the real binary as the decoder child; it is
// spheremap-faulty (decoder_misbehaviour.hpp), so $SPHEREMAP_DECODER_TEST can make it crash.
class MeshCacheThroughTheChild : public MeshCache {
protected:
    void SetUp() override
    {
        MeshCache::SetUp();
        setenv("SPHEREMAP_CACHE", cache.c_str(), 1);
        spheremap::testing::useTestDecoderFaults();
        useChildDecoder(SPHEREMAP_FAULTY_BINARY);
    }
    void TearDown() override
    {
        useChildDecoder({});
        unsetenv("SPHEREMAP_CACHE");
        unsetenv("SPHEREMAP_DECODER_TEST");
        MeshCache::TearDown();
    }
};

// The second load answers from the cache although every decoder child would now crash.
TEST_F(MeshCacheThroughTheChild, ASecondLoadStartsNoDecoder)
{
    EXPECT_TRUE(sameBits(loadNamedMeshAtArmsLength(model.string()), decoded));
    setenv("SPHEREMAP_DECODER_TEST", "crash", 1);
    EXPECT_TRUE(sameBits(loadNamedMeshAtArmsLength(model.string()), decoded));
    setenv("SPHEREMAP_CACHE", "off", 1);  // without the cache the child is asked, and crashes
    try {
        loadNamedMeshAtArmsLength(model.string());
        FAIL() << "the decoder child did not crash";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("crashed (SEGV"), std::string::npos) << e.what();
    }
}

TEST_F(MeshCacheThroughTheChild, BuiltInMeshesAreNotStored)
{
    for (const char* name : {"sphere", "torus", "torus-knot"}) EXPECT_FALSE(loadNamedMeshAtArmsLength(name).vertices.empty());
    EXPECT_FALSE(fs::exists(cache) && !fs::is_empty(cache)) << "something was stored for a built-in mesh";
}

TEST_F(MeshCacheThroughTheChild, ARefusalIsNotStored)
{
    const fs::path broken = dir / "broken.obj";
    spit(broken, "v 0 0 0\nf 1 2 3\n");  // indices past the vertices
    EXPECT_THROW(loadNamedMeshAtArmsLength(broken.string()), InputError);
    EXPECT_FALSE(fs::exists(cachedMeshPath(cache, meshCacheKey(broken))));
}

// A restart of the binary (spheremap-faulty): the second run's decoder children all crash,
// yet the model (and the default maps, from the texture cache) are on screen with no
// warning, --strict exit 0.
TEST_F(MeshCacheThroughTheChild, ARestartShowsTheModelFromTheCache)
{
    spheremap::testing::Headless probe("surfaceless", {8, 8});
    SPHEREMAP_REQUIRE(probe);
    const fs::path err = dir / "err.txt";
    auto render = [&](const std::string& environment, const fs::path& frame) {
        const std::string command = environment + " SPHEREMAP_CACHE=" + cache.string() + " " SPHEREMAP_FAULTY_BINARY +
                                    " render --display surfaceless --size 96x72 --assets " SPHEREMAP_SOURCE_ASSETS +
                                    " --mesh " + model.string() + " --output " + frame.string() + " --strict >/dev/null 2>" +
                                    err.string();
        const int status = std::system(command.c_str());
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    };
    ASSERT_EQ(render("", dir / "first.ppm"), 0) << slurp(err);
    ASSERT_TRUE(fs::is_regular_file(entry()));
    EXPECT_EQ(render("SPHEREMAP_DECODER_TEST=crash", dir / "second.ppm"), 0) << slurp(err);
    EXPECT_EQ(slurp(err), "");
    EXPECT_EQ(slurp(dir / "second.ppm"), slurp(dir / "first.ppm")) << "another picture after the restart";
    fs::remove(entry());  // and the crash is real: without the entry the built-in mesh is shown
    EXPECT_EQ(render("SPHEREMAP_DECODER_TEST=crash", dir / "third.ppm"), 3);
    EXPECT_NE(slurp(err).find("tetra.obj"), std::string::npos) << slurp(err);
    EXPECT_NE(slurp(dir / "third.ppm"), slurp(dir / "first.ppm"));
}

// The fuzz target's seeds (tests/fuzz/make_mesh_cache_entry_seeds.py) are laid out as the
// cache writes entries: the good ones pass both steps, each damaged one fails one.
TEST(MeshCacheSeeds, AreLaidOutAsTheCacheWritesEntries)
{
    const fs::path seeds = fs::path(SPHEREMAP_TESTS) / "fuzz/corpus/fuzz_mesh_cache_entry";
    int good = 0, bad = 0;
    for (const auto& file : fs::directory_iterator(seeds)) {
        const std::string bytes = slurp(file.path());
        const std::span<const std::uint8_t> all(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
        const auto header = parseMeshCacheHeader(all.first(std::min(all.size(), meshCacheHeaderBytes())), all.size());
        bool passes = false;
        if (header) {
            Mesh mesh;
            mesh.vertices.resize(header->vertexCount);
            mesh.indices.resize(header->indexCount);
            std::memcpy(mesh.vertices.data(), bytes.data() + header->payloadOffset, mesh.vertices.size() * sizeof(Vertex));
            std::memcpy(mesh.indices.data(), bytes.data() + header->payloadOffset + mesh.vertices.size() * sizeof(Vertex),
                        mesh.indices.size() * 4);
            passes = meshCacheEntryMatches(*header, mesh);
        }
        const bool expected = file.path().filename().string().starts_with("good") ||
                              file.path().filename().string().starts_with("empty-key");
        EXPECT_EQ(passes, expected) << file.path();
        (passes ? good : bad)++;
    }
    EXPECT_EQ(good, 2);
    EXPECT_EQ(bad, 5);
}
