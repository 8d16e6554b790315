// The cache is kept within its limit: entries of an older format and abandoned temporaries
// go whatever the limit, then the least recently used, never what the show has just used,
// and nothing that is not the caches' own. Reading an entry marks it used. The show sweeps
// once everything is loaded, on a worker, and says what it removed in one line.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <poll.h>
#include <unistd.h>

#include "cache_entry.hpp"
#include "cache_sweep.hpp"
#include "headless.hpp"
#include "stage.hpp"
#include "texture_cache.hpp"

using namespace spheremap;
using namespace spheremap::testing;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr std::uintmax_t kMiB = 1 << 20;

class CacheSweepTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        fs::remove_all(folder);
        fs::create_directories(folder);
    }
    void TearDown() override { fs::remove_all(folder); }

    // A file of `bytes` that begins with `magic`, last used `age` ago.
    fs::path plant(const std::string& name, std::uintmax_t bytes, fs::file_time_type::duration age,
                   const std::array<char, 8>& magic = kTextureEntries.magic)
    {
        const fs::path path = folder / name;
        std::string content(bytes, '\0');
        content.replace(0, 8, magic.data(), 8);
        content.resize(bytes);  // shorter than a magic: cut off inside it
        std::ofstream(path, std::ios::binary) << content;
        fs::last_write_time(path, now - age);
        return path;
    }
    fs::path entryName(const CacheKind& kind, const std::string& key) { return cacheEntryPath(folder, kind, key).filename(); }

    const fs::path folder = fs::temp_directory_path() / ("spheremap-sweep-" + std::to_string(getpid()));
    const fs::file_time_type now = fs::file_time_type::clock::now();
    const fs::file_time_type showBegan = now - 1min;  // what the tests' show has used since
};

TEST_F(CacheSweepTest, TheLeastRecentlyUsedEntriesGoFirstUntilTheRestFit)
{
    const auto oldest = plant(entryName(kTextureEntries, "a"), kMiB, 72h);
    const auto middle = plant(entryName(kMeshEntries, "b"), kMiB, 48h, kMeshEntries.magic);
    const auto newest = plant(entryName(kProgramEntries, "c"), kMiB, 24h, kProgramEntries.magic);

    CacheSweep sweep = sweepCache(folder, 2 * kMiB + 1, showBegan);
    EXPECT_FALSE(fs::exists(oldest));
    EXPECT_TRUE(fs::exists(middle));
    EXPECT_TRUE(fs::exists(newest));
    EXPECT_EQ(sweep.removedUnused, 1);
    EXPECT_EQ(sweep.removedBytes, kMiB);
    EXPECT_EQ(sweep.keptBytes, 2 * kMiB);

    sweep = sweepCache(folder, kMiB, showBegan);
    EXPECT_FALSE(fs::exists(middle));
    EXPECT_TRUE(fs::exists(newest));
    EXPECT_EQ(sweep.keptBytes, kMiB);
    const std::string line = describeSweep(sweep, folder, kMiB);
    EXPECT_NE(line.find("removed 1 entry (1 least recently used; 1.0 MB)"), std::string::npos) << line;
}

TEST_F(CacheSweepTest, WhatTheShowHasUsedStaysEvenOverTheLimit)
{
    const auto used = plant(entryName(kTextureEntries, "now"), 2 * kMiB, 10s);
    const auto unused = plant(entryName(kTextureEntries, "before"), kMiB, 1h);

    const CacheSweep sweep = sweepCache(folder, kMiB, showBegan);
    EXPECT_TRUE(fs::exists(used));
    EXPECT_FALSE(fs::exists(unused));
    EXPECT_EQ(sweep.keptBytes, 2 * kMiB);
    EXPECT_EQ(sweep.inUseBytes, 2 * kMiB);
    const std::string line = describeSweep(sweep, folder, kMiB);
    EXPECT_NE(line.find("the show's own entries alone take 2.0 MB"), std::string::npos) << line;
    EXPECT_NE(line.find("raise [cache] limit_mb"), std::string::npos) << line;
}

TEST_F(CacheSweepTest, EntriesOfAnOlderFormatGoWhateverTheLimit)
{
    std::array<char, 8> older = kTextureEntries.magic;
    older[7] = '2';  // SMRGBA02: the format before XXH3
    const auto stale = plant(entryName(kTextureEntries, "old"), 100, 10s, older);
    const auto current = plant(entryName(kTextureEntries, "new"), 100, 72h);
    const auto truncated = plant(entryName(kMeshEntries, "short"), 4, 72h, kMeshEntries.magic);

    const CacheSweep sweep = sweepCache(folder, 0, showBegan);  // no limit
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_FALSE(fs::exists(truncated));
    EXPECT_TRUE(fs::exists(current));
    EXPECT_EQ(sweep.removedOldFormat, 2);
    EXPECT_EQ(sweep.removedUnused, 0);
    const std::string line = describeSweep(sweep, folder, 0);
    EXPECT_NE(line.find("removed 2 entries (2 of an older format; 104 bytes), 100 bytes kept"), std::string::npos) << line;
}

TEST_F(CacheSweepTest, AbandonedTemporariesGoAndOnesBeingWrittenStay)
{
    const std::string entry = entryName(kTextureEntries, "t").string();
    const auto abandoned = plant(entry + ".Xy12Ab", 100, 2h);
    const auto olderWriter = plant(entryName(kProgramEntries, "p").string() + ".partial.1234", 100, 2h);
    const auto writing = plant(entry + ".Q9w8E7", 100, 5s);

    const CacheSweep sweep = sweepCache(folder, 0, showBegan);
    EXPECT_FALSE(fs::exists(abandoned));
    EXPECT_FALSE(fs::exists(olderWriter));
    EXPECT_TRUE(fs::exists(writing));
    EXPECT_EQ(sweep.removedTemporaries, 2);
    EXPECT_NE(describeSweep(sweep, folder, 0).find("2 left unfinished"), std::string::npos);
}

TEST_F(CacheSweepTest, NothingButTheCachesOwnEntriesIsTouched)
{
    const fs::path outside = folder.string() + "-outside";
    fs::create_directories(outside);
    std::ofstream(outside / "target") << std::string(kMiB, 'x');
    const std::string name = entryName(kTextureEntries, "link").string();
    fs::create_symlink(outside / "target", folder / name);
    fs::last_write_time(outside / "target", now - 72h);
    fs::create_directories(folder / "mesa_shader_cache" / "ab");
    const auto mesa = plant("mesa_shader_cache/ab/0123456789abcdef0123", kMiB, 72h);
    fs::create_directories(folder / entryName(kMeshEntries, "folder"));
    const auto upper = plant("0123456789ABCDEF.rgba", kMiB, 72h);
    const auto notes = plant("notes.txt", kMiB, 72h);
    const auto longer = plant("0123456789abcdef0.rgba", kMiB, 72h);

    const CacheSweep sweep = sweepCache(folder, 1, showBegan);
    EXPECT_TRUE(fs::is_symlink(folder / name));
    EXPECT_TRUE(fs::exists(outside / "target"));
    EXPECT_TRUE(fs::exists(mesa));
    EXPECT_TRUE(fs::is_directory(folder / entryName(kMeshEntries, "folder")));
    EXPECT_TRUE(fs::exists(upper));
    EXPECT_TRUE(fs::exists(notes));
    EXPECT_TRUE(fs::exists(longer));
    EXPECT_EQ(sweep.removedBytes, 0u);
    EXPECT_EQ(describeSweep(sweep, folder, 1), "");
    fs::remove_all(outside);
}

TEST_F(CacheSweepTest, AMissingFolderIsNothingToSweep)
{
    const CacheSweep sweep = sweepCache(folder / "never-made", kMiB, showBegan);
    EXPECT_EQ(sweep.keptBytes, 0u);
    EXPECT_EQ(describeSweep(sweep, folder / "never-made", kMiB), "");
}

TEST_F(CacheSweepTest, ReadingAnEntryMarksItUsed)
{
    Image image{4, 4};
    writeCachedTexture(folder, "key", image);
    const fs::path entry = cachedTexturePath(folder, "key");
    fs::last_write_time(entry, now - 72h);
    ASSERT_TRUE(readCachedTexture(folder, "key"));
    EXPECT_GT(fs::last_write_time(entry), showBegan);
    EXPECT_EQ(sweepCache(folder, 1, showBegan).removedUnused, 0);
}

// Runs the stage's preload steps as the loop does, until the last one (the sweep) is done.
void preloadAll(Stage& stage)
{
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (stage.preloadStep() && std::chrono::steady_clock::now() < deadline) {
        pollfd wait{stage.preloadFd(), POLLIN, 0};
        poll(&wait, wait.fd >= 0 ? 1 : 0, 100);
    }
    EXPECT_LT(std::chrono::steady_clock::now(), deadline) << "the preload never ended";
    EXPECT_EQ(stage.preloadFd(), -1);
}

Settings defaultShow(int cacheLimitMb)
{
    Settings settings;
    settings.assets = SPHEREMAP_SOURCE_ASSETS;
    settings.mesh = "sphere";
    settings.cacheLimitMb = cacheLimitMb;
    return settings;
}

// The show: once its environments are in, the last preload step sweeps its cache folder.
TEST_F(CacheSweepTest, TheShowSweepsOnceEverythingIsLoaded)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    std::array<char, 8> older = kMeshEntries.magic;
    older[7] = '1';
    const auto stale = plant(entryName(kMeshEntries, "a model shown last year"), 1000, 24h * 365, older);
    const auto unused = plant(entryName(kTextureEntries, "a map shown last week"), 8 * kMiB, 24h * 7);
    setenv("SPHEREMAP_CACHE", folder.c_str(), 1);
    ::testing::internal::CaptureStderr();
    std::optional<Stage::CacheSize> before, after;
    {
        // The default maps' entries fit (about 6 MB), the old map does not.
        Stage stage(*headless.gl, defaultShow(8), [](const std::string& w) { ADD_FAILURE() << w; });
        stage.draw(ShowState{}, {64, 48});
        before = stage.cacheSize();
        preloadAll(stage);
        after = stage.cacheSize();  // what `ctl status` reports
    }
    const std::string said = ::testing::internal::GetCapturedStderr();
    unsetenv("SPHEREMAP_CACHE");
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_FALSE(fs::exists(unused));
    int kept = 0;
    std::uintmax_t keptBytes = 0;
    for (const auto& file : fs::directory_iterator(folder)) {
        kept += file.path().extension() == ".rgba";
        if (file.is_regular_file()) keptBytes += file.file_size();
    }
    EXPECT_EQ(kept, 9) << "the default maps' eight layers and the mask";
    EXPECT_FALSE(before) << "no size is known before the first sweep";
    ASSERT_TRUE(after);
    EXPECT_EQ(after->bytes, keptBytes);
    EXPECT_EQ(after->limitBytes, 8 * kMiB);
    EXPECT_NE(said.find("cache " + folder.string() + ": removed 2 entries (1 least recently used, 1 of an older format"),
              std::string::npos)
        << said;
}

// A reload is new content: its loads end with a sweep of their own.
TEST_F(CacheSweepTest, AReloadSweepsAgainOnceItsContentIsLoaded)
{
    Headless headless("surfaceless", {64, 48});
    SPHEREMAP_REQUIRE(headless);
    setenv("SPHEREMAP_CACHE", folder.c_str(), 1);
    Stage stage(*headless.gl, defaultShow(0), [](const std::string& w) { ADD_FAILURE() << w; });
    preloadAll(stage);
    std::array<char, 8> older = kTextureEntries.magic;
    older[6] = '0', older[7] = '1';
    const auto stale = plant(entryName(kTextureEntries, "left by an older version"), 1000, 10s, older);
    Settings reloaded = defaultShow(0);
    reloaded.startRoughness = true;
    stage.reload(reloaded);
    preloadAll(stage);
    unsetenv("SPHEREMAP_CACHE");
    EXPECT_FALSE(fs::exists(stale));
}

}  // namespace
