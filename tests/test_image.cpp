// Images through OpenImageIO: formats, channel counts, odd sizes and row order. Test
// files are made by oiiotool (Debian's openimageio-tools) at test time.
#include <cstdlib>

#include <gtest/gtest.h>

#include "decoder.hpp"
#include "image.hpp"
#include "skip.hpp"

using namespace spheremap;

namespace {

namespace fs = std::filesystem;

class ImageFiles : public ::testing::Test {
protected:
    void SetUp() override
    {
        if (std::system("command -v oiiotool >/dev/null 2>&1") != 0)
            SPHEREMAP_SKIP("oiiotool is not installed (apt-get install openimageio-tools)");
        dir = fs::temp_directory_path() / "spheremap-image-test";
        fs::create_directories(dir);
        setenv("SPHEREMAP_CACHE", "off", 1);  // test the decoder, not the cache
    }
    void TearDown() override { unsetenv("SPHEREMAP_CACHE"); }

    fs::path make(const std::string& name, const std::string& oiiotoolArgs) const
    {
        const fs::path path = dir / name;
        const std::string command = "oiiotool " + oiiotoolArgs + " -o " + path.string() + " >/dev/null 2>&1";
        EXPECT_EQ(std::system(command.c_str()), 0) << command;
        return path;
    }

    fs::path dir;
};

// A top-to-bottom red-to-blue gradient: after loading, the top of the file (red) is
// the last row, t = 1.
void expectRedOnTop(const Image& image, int width, int height)
{
    ASSERT_EQ(image.width, width);
    ASSERT_EQ(image.height, height);
    const std::uint8_t* top = image.pixel(0, height - 1);
    const std::uint8_t* bottom = image.pixel(width - 1, 0);
    EXPECT_GT(top[0], 200);
    EXPECT_LT(top[2], 60);
    EXPECT_LT(bottom[0], 60);
    EXPECT_GT(bottom[2], 200);
    EXPECT_EQ(top[3], 255);  // no alpha in the file: opaque
}

}  // namespace

TEST_F(ImageFiles, PngRowsAreFlippedToBottomUp)
{
    expectRedOnTop(loadImage(make("g.png", "--pattern fill:top=1,0,0:bottom=0,0,1 33x17 3")), 33, 17);
}

TEST_F(ImageFiles, JpegTiffAndSixteenBitLoad)
{
    expectRedOnTop(loadImage(make("g.jpg", "--pattern fill:top=1,0,0:bottom=0,0,1 31x20 3")), 31, 20);
    expectRedOnTop(loadImage(make("g16.tif", "--pattern fill:top=1,0,0:bottom=0,0,1 12x9 3 -d uint16")), 12, 9);
}

TEST_F(ImageFiles, HdrAndExrAreClampedAndEncodedToSrgb)
{
    // Linear 2.0 (over-bright) clamps to white; linear 0.214 is sRGB 0.5 (128). (Kept
    // near 1: HDR's shared exponent quantises small channels of a bright pixel.)
    for (const char* name : {"f.exr", "f.hdr"}) {
        SCOPED_TRACE(name);
        const Image image = loadImage(make(name, "--pattern fill:top=2,0.214,0:bottom=0,0,1 16x8 3 -d float"));
        ASSERT_EQ(image.width, 16);
        const std::uint8_t* top = image.pixel(0, 7);
        EXPECT_EQ(top[0], 255);
        EXPECT_NEAR(top[1], 128, 6);
        EXPECT_GT(image.pixel(0, 0)[2], 240);
    }
}

TEST_F(ImageFiles, GrayAndGrayAlphaSpreadToRgb)
{
    const Image gray = loadImage(make("gray.png", "--pattern constant:color=0.5 7x5 1"));
    const std::uint8_t* p = gray.pixel(3, 2);
    EXPECT_NEAR(p[0], 128, 1);
    EXPECT_EQ(p[0], p[1]);
    EXPECT_EQ(p[1], p[2]);
    EXPECT_EQ(p[3], 255);
    const Image grayAlpha = loadImage(make("ga.png", "--pattern constant:color=0.25,0.5 7x5 2"));
    EXPECT_EQ(grayAlpha.pixel(0, 0)[0], grayAlpha.pixel(0, 0)[2]);
    EXPECT_NEAR(grayAlpha.pixel(0, 0)[3], 128, 1);
}

TEST_F(ImageFiles, RgbaKeepsAlpha)
{
    const Image image = loadImage(make("a.png", "--pattern constant:color=1,0,0,0.5 4x4 4"));
    EXPECT_GT(image.pixel(1, 1)[0], 100);
    EXPECT_EQ(image.pixel(1, 1)[1], 0);
    EXPECT_NEAR(image.pixel(1, 1)[3], 128, 1);
}

TEST_F(ImageFiles, WritePngRoundTripsRowOrder)
{
    Image image(5, 3);
    image.pixel(0, 2)[0] = 255;  // top-left is red (the last row is the top)
    for (int i = 0; i < 15; ++i) image.rgba[std::size_t(i) * 4 + 3] = 255;
    writeImage(dir / "written.png", image);
    const Image back = loadImage(dir / "written.png");
    EXPECT_TRUE(back.rgba == image.rgba);
}

TEST_F(ImageFiles, NotAnImageIsAOneLineErrorNamingTheFile)
{
    const fs::path path = dir / "notes.png";
    std::system(("echo 'not an image' > " + path.string()).c_str());
    try {
        loadImage(path);
        FAIL() << "no error";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(path.string()), std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_THROW(loadImage(dir), InputError);  // a folder is not a file
}

TEST_F(ImageFiles, ResizeKeepsAConstantColour)
{
    Image image(3, 3);
    for (std::size_t i = 0; i < image.rgba.size(); i += 4) image.rgba[i] = 200, image.rgba[i + 3] = 255;
    const Image resized = resizeImage(image, 8, 4);
    ASSERT_EQ(resized.width, 8);
    EXPECT_NEAR(resized.pixel(5, 2)[0], 200, 1);
}

// The decoded-texture cache returns the same pixels, and notices a changed file.
TEST_F(ImageFiles, CacheHitsAndInvalidates)
{
    setenv("SPHEREMAP_CACHE", (dir / "cache").c_str(), 1);
    const fs::path path = make("c.png", "--pattern fill:top=1,0,0:bottom=0,0,1 9x9 3");
    const Image decoded = loadImage(path);
    const Image cached = loadImage(path);
    EXPECT_TRUE(decoded.rgba == cached.rgba);
    EXPECT_FALSE(fs::is_empty(dir / "cache"));
    make("c.png", "--pattern constant:color=0,1,0 9x9 3");  // same name, new content
    fs::last_write_time(path, fs::last_write_time(path) + std::chrono::seconds(2));
    const Image changed = loadImage(path);
    EXPECT_EQ(changed.pixel(4, 4)[1], 255);
    EXPECT_EQ(changed.pixel(4, 4)[0], 0);
}
