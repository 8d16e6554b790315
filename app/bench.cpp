#include "bench.hpp"
#include "convert.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "log.hpp"

namespace spheremap {

namespace {

double nowMs()
{
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

struct CaseResult {
    double medianMs = 0, firstFrameMs = 0, peakRssMb = 0;
    std::string renderer;
    bool ok = false;
};

// Fork + exec `self bench-case NAME ...`; time exec -> "first-frame" on its stdout.
CaseResult runCase(const char* self, const std::string& name, const BenchOptions& options,
                   const std::vector<std::string>& extra = {})
{
    std::vector<std::string> args{self, "bench-case", name};  // bench's --frames, if any, is forwarded
    args.insert(args.end(), options.forwarded.begin(), options.forwarded.end());
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    int pipeFds[2];
    if (pipe(pipeFds) != 0) return {};
    const double start = nowMs();
    const pid_t child = fork();
    if (child == 0) {
        dup2(pipeFds[1], STDOUT_FILENO);
        close(pipeFds[0]);
        close(pipeFds[1]);
        execv("/proc/self/exe", argv.data());
        _exit(127);
    }
    close(pipeFds[1]);
    CaseResult result;
    FILE* in = fdopen(pipeFds[0], "r");
    char line[512];
    while (in && std::fgets(line, sizeof line, in)) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "first-frame") result.firstFrameMs = nowMs() - start;
        else if (key == "median-ms") words >> result.medianMs;
        else if (key == "renderer") std::getline(words >> std::ws, result.renderer);
    }
    if (in) std::fclose(in);
    int status = 0;
    rusage usage{};
    wait4(child, &status, 0, &usage);
    result.peakRssMb = double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
    result.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && result.medianMs > 0;
    return result;
}

double median(std::vector<double> values)
{
    std::sort(values.begin(), values.end());
    return values.empty() ? 0.0 : values[values.size() / 2];
}

// A torus of 1000 x 500 quads as an OBJ of 1 million triangles, no normals or UVs (so
// the loader computes both): the mesh case's model, written where the case can read it.
std::filesystem::path writeMillionTriangleObj(const std::filesystem::path& folder)
{
    const int around = 1000, tube = 500;
    const std::filesystem::path path = folder / "torus-1m.obj";
    FILE* file = std::fopen(path.c_str(), "w");
    if (!file) throw InputError(path.string() + ": cannot write the bench mesh (check TMPDIR)");
    const double tau = 2.0 * std::numbers::pi;
    for (int j = 0; j < tube; ++j)
        for (int i = 0; i < around; ++i) {
            const double theta = tau * i / around, phi = tau * j / tube, rho = 1.0 + 0.4 * std::cos(phi);
            std::fprintf(file, "v %.6f %.6f %.6f\n", rho * std::cos(theta), 0.4 * std::sin(phi),
                         -rho * std::sin(theta));
        }
    auto at = [&](int i, int j) { return (j % tube) * around + (i % around) + 1; };
    for (int j = 0; j < tube; ++j)
        for (int i = 0; i < around; ++i)
            std::fprintf(file, "f %d %d %d\nf %d %d %d\n", at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j),
                         at(i + 1, j + 1), at(i, j + 1));
    const bool ok = std::fclose(file) == 0;
    if (!ok) throw InputError(path.string() + ": cannot write the bench mesh (disk full?)");
    return path;
}

}  // namespace

int bench(const char* self, const BenchOptions& options)
{
    const char* names[] = {"clear", "quad", "scene", "mesh"};
    std::string folder = (std::filesystem::temp_directory_path() / "spheremap-bench-XXXXXX").string();
    if (!mkdtemp(folder.data())) throw InputError(folder + ": cannot make a folder for the bench mesh (check TMPDIR)");
    const std::filesystem::path meshFile = writeMillionTriangleObj(folder);
    BenchOptions meshOptions = options;  // bench's own --mesh, if any, gives way to the bench mesh
    auto& flags = meshOptions.forwarded;
    for (std::size_t k = 0; k < flags.size();) {
        if (flags[k] == "--mesh") flags.erase(flags.begin() + long(k), flags.begin() + long(std::min(k + 2, flags.size())));
        else if (flags[k].rfind("--mesh=", 0) == 0) flags.erase(flags.begin() + long(k));
        else ++k;
    }
    CaseResult results[4];
    for (int i = 0; i < 4; ++i) {
        results[i] = i < 3 ? runCase(self, names[i], options)
                           : runCase(self, names[i], meshOptions, {"--mesh", meshFile.string()});
        if (!results[i].ok) {
            logError("bench case '" + std::string(names[i]) + "' failed (run 'spheremap bench-case " + names[i] + "' to see why)");
            std::filesystem::remove_all(folder);
            return 1;
        }
    }
    std::filesystem::remove_all(folder);
    std::printf("renderer: %s; %d frames per case, medians\n", results[2].renderer.c_str(), options.frames);
    std::printf("%-8s %12s %16s %14s\n", "case", "ms/frame", "first frame ms", "peak RSS MB");
    for (int i = 0; i < 4; ++i)
        std::printf("%-8s %12.2f %16.1f %14.1f\n", names[i], results[i].medianMs, results[i].firstFrameMs,
                    results[i].peakRssMb);
    const CaseResult &clear = results[0], &quad = results[1], &scene = results[2];
    std::printf("scene / quad = %.2fx (target <= 1.3x); first frame %.0f ms (target <= 150); "
                "RSS scene - clear = %.1f MB (target <= 25)\n",
                scene.medianMs / quad.medianMs, scene.firstFrameMs, scene.peakRssMb - clear.peakRssMb);
    std::printf("mesh: a 1-million-triangle OBJ to the first frame in %.0f ms (target <= 3000), peak RSS %.0f MB "
                "(target <= 400)\n",
                results[3].firstFrameMs, results[3].peakRssMb);
    // spheremap convert: a 4096x2048 HDR panorama to a 1024^2 pair (app/convert_bench.cpp).
    const CaseResult convert = runCase(self, "convert", options);
    std::printf("convert: 4096x2048 HDR to 1024^2 sharp + rough in %.0f ms (target <= 3000)%s\n", convert.medianMs,
                convert.ok ? "" : " (failed: run 'spheremap bench-case convert')");
    return 0;
}

int benchOneCase(const Overrides& overrides, const BenchOptions& options, const OpenDisplay& openDisplay)
{
    if (options.caseName == "convert") return benchConvertCase();  // no display needed
    Overrides o = overrides;
    if (!o.size) o.size = "1920x1080";
    WarningLog log;
    Settings settings = resolveSettings(o, log.warn());
    if (settings.display == "auto") settings.display = "surfaceless";
    Session session(settings, openDisplay, log.warn(), o.environment);
    const GlApi& gl = *session.gl;
    Renderer& renderer = session.stage->renderer();
    const glm::ivec2 size = session.size();

    Texture quadTexture;
    if (options.caseName == "quad") {  // a 1024^2 linear-filtered texture over the whole frame
        Image image(1024, 1024);
        for (int y = 0; y < 1024; ++y)
            for (int x = 0; x < 1024; ++x) {
                std::uint8_t* p = image.pixel(x, y);
                p[0] = std::uint8_t(x / 4), p[1] = std::uint8_t(y / 4), p[2] = std::uint8_t((x ^ y) & 255), p[3] = 255;
            }
        quadTexture = uploadTexture(gl, image, TextureUse::SphereMap);
    } else if (options.caseName == "mesh") {
        // The built-in object after a warning would time the wrong thing.
        if (log.count > 0) throw InputError("bench case 'mesh': the mesh did not load (see the line above)");
    } else if (options.caseName != "clear" && options.caseName != "scene") {
        throw InputError("bench case '" + options.caseName + "': expected clear, quad, scene or mesh");
    }
    // The mesh case measures its first frame; a few more give its frame time.
    const int frames = options.caseName == "mesh" ? std::min(options.frames, 5) : options.frames;
    Show show(session.stage->environmentCount(), settings.rotationSpeed, ShowState{session.startEnvironment});
    std::vector<double> frameMs;
    for (int frame = 0; frame < frames; ++frame) {
        const double start = nowMs();
        if (options.caseName == "clear") {
            gl.ClearColor(0.1f, 0.1f, 0.1f, 1.0f);
            gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        } else if (options.caseName == "quad") {
            renderer.drawQuad(quadTexture, size);
        } else {
            session.stage->draw(show.state(), size);
            show.advance(1.0 / settings.fps);
        }
        gl.Finish();  // the frame is done only when the rasteriser is
        if (frame == 0) std::cout << "first-frame" << std::endl;
        else frameMs.push_back(nowMs() - start);  // frame 0 includes one-off uploads
    }
    std::cout << "renderer " << renderer.describe() << "\n";
    std::cout << "median-ms " << median(frameMs) << std::endl;
    return 0;
}

}  // namespace spheremap
