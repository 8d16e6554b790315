// Hostile and damaged image files, each class made here by the test itself: a header
// claiming a huge size, a valid but enormous image, a large legitimate JPEG (decoded
// reduced, memory bounded), truncated files, damaged texture-cache entries, a replaced
// file, a permission problem and an unwritable output.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>

#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include "decoder.hpp"
#include "image.hpp"
#include "image_codec.hpp"
#include "texture_cache.hpp"

using namespace spheremap;

namespace {

namespace fs = std::filesystem;

// Peak resident memory since the last reset, in MB (Linux: VmHWM, reset by clear_refs 5).
long peakMegabytes()
{
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6)) / 1024;
    return -1;
}
long currentMegabytes()
{
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6)) / 1024;
    return -1;
}
void resetPeak() { std::ofstream("/proc/self/clear_refs") << "5"; }

void appendChunk(std::string& png, const char* type, const std::string& data)
{
    auto be32 = [&](std::uint32_t v) {
        for (int shift = 24; shift >= 0; shift -= 8) png.push_back(char((v >> shift) & 0xff));
    };
    be32(std::uint32_t(data.size()));
    const std::string body = std::string(type, 4) + data;
    png += body;
    be32(std::uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

// A valid PNG header (IHDR) for width x height, gray at `bitDepth`, with `idat` as its data.
std::string pngWith(std::uint32_t width, std::uint32_t height, int bitDepth, const std::string& idat)
{
    std::string png("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    for (std::uint32_t v : {width, height})
        for (int shift = 24; shift >= 0; shift -= 8) ihdr.push_back(char((v >> shift) & 0xff));
    ihdr += std::string{char(bitDepth), 0, 0, 0, 0};
    appendChunk(png, "IHDR", ihdr);
    appendChunk(png, "IDAT", idat);
    appendChunk(png, "IEND", "");
    return png;
}

// Deflates `rows` rows of `rowBytes` zero bytes, each after a filter byte, streaming.
std::string deflatedZeroRows(std::uint32_t rows, std::size_t rowBytes)
{
    z_stream z{};
    deflateInit(&z, 1);
    const std::vector<unsigned char> row(rowBytes + 1, 0);
    std::string out;
    std::vector<unsigned char> buffer(1 << 16);
    for (std::uint32_t y = 0; y <= rows; ++y) {
        const bool last = y == rows;
        z.next_in = const_cast<unsigned char*>(row.data());
        z.avail_in = last ? 0 : uInt(row.size());
        do {
            z.next_out = buffer.data();
            z.avail_out = uInt(buffer.size());
            deflate(&z, last ? Z_FINISH : Z_NO_FLUSH);
            out.append(reinterpret_cast<char*>(buffer.data()), buffer.size() - z.avail_out);
        } while (z.avail_out == 0);
    }
    deflateEnd(&z);
    return out;
}

void spit(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
std::string slurp(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::string errorOf(const fs::path& path)
{
    try {
        loadImage(path);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

// An 8x8 EXR of `spec` (its size, channels, tiles, attributes) as OpenImageIO writes it,
// as bytes; "" when it cannot write one.
std::string exrBytes(const fs::path& path, const OIIO::ImageSpec& spec)
{
    const std::vector<float> pixels(std::size_t(spec.width) * spec.height * spec.nchannels, 0.5f);
    auto out = OIIO::ImageOutput::create(path.string());
    if (!out || !out->open(path.string(), spec)) return {};
    out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
    out->close();
    return slurp(path);
}

class HostileImages : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir = fs::temp_directory_path() / ("spheremap-hostile-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        setenv("SPHEREMAP_CACHE", "off", 1);
    }
    void TearDown() override
    {
        unsetenv("SPHEREMAP_CACHE");
        fs::remove_all(dir);
    }

    // A small real image with detail (noise compresses badly, so truncation bites).
    fs::path makeWithOiio(const std::string& name, int width, int height, std::uint32_t seed = 12345)
    {
        const fs::path path = dir / name;
        auto out = OIIO::ImageOutput::create(path.string());
        EXPECT_TRUE(out && out->open(path.string(), OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8)));
        std::vector<unsigned char> row(std::size_t(width) * 3);
        for (int y = 0; y < height; ++y) {
            for (auto& v : row) v = (seed = seed * 1664525u + 1013904223u) >> 24;
            out->write_scanline(y, 0, OIIO::TypeDesc::UINT8, row.data());
        }
        out->close();
        return path;
    }

    fs::path dir;
};

}  // namespace

TEST_F(HostileImages, AHeaderClaimingAHugeSizeIsRefusedBeforeDecoding)
{
    const fs::path path = dir / "claims.png";
    spit(path, pngWith(60000, 60000, 8, deflatedZeroRows(1, 10)));
    ASSERT_LT(fs::file_size(path), 100u);
    resetPeak();
    const long before = currentMegabytes();
    const std::string error = errorOf(path);
    EXPECT_NE(error.find("60000x60000"), std::string::npos) << error;
    EXPECT_NE(error.find("scale it"), std::string::npos) << error;
    EXPECT_LT(peakMegabytes() - before, 100) << "allocated before the check";
}

// OpenEXR 3.1 makes room for a header attribute at its declared size before reading it
// (fuzz_image_header found 250 bytes that cost 1.7 GB): such an attribute is refused first.
TEST_F(HostileImages, AnExrHeaderAttributeLongerThanTheFileIsRefusedBeforeOpenExrReadsIt)
{
    const fs::path good = dir / "good.exr";
    OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeDesc::HALF);
    spec.attribute("DateTime", "2000:01:01 00:00:00");  // OpenEXR's capDate, a string
    std::string bytes = exrBytes(good, spec);
    ASSERT_FALSE(bytes.empty());
    ASSERT_NO_THROW(loadImage(good));
    const std::string tag = std::string("capDate") + '\0' + "string" + '\0';
    const auto at = bytes.find(tag);
    ASSERT_NE(at, std::string::npos) << "no capDate attribute in the EXR OpenImageIO wrote";
    bytes.replace(at + tag.size(), 4, std::string("\x14\x60\x79\x66", 4));  // 1719230484 bytes
    const fs::path damaged = dir / "damaged.exr";
    spit(damaged, bytes);
    resetPeak();
    const long before = currentMegabytes();
    const std::string error = errorOf(damaged);
    EXPECT_NE(error.find("damaged OpenEXR file"), std::string::npos) << error;
    EXPECT_NE(error.find("'capDate' says 1719230484 bytes"), std::string::npos) << error;
    EXPECT_LT(peakMegabytes() - before, 100) << "allocated before the check";
}

// OpenEXR 3.1 allocates its tile buffers at the tile size the header declares, at open
// (fuzz_image_header found 490 bytes: 4x25 million pixel tiles for an 8x8 image, 3 GB):
// tiles bigger than the image, or than this kiosk decodes, are refused before.
TEST_F(HostileImages, ExrTilesBiggerThanTheImageAreRefusedBeforeOpenExrAllocatesThem)
{
    const fs::path good = dir / "tiled.exr";
    OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeDesc::HALF);
    spec.tile_width = spec.tile_height = 4;
    const std::string bytes = exrBytes(good, spec);
    ASSERT_FALSE(bytes.empty());
    ASSERT_NO_THROW(loadImage(good));
    const std::string tag = std::string("tiles") + '\0' + "tiledesc" + '\0' + std::string("\x09\0\0\0", 4);
    const auto at = bytes.find(tag);
    ASSERT_NE(at, std::string::npos) << "no tiles attribute in the tiled EXR OpenImageIO wrote";
    const auto withTiles = [&](const std::string& size) {
        std::string changed = bytes;
        changed.replace(at + tag.size(), 8, size);
        const fs::path path = dir / "tiles.exr";
        spit(path, changed);
        return path;
    };
    resetPeak();
    const long before = currentMegabytes();
    const std::string error = errorOf(withTiles(std::string("\x04\0\0\0\xb1\x7f\x81\x01", 8)));  // 4x25264049
    EXPECT_NE(error.find("damaged OpenEXR file: its tiles are 4x25264049 pixels, for an image of 8x8"), std::string::npos)
        << error;
    EXPECT_LT(peakMegabytes() - before, 100) << "allocated before the check";
    // Tiles bigger than a small image, but within 4096: files do that (one tile for all), so
    // they are read.
    EXPECT_NO_THROW(loadImage(withTiles(std::string("\x00\x01\0\0\x00\x01\0\0", 8))));  // 256x256
    // A channel list that declares a byte fewer than it holds: OpenEXR reads the list by its
    // own structure and goes on to the tiles; a walk by declared sizes would lose step there
    // (fuzz_image_header: regressions/exr-tiles-behind-a-channel-list-of-another-size.exr).
    std::string shorter = bytes;
    shorter.replace(at + tag.size(), 8, std::string("\x04\0\0\0\xb1\x7f\x81\x01", 8));
    const std::string channels = std::string("channels") + '\0' + "chlist" + '\0';
    const auto list = shorter.find(channels);
    ASSERT_NE(list, std::string::npos);
    shorter[list + channels.size()] = char(shorter[list + channels.size()] - 1);
    const fs::path desynced = dir / "desynced.exr";
    spit(desynced, shorter);
    resetPeak();
    const long beforeDesynced = currentMegabytes();
    const std::string desyncedError = errorOf(desynced);
    EXPECT_NE(desyncedError.find("its tiles are 4x25264049 pixels"), std::string::npos) << desyncedError;
    EXPECT_LT(peakMegabytes() - beforeDesynced, 100) << "allocated before the check";
}

TEST_F(HostileImages, AValidButEnormousPngIsRefusedWithoutAllocatingIt)
{
    // 30000 x 30000 one-bit gray: a valid file of ~100 kB that would expand to 900 Mpixel.
    const fs::path path = dir / "enormous.png";
    spit(path, pngWith(30000, 30000, 1, deflatedZeroRows(30000, 30000 / 8)));
    resetPeak();
    const long before = currentMegabytes();
    const auto start = std::chrono::steady_clock::now();
    const std::string error = errorOf(path);
    EXPECT_NE(error.find("30000x30000"), std::string::npos) << error;
    EXPECT_LT(peakMegabytes() - before, 100);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(HostileImages, ALargeJpegIsDecodedReducedWithBoundedMemory)
{
    const fs::path path = makeWithOiio("large.jpg", 16384, 8192);
    resetPeak();
    const long before = currentMegabytes();
    const auto start = std::chrono::steady_clock::now();
    const Image image = loadImage(path);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const long peak = peakMegabytes() - before;
    std::printf("16384x8192 JPEG -> %dx%d in %.2f s, peak +%ld MB (full size would be %d MB)\n", image.width, image.height,
                seconds, peak, 16384 * 8192 * 4 / (1 << 20));
    EXPECT_EQ(image.width, 4096);
    EXPECT_EQ(image.height, 2048);
    EXPECT_LT(peak, 250);
}

// A TIFF can hold dozens of channels (render passes): the header says so, and the file is
// refused before its pixels are read into a buffer that holds them all. (Volumes, also
// refused from the header, cannot be written by OpenImageIO 2.4's TIFF writer to test.)
TEST_F(HostileImages, AManyChannelTiffIsRefusedFromItsHeader)
{
    auto write = [&](const std::string& name, int channels) {
        const fs::path path = dir / name;
        auto out = OIIO::ImageOutput::create(path.string());
        EXPECT_TRUE(out && out->open(path.string(), OIIO::ImageSpec(8, 8, channels, OIIO::TypeDesc::UINT8)));
        const std::vector<unsigned char> pixels(std::size_t(8) * 8 * channels, 7);
        EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data())) << out->geterror();
        out->close();
        return path;
    };
    const fs::path layers = write("layers.tif", 20);
    const std::string error = errorOf(layers);
    EXPECT_NE(error.find(layers.string() + ": image has 20 channels, more than 16 (save it as RGB or RGBA)"),
              std::string::npos)
        << error;
    EXPECT_NO_THROW(loadImage(write("plain.tif", 4)));  // the same writer, a picture
}

TEST_F(HostileImages, TruncatedJpegAndPngAreReported)
{
    for (const char* name : {"t.jpg", "t.png"}) {
        SCOPED_TRACE(name);
        const fs::path path = makeWithOiio(name, 256, 256);
        EXPECT_NO_THROW(loadImage(path));
        const std::string whole = slurp(path);
        spit(path, whole.substr(0, whole.size() * 6 / 10));
        const std::string error = errorOf(path);
        EXPECT_NE(error.find(path.string()), std::string::npos) << error;
        EXPECT_NE(error.find("truncated"), std::string::npos) << error;
    }
}

// A float map whose every pixel is NaN or infinite is refused in one line naming it (it was
// encoded as black, a black object and no word); one with some NaN still loads.
TEST_F(HostileImages, AnAllNanMapIsRefusedNotBlack)
{
    const auto writeExr = [&](const std::string& name, float first) {
        const fs::path path = dir / name;
        std::vector<float> pixels(16 * 8 * 3, std::numeric_limits<float>::quiet_NaN());
        pixels[0] = pixels[1] = pixels[2] = first;
        auto out = OIIO::ImageOutput::create(path.string());
        EXPECT_TRUE(out && out->open(path.string(), OIIO::ImageSpec(16, 8, 3, OIIO::TypeDesc::FLOAT)));
        out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
        out->close();
        return path;
    };
    const fs::path nan = writeExr("nan.exr", std::numeric_limits<float>::infinity());
    const std::string error = errorOf(nan);
    EXPECT_NE(error.find(nan.string() + ": every pixel is NaN or infinite"), std::string::npos) << error;
    EXPECT_EQ(errorOf(writeExr("some.exr", 0.5f)), "(no error)");
}

class Cache : public HostileImages {
protected:
    void SetUp() override
    {
        HostileImages::SetUp();
        setenv("SPHEREMAP_CACHE", (dir / "cache").c_str(), 1);
        source = makeWithOiio("map.png", 64, 32);
        decoded = loadImage(source);  // writes the entry
        entry = cachedTexturePath(dir / "cache", textureCacheKey(source, kTextureCacheVariant));
        ASSERT_TRUE(fs::is_regular_file(entry));
    }
    fs::path source, entry;
    Image decoded;
};

// The pure steps the cache (and its fuzz target) reads an entry with: the header against
// the entry's size, then the pixels against the header's checksum.
TEST_F(Cache, TheHeaderIsCheckedAgainstTheSizeAndThePixelsAgainstTheChecksum)
{
    const std::string bytes = slurp(entry);
    const std::span<const std::uint8_t> all(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const auto start = all.first(std::min(all.size(), textureCacheHeaderBytes()));
    const auto header = parseTextureCacheHeader(start, all.size());
    ASSERT_TRUE(header);
    EXPECT_EQ(header->key, textureCacheKey(source, kTextureCacheVariant));
    EXPECT_EQ(header->width, 64);
    EXPECT_EQ(header->height, 32);
    ASSERT_EQ(all.size() - header->pixelOffset, decoded.rgba.size());
    EXPECT_TRUE(textureCachePixelsMatch(*header, all.subspan(header->pixelOffset)));
    EXPECT_FALSE(parseTextureCacheHeader(start, all.size() - 1)) << "one byte short";
    EXPECT_FALSE(parseTextureCacheHeader(start, all.size() + 4)) << "four bytes over";
    EXPECT_FALSE(parseTextureCacheHeader(start.first(header->pixelOffset - 1), all.size())) << "the header cut short";
    std::vector<std::uint8_t> flipped(all.begin() + long(header->pixelOffset), all.end());
    flipped[7] ^= 1;
    EXPECT_FALSE(textureCachePixelsMatch(*header, flipped));
    EXPECT_FALSE(textureCachePixelsMatch(*header, all.subspan(header->pixelOffset + 4))) << "too few pixels";
    const auto cached = readCachedTexture(dir / "cache", header->key);
    ASSERT_TRUE(cached);
    EXPECT_TRUE(cached->rgba == decoded.rgba);
}

TEST_F(Cache, AnEntryClaimingAHugeSizeIsDeletedAndRebuilt)
{
    std::string bytes = slurp(entry);
    const std::uint32_t huge = 60000;
    const std::size_t sizeAt = bytes.size() - decoded.rgba.size() - 16;  // width, height, checksum before the pixels
    std::memcpy(bytes.data() + sizeAt, &huge, 4);
    std::memcpy(bytes.data() + sizeAt + 4, &huge, 4);
    spit(entry, bytes);
    resetPeak();
    const long before = currentMegabytes();
    EXPECT_TRUE(loadImage(source).rgba == decoded.rgba);
    EXPECT_LT(peakMegabytes() - before, 100);
    EXPECT_EQ(slurp(entry).size(), fs::file_size(entry));
    EXPECT_NE(slurp(entry), bytes) << "the bad entry was not rebuilt";
}

TEST_F(Cache, AFlippedPixelFailsTheChecksumAndIsRebuilt)
{
    std::string bytes = slurp(entry);
    bytes[bytes.size() - 5] ^= 0x40;  // a plausible entry with one wrong byte
    spit(entry, bytes);
    EXPECT_TRUE(loadImage(source).rgba == decoded.rgba);
    EXPECT_NE(slurp(entry), bytes);
}

TEST_F(Cache, AFifoInPlaceOfAnEntryDoesNotHang)
{
    fs::remove(entry);
    ASSERT_EQ(mkfifo(entry.c_str(), 0644), 0);
    EXPECT_TRUE(loadImage(source).rgba == decoded.rgba);
    EXPECT_TRUE(fs::is_regular_file(entry)) << "the FIFO was not replaced by a real entry";
}

TEST_F(Cache, AFileReplacedWithTheSameSizeAndMtimeIsNoticed)
{
    struct stat before {};
    ASSERT_EQ(stat(source.c_str(), &before), 0);
    const fs::path other = makeWithOiio("other.png", 64, 32, 777);  // new content, a new inode
    ASSERT_EQ(fs::file_size(other), fs::file_size(source));
    const Image otherPixels = loadImage(other);
    ASSERT_FALSE(otherPixels.rgba == decoded.rgba);
    fs::rename(other, source);
    const timespec times[2] = {before.st_atim, before.st_mtim};  // same mtime, to the nanosecond
    ASSERT_EQ(utimensat(AT_FDCWD, source.c_str(), times, 0), 0);
    EXPECT_TRUE(loadImage(source).rgba == otherPixels.rgba) << "showed the old map";
}

// The same bytes at the same path keep their entry however they got there: copied out and
// back (a new inode and ctime) and with another mtime, as a VM's root file system has them.
TEST_F(Cache, TheSameContentCopiedBackKeepsItsEntry)
{
    const std::string key = textureCacheKey(source, kTextureCacheVariant);
    ASSERT_FALSE(key.empty());
    const fs::path aside = dir / "aside.png";
    fs::copy_file(source, aside);
    fs::remove(source);
    fs::copy_file(aside, source);
    const timespec times[2] = {{1'600'000'000, 0}, {1'600'000'000, 0}};
    ASSERT_EQ(utimensat(AT_FDCWD, source.c_str(), times, 0), 0);
    EXPECT_EQ(textureCacheKey(source, kTextureCacheVariant), key);
    EXPECT_NE(textureCacheKey(aside, kTextureCacheVariant), key) << "another path is another entry";
    EXPECT_TRUE(fs::is_regular_file(cachedTexturePath(dir / "cache", key)));
}

TEST_F(HostileImages, APermissionProblemSaysPermissionDenied)
{
    const fs::path path = makeWithOiio("private.png", 8, 8);
    fs::permissions(path, fs::perms::none);
    std::string error;
    if (geteuid() == 0) {
        // Root reads anything: ask as nobody, in a child that only runs the file check.
        int fds[2];
        ASSERT_EQ(pipe(fds), 0);
        const pid_t child = fork();
        if (child == 0) {
            close(fds[0]);
            std::string what = "(no error)";
            if (setgid(65534) == 0 && setuid(65534) == 0) what = errorOf(path);
            (void)!write(fds[1], what.data(), what.size());
            _exit(0);
        }
        close(fds[1]);
        char buffer[1024];
        for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) > 0;) error.append(buffer, std::size_t(n));
        close(fds[0]);
        waitpid(child, nullptr, 0);
    } else {
        error = errorOf(path);
    }
    EXPECT_NE(error.find("permission denied"), std::string::npos) << error;
    EXPECT_NE(error.find(path.string()), std::string::npos) << error;
    EXPECT_EQ(error.find("use a PNG"), std::string::npos) << error;
}

TEST_F(HostileImages, AnUnwritableOutputSaysWhy)
{
    spit(dir / "a-file", "x");
    Image image(2, 2);
    for (const char* name : {"a-file/out.png", "a-file/out.ppm"}) {
        SCOPED_TRACE(name);
        try {
            writeImage(dir / name, image);
            FAIL() << "no error";
        } catch (const InputError& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("Not a directory"), std::string::npos) << what;
            EXPECT_EQ(what.find("unknown error"), std::string::npos) << what;
        }
    }
}
