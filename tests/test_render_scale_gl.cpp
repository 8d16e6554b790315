// The render scale on llvmpipe: the GL upscale pass, and the program binary cache.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "headless.hpp"
#include "program_cache.hpp"
#include "stage.hpp"

namespace spheremap {
namespace {

using testing::Headless;

// The display the stage is shown on; render scale unapplied, as headless.
Settings sceneSettings(double factor)
{
    Settings s;
    s.assets = SPHEREMAP_SOURCE_ASSETS;
    s.kms.renderScale.factor = factor;
    return s;
}

// GL_LINEAR's 2x magnification, on the CPU: texel centres at (i + 0.5) / 2 - 0.5.
Image bilinearDouble(const Image& small)
{
    Image big(small.width * 2, small.height * 2);
    auto at = [&](int x, int y, int c) {
        return double(small.pixel(std::clamp(x, 0, small.width - 1), std::clamp(y, 0, small.height - 1))[c]);
    };
    for (int y = 0; y < big.height; ++y)
        for (int x = 0; x < big.width; ++x) {
            const double u = (x + 0.5) / 2 - 0.5, v = (y + 0.5) / 2 - 0.5;
            const int x0 = int(std::floor(u)), y0 = int(std::floor(v));
            const double fx = u - x0, fy = v - y0;
            for (int c = 0; c < 4; ++c)
                big.pixel(x, y)[c] = std::uint8_t(std::lround(
                    (at(x0, y0, c) * (1 - fx) + at(x0 + 1, y0, c) * fx) * (1 - fy) +
                    (at(x0, y0 + 1, c) * (1 - fx) + at(x0 + 1, y0 + 1, c) * fx) * fy));
        }
    return big;
}

TEST(RenderScaleGl, HalfScaleIsTheHalfSizeFrameUpscaled)
{
    Headless headless("surfaceless", {128, 96});
    SPHEREMAP_REQUIRE(headless);
    const Warn ignore = [](const std::string&) {};
    const ShowState state{0, false, false, 30.0};

    Framebuffer half(*headless.gl, {64, 48});
    half.bind();
    Stage plain(*headless.gl, sceneSettings(1.0), ignore);
    plain.showOn(*headless.display);
    plain.draw(state, {64, 48});
    const Image small = readPixels(*headless.gl, {64, 48});

    headless.target->bind();
    Stage scaled(*headless.gl, sceneSettings(0.5), ignore);
    scaled.showOn(*headless.display);
    scaled.draw(state, {128, 96});
    const Image shown = headless.read();

    const auto diff = testing::compareImages(shown, bilinearDouble(small), 2, [](int, int) { return true; });
    EXPECT_LE(diff.maxChannel, 2);
    // It is an upscale, not a 128x96 frame: that one differs along every edge.
    Stage native(*headless.gl, sceneSettings(1.0), ignore);
    native.showOn(*headless.display);
    native.draw(state, {128, 96});
    EXPECT_GT(testing::compareImages(headless.read(), shown, 2, [](int, int) { return true; }).over, 50);
}

TEST(ProgramCache, WritesLoadsAndReplacesADamagedEntry)
{
    Headless headless("surfaceless", {16, 16});
    SPHEREMAP_REQUIRE(headless);
    const GlApi& gl = *headless.gl;
    GLint formats = 0;
    if (gl.GetProgramBinaryOES) gl.GetIntegerv(GL_NUM_PROGRAM_BINARY_FORMATS_OES, &formats);
    if (formats == 0) SPHEREMAP_SKIP("the driver offers no program binary format (Mesa's disk cache off?)");
    const auto folder = std::filesystem::temp_directory_path() / ("spheremap-program-cache-" + std::to_string(getpid()));
    std::filesystem::remove_all(folder);
    const auto path = programCachePath(gl, folder, "quad.vert", "quad.frag", "");
    auto linked = [&](const Program& p) {
        GLint ok = GL_FALSE;
        gl.GetProgramiv(p.get(), GL_LINK_STATUS, &ok);
        return ok == GL_TRUE && gl.GetUniformLocation(p.get(), "u_texture") >= 0;
    };
    EXPECT_TRUE(linked(buildCachedProgram(gl, folder, "quad.vert", "quad.frag")));
    ASSERT_TRUE(std::filesystem::exists(path));
    const auto size = std::filesystem::file_size(path);
    EXPECT_GT(size, 32u);
    EXPECT_TRUE(linked(buildCachedProgram(gl, folder, "quad.vert", "quad.frag")));  // from the binary
    EXPECT_NE(programCachePath(gl, folder, "quad.vert", "quad.frag", "#define X 1\n"), path);
    {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << "SMPROG2\nnot a binary";
    }
    EXPECT_TRUE(linked(buildCachedProgram(gl, folder, "quad.vert", "quad.frag")));
    EXPECT_EQ(std::filesystem::file_size(path), size);  // rebuilt and written again
    std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace spheremap
