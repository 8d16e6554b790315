// The convert bench case: a generated 4096x2048 HDR panorama (sky, ground, a sun 10^4
// times the sky, a fine checker) to a 1024^2 sharp and rough pair, timed from reading the
// file to both PNGs written, as `spheremap convert` does it.
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <numbers>

#include "convert.hpp"
#include "errors.hpp"

namespace spheremap {

namespace {

FloatImage benchPanorama(int width, int height)
{
    FloatImage image;
    image.width = width, image.height = height, image.hdr = true;
    image.rgb.resize(std::size_t(width) * height * 3);
    const glm::vec3 sun = glm::normalize(glm::vec3(-0.4f, 0.5f, 0.7f));
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const glm::vec3 d = equirectDirection({(float(x) + 0.5f) / float(width), (float(y) + 0.5f) / float(height)});
            glm::vec3 c = d.y > 0.0f ? glm::mix(glm::vec3(0.6f, 0.7f, 0.9f), glm::vec3(0.2f, 0.35f, 0.8f), d.y)
                                     : glm::vec3(0.25f, 0.2f, 0.15f) * (((x / 16 + y / 16) & 1) ? 1.0f : 0.5f);
            if (glm::dot(d, sun) > 0.99996f) c = glm::vec3(10000.0f, 9000.0f, 8000.0f);  // ~0.5 degrees across
            float* p = &image.rgb[(std::size_t(y) * width + x) * 3];
            p[0] = c.r, p[1] = c.g, p[2] = c.b;
        }
    return image;
}

}  // namespace

int benchConvertCase()
{
    std::string folder = (std::filesystem::temp_directory_path() / "spheremap-convert-bench-XXXXXX").string();
    if (!mkdtemp(folder.data())) throw InputError(folder + ": cannot make a folder for the convert bench (check TMPDIR)");
    const std::filesystem::path input = std::filesystem::path(folder) / "bench.hdr";
    writeFloatImage(input, benchPanorama(4096, 2048));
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
