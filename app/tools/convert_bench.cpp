// The convert bench case: a generated 4096x2048 HDR panorama (sky, ground, a sun 10^4
// times the sky, a fine checker, coloured blocks on the horizon) to a 1024^2 sharp and
// rough pair, timed from reading the file to both PNGs written, as `spheremap convert`
// does it. The same panorama makes the README's pictures (scripts/readme-pictures).
#include <array>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <numbers>

#include "convert_command.hpp"
#include "errors.hpp"

namespace spheremap {

FloatImage testPanorama(int width, int height)
{
    FloatImage image;
    image.width = width, image.height = height, image.hdr = true;
    image.rgb.resize(std::size_t(width) * height * 3);
    const glm::vec3 sun = glm::normalize(glm::vec3(-0.4f, 0.5f, 0.7f));
    // Eight coloured blocks standing on the horizon, one every 45 degrees of longitude.
    constexpr std::array<glm::vec3, 8> kBlocks{{{0.8f, 0.15f, 0.1f}, {0.9f, 0.75f, 0.2f}, {0.15f, 0.6f, 0.2f},
                                               {0.1f, 0.3f, 0.8f}, {0.85f, 0.85f, 0.8f}, {0.6f, 0.2f, 0.7f},
                                               {0.9f, 0.45f, 0.1f}, {0.2f, 0.7f, 0.75f}}};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const glm::vec2 uv((float(x) + 0.5f) / float(width), (float(y) + 0.5f) / float(height));
            const glm::vec3 d = equirectDirection(uv);
            glm::vec3 c = d.y > 0.0f ? glm::mix(glm::vec3(0.6f, 0.7f, 0.9f), glm::vec3(0.2f, 0.35f, 0.8f), d.y)
                                     : glm::vec3(0.25f, 0.2f, 0.15f) * (((x / 16 + y / 16) & 1) ? 1.0f : 0.5f);
            const float block = uv.x * 8.0f - std::floor(uv.x * 8.0f);  // 0..1 across each 45 degrees
            const int index = std::min(int(uv.x * 8.0f), 7);
            if (std::abs(block - 0.5f) < 0.2f && d.y >= 0.0f && d.y < 0.2f + 0.1f * float(index % 3))
                c = kBlocks[std::size_t(index)];
            if (glm::dot(d, sun) > 0.99996f) c = glm::vec3(10000.0f, 9000.0f, 8000.0f);  // ~0.5 degrees across
            float* p = &image.rgb[(std::size_t(y) * width + x) * 3];
            p[0] = c.r, p[1] = c.g, p[2] = c.b;
        }
    return image;
}

void writeTestPanorama(const std::filesystem::path& path, int width, int height)
{
    if (width <= 0 || height <= 0 || width != 2 * height)
        throw InputError(std::to_string(width) + "x" + std::to_string(height) + ": the test panorama is 2:1; give a size like 2048x1024");
    const FloatImage panorama = testPanorama(width, height);
    if (path.extension() != ".png") {
        writeFloatImage(path, panorama);
        return;
    }
    // A preview a quarter of the side (a 4x4 box mean in linear light), then the tone curve
    // and the sRGB encode convert applies, at exposure 0.
    constexpr int kReduce = 4;
    Image preview(width / kReduce, height / kReduce);
    for (int y = 0; y < preview.height; ++y)
        for (int x = 0; x < preview.width; ++x) {
            glm::vec3 c(0.0f);
            for (int j = 0; j < kReduce; ++j)
                for (int i = 0; i < kReduce; ++i) c += panorama.at(kReduce * x + i, kReduce * y + j);
            c /= float(kReduce * kReduce);
            std::uint8_t* p = preview.pixel(x, y);
            for (int k = 0; k < 3; ++k) p[k] = std::uint8_t(std::lround(255.0f * encodeSrgb(toneCurve(c[k]))));
            p[3] = 255;
        }
    writeImage(path, preview);
}

int benchConvertCase()
{
    std::string folder = (std::filesystem::temp_directory_path() / "spheremap-convert-bench-XXXXXX").string();
    if (!mkdtemp(folder.data())) throw InputError(folder + ": cannot make a folder for the convert bench (check TMPDIR)");
    const std::filesystem::path input = std::filesystem::path(folder) / "bench.hdr";
    writeFloatImage(input, testPanorama(4096, 2048));
    std::cout << "first-frame" << std::endl;
    ConvertRequest request;
    request.inputs = {input.string()};
    request.output = folder;
    // CPU time too: on a machine others share, wall time says more about them than about this.
    const auto cpuMs = [] {
        timespec t{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
        return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
    };
    const double cpuStart = cpuMs();
    const auto start = std::chrono::steady_clock::now();
    const int status = runConvert(request);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::cout << "cpu-ms " << cpuMs() - cpuStart << " (all threads)\n";
    std::filesystem::remove_all(folder);
    std::cout << "renderer cpu\n";
    std::cout << "median-ms " << ms << std::endl;
    return status;
}

}  // namespace spheremap
