#include "bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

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
CaseResult runCase(const char* self, const std::string& name, const BenchOptions& options)
{
    std::vector<std::string> args{self, "bench-case", name};  // bench's --frames, if any, is forwarded
    args.insert(args.end(), options.forwarded.begin(), options.forwarded.end());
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

}  // namespace

int bench(const char* self, const BenchOptions& options)
{
    const char* names[] = {"clear", "quad", "scene"};
    CaseResult results[3];
    for (int i = 0; i < 3; ++i) {
        results[i] = runCase(self, names[i], options);
        if (!results[i].ok) {
            std::cerr << "spheremap: bench case '" << names[i] << "' failed (run 'spheremap bench-case "
                      << names[i] << "' to see why)\n";
            return 1;
        }
    }
    std::printf("renderer: %s; %d frames per case, medians\n", results[2].renderer.c_str(), options.frames);
    std::printf("%-8s %12s %16s %14s\n", "case", "ms/frame", "first frame ms", "peak RSS MB");
    for (int i = 0; i < 3; ++i)
        std::printf("%-8s %12.2f %16.1f %14.1f\n", names[i], results[i].medianMs, results[i].firstFrameMs,
                    results[i].peakRssMb);
    const CaseResult &clear = results[0], &quad = results[1], &scene = results[2];
    std::printf("scene / quad = %.2fx (target <= 1.3x); first frame %.0f ms (target <= 150); "
                "RSS scene - clear = %.1f MB (target <= 25)\n",
                scene.medianMs / quad.medianMs, scene.firstFrameMs, scene.peakRssMb - clear.peakRssMb);
    return 0;
}

int benchOneCase(const Overrides& overrides, const BenchOptions& options, const OpenDisplay& openDisplay)
{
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
    } else if (options.caseName != "clear" && options.caseName != "scene") {
        throw InputError("bench case '" + options.caseName + "': expected clear, quad or scene");
    }
    Show show(session.stage->environmentCount(), settings.rotationSpeed, ShowState{session.startEnvironment});
    std::vector<double> frameMs;
    for (int frame = 0; frame < options.frames; ++frame) {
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
