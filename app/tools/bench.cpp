#include "bench.hpp"
#include "convert_command.hpp"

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
#include "mesh_cache.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace {

double nowMs()
{
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

struct CaseResult {
    double medianMs = 0, cpuMs = 0, firstFrameMs = 0, peakRssMb = 0;
    double firstFrameCpuMs = 0;  // the process's CPU time (all threads) at its first frame
    std::string renderer;
    std::vector<std::pair<std::string, double>> steps;  // start-up steps, ms since main
    long minorFaults = 0;  // page faults of the whole run (the first frame's are most of them)
    bool ok = false;
};

// Fork + exec `self bench-case DRAWS FLAGS...`; time exec -> "first-frame" on its stdout.
CaseResult runCase(const std::filesystem::path& self, const std::string& draws, const std::vector<std::string>& flags)
{
    std::vector<std::string> args{"spheremap", "bench-case", draws};
    args.insert(args.end(), flags.begin(), flags.end());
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
        execv(self.c_str(), argv.data());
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
        else if (key == "cpu-ms") words >> result.cpuMs;
        else if (key == "cpu-first-ms") words >> result.firstFrameCpuMs;
        else if (key == "renderer") std::getline(words >> std::ws, result.renderer);
        else if (key == "step") {
            std::string name;
            double ms = 0;
            words >> name >> ms;
            result.steps.emplace_back(name, ms);
        }
    }
    if (in) std::fclose(in);
    int status = 0;
    rusage usage{};
    wait4(child, &status, 0, &usage);
    result.peakRssMb = double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
    result.minorFaults = usage.ru_minflt;
    result.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && result.medianMs > 0;
    return result;
}

// A start-up step's ms since main (0 if the run did not print it).
double stepMs(const CaseResult& result, const std::string& name)
{
    for (const auto& [step, ms] : result.steps)
        if (step == name) return ms;
    return 0;
}

double median(std::vector<double> values)
{
    std::sort(values.begin(), values.end());
    return values.empty() ? 0.0 : values[values.size() / 2];
}

// The process's user + system CPU time, all threads (llvmpipe rasterises on its own).
double cpuMs()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    auto ms = [](const timeval& t) { return double(t.tv_sec) * 1e3 + double(t.tv_usec) / 1e3; };
    return ms(usage.ru_utime) + ms(usage.ru_stime);
}

// The bench's meshes: a torus of `around` x `tube` quads, two triangles each, as an OBJ
// without normals or UVs (so the loader computes both). Deterministic: the same numbers
// give the same file, byte for byte, so it is written once into `folder` and kept.
std::filesystem::path writeTorusObj(const std::filesystem::path& folder, int around, int tube)
{
    const std::filesystem::path path = folder / ("torus-" + std::to_string(around) + "x" + std::to_string(tube) + ".obj");
    std::error_code error;
    if (std::filesystem::is_regular_file(path, error)) return path;
    const std::filesystem::path partial = path.string() + ".partial";
    FILE* file = std::fopen(partial.c_str(), "w");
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
    if (!ok || std::rename(partial.c_str(), path.c_str()) != 0)
        throw InputError(path.string() + ": cannot write the bench mesh (disk full?)");
    return path;
}

// bench's own flags with `flag VALUE` in place of any it had (the case's value wins).
std::vector<std::string> withFlag(std::vector<std::string> flags, const std::string& flag, const std::string& value)
{
    for (std::size_t k = 0; k < flags.size();) {
        if (flags[k] == flag) flags.erase(flags.begin() + long(k), flags.begin() + long(std::min(k + 2, flags.size())));
        else if (flags[k].rfind(flag + "=", 0) == 0) flags.erase(flags.begin() + long(k));
        else ++k;
    }
    flags.push_back(flag);
    flags.push_back(value);
    return flags;
}

// One row per case, each its own process. `draws` is the child's case (clear, quad or
// scene), `flags` replace bench's own flags of the same name, `torus` generates a mesh
// of around x tube quads, and `floor` is the textured-quad case of the same output size
// that --compare divides by. Add rows here: nothing else needs to change.
struct BenchCase {
    const char* name;
    const char* draws;
    std::vector<std::pair<std::string, std::string>> flags;
    const char* floor;
    const char* what;
    std::pair<int, int> torus{0, 0};
};

const std::vector<BenchCase>& benchCases()
{
    static const std::vector<BenchCase> cases{
        {"clear", "clear", {{"--size", "1920x1080"}}, "quad", "glClear only, 1920x1080: the floor of any program"},
        {"quad-720", "quad", {{"--size", "1280x720"}}, "quad-720", "fullscreen textured quad (1024², linear), 1280x720"},
        {"quad", "quad", {{"--size", "1920x1080"}}, "quad", "fullscreen textured quad, 1920x1080"},
        {"quad-4k", "quad", {{"--size", "3840x2160"}}, "quad-4k", "fullscreen textured quad, 3840x2160"},
        {"scene-720", "scene", {{"--size", "1280x720"}}, "quad-720", "default scene, 1280x720"},
        {"scene", "scene", {{"--size", "1920x1080"}}, "quad", "default scene (torus knot), 1920x1080"},
        {"scene-4k", "scene", {{"--size", "3840x2160"}}, "quad-4k", "default scene, 3840x2160"},
        {"scale-4k", "scene", {{"--size", "3840x2160"}, {"--render-scale", "0.5"}}, "quad-4k",
         "default scene at 1920x1080, upscaled by GL to 3840x2160"},
        {"rough", "scene", {{"--size", "1920x1080"}, {"--roughness", "true"}}, "quad", "roughness on, 1920x1080"},
        {"rot90", "scene", {{"--size", "1920x1080"}, {"--rotation", "90"}}, "quad", "rotation 90, 1920x1080"},
        {"mesh-100k", "mesh", {{"--size", "1920x1080"}}, "quad", "100k-triangle OBJ torus, 1920x1080", {250, 200}},
        {"mesh-1m", "mesh", {{"--size", "1920x1080"}}, "quad", "1M-triangle OBJ torus, 1920x1080", {1000, 500}},
    };
    return cases;
}

// Where the bench's meshes are kept: $XDG_CACHE_HOME or ~/.cache, else the temp folder.
std::filesystem::path meshFolder()
{
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    std::filesystem::path folder = xdg && *xdg ? std::filesystem::path(xdg) : home && *home ? std::filesystem::path(home) / ".cache"
                                                                               : std::filesystem::temp_directory_path();
    folder /= "spheremap-bench";
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error) throw InputError(folder.string() + ": cannot make a folder for the bench meshes (" + error.message() + ")");
    return folder;
}

const CaseResult* find(const std::vector<CaseResult>& results, const std::string& name)
{
    const auto& cases = benchCases();
    for (std::size_t i = 0; i < cases.size() && i < results.size(); ++i)
        if (cases[i].name == name) return &results[i];
    return nullptr;
}

// What a user needs to pick a board and a scale: which outputs fit a 60 Hz refresh here.
void printAdvice(const std::vector<CaseResult>& results)
{
    const double budget = 1000.0 / 60.0;
    auto fits = [&](const char* name) {
        const CaseResult* r = find(results, name);
        return r && r->medianMs <= budget;
    };
    std::printf("At 60 Hz a frame has %.1f ms. On this renderer: 720p %s, 1080p %s, 4K native %s, "
                "4K at render_scale = 0.5 %s.\n",
                budget, fits("scene-720") ? "fits" : "misses", fits("scene") ? "fits" : "misses",
                fits("scene-4k") ? "fits" : "misses", fits("scale-4k") ? "fits" : "misses");
    const CaseResult *native = find(results, "scene-4k"), *scaled = find(results, "scale-4k"), *quad = find(results, "quad-4k");
    if (native && scaled && quad)
        std::printf("4K: render_scale = 0.5 costs %.2fx native; of its %.1f ms the GL upscale pass is about one 4K "
                    "quad (%.1f ms), which a display plane that scales (atomic KMS) does for nothing.\n",
                    scaled->medianMs / native->medianMs, scaled->medianMs, quad->medianMs);
}

constexpr int kFirstFrameRuns = 21;  // medians of 11 still moved by up to 14 ms between runs on a shared machine

}  // namespace

int bench(const std::filesystem::path& self, const BenchOptions& options)
{
    if (self.empty()) {
        logError("bench: runs its cases in the spheremap binary, and this program is not it (run spheremap bench)");
        return 1;
    }
    const auto& cases = benchCases();
    std::vector<std::string> forwarded;  // bench's own flags but its own options
    for (const auto& flag : options.forwarded)
        if (flag != "--compare" && flag != "--steps") forwarded.push_back(flag);
    std::vector<CaseResult> results;
    for (const BenchCase& c : cases) {
        std::vector<std::string> flags = forwarded;  // bench's --frames, if any, is forwarded
        for (const auto& [flag, value] : c.flags) flags = withFlag(flags, flag, value);
        if (c.torus.first > 0) {
            const std::filesystem::path torus = writeTorusObj(meshFolder(), c.torus.first, c.torus.second);
            // The case times decoding: an earlier run's mesh-cache entry is dropped first.
            std::error_code ignored;
            if (const auto cache = textureCacheFolder(); !cache.empty())
                std::filesystem::remove(cachedMeshPath(cache, meshCacheKey(torus)), ignored);
            flags = withFlag(flags, "--mesh", torus.string());
        }
        results.push_back(runCase(self, c.draws, flags));
        if (!results.back().ok) {
            std::string command = "spheremap bench-case " + std::string(c.draws);
            for (const auto& f : flags) command += " " + f;
            logError("bench case '" + std::string(c.name) + "' failed (run '" + command + "' to see why)");
            return 1;
        }
    }
    std::printf("renderer: %s; %d frames per case, medians\n", results[0].renderer.c_str(), options.frames);
    std::printf("%-10s %9s %9s %8s %9s %7s%s  %s\n", "case", "ms/frame", "CPU ms", "max fps", "first ms", "RSS MB",
                options.compare ? "  x quad" : "", "what");
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const CaseResult& r = results[i];
        std::printf("%-10s %9.2f %9.2f %8.0f %9.1f %7.1f", cases[i].name, r.medianMs, r.cpuMs, 1000.0 / r.medianMs,
                    r.firstFrameMs, r.peakRssMb);
        if (options.compare) std::printf("  %6.2fx", r.medianMs / find(results, cases[i].floor)->medianMs);
        std::printf("  %s\n", cases[i].what);
    }
    // The first frame, clear against scene: more runs, taken in turns so a busy moment of
    // the machine hits both; medians. Both open the same session (display, GL, the stage's
    // mesh and mask), so the difference is the first frame's own work.
    std::vector<double> clearFirst, sceneFirst, clearCpu, sceneCpu, clearAfterGl, sceneAfterGl;
    for (int run = 0; run < kFirstFrameRuns; ++run)
        for (const char* name : {"clear", "scene"}) {
            std::vector<std::string> flags = forwarded;
            for (const BenchCase& c : cases)
                if (c.name == std::string(name))
                    for (const auto& [flag, value] : c.flags) flags = withFlag(flags, flag, value);
            const CaseResult r = runCase(self, name, withFlag(flags, "--frames", "3"));
            (name == std::string("clear") ? clearFirst : sceneFirst).push_back(r.firstFrameMs);
            (name == std::string("clear") ? clearCpu : sceneCpu).push_back(r.firstFrameCpuMs);
            (name == std::string("clear") ? clearAfterGl : sceneAfterGl).push_back(stepMs(r, "first-frame") - stepMs(r, "gl"));
        }
    const double clearMs = median(clearFirst), sceneMs = median(sceneFirst);
    const CaseResult *clear = find(results, "clear"), *scene = find(results, "scene");
    std::printf("first frame (medians of %d runs each): clear %.0f ms, scene %.0f ms, scene - clear = %.0f ms "
                "(target <= 25); RSS scene - clear = %.1f MB (target <= 25)\n",
                kFirstFrameRuns, clearMs, sceneMs, sceneMs - clearMs, scene->peakRssMb - clear->peakRssMb);
    // Up to "gl" both run the same code (loading the driver, EGL, the stage's files); from
    // there on each run times only its first frame's own work, without the ±15 ms by which
    // loading alone moves from run to run on a shared machine.
    std::printf("first frame after GL is up (medians): clear %.1f ms, scene %.1f ms, scene - clear = %.1f ms\n",
                median(clearAfterGl), median(sceneAfterGl), median(sceneAfterGl) - median(clearAfterGl));
    // CPU time is steadier than wall time on a busy machine, but work moved to a worker
    // thread (the maps, the mesh) still counts in it: it shows what was avoided, not overlapped.
    std::printf("first frame CPU time (all threads, medians): clear %.0f ms, scene %.0f ms, scene - clear = %.0f ms\n",
                median(clearCpu), median(sceneCpu), median(sceneCpu) - median(clearCpu));
    if (const CaseResult* mesh = find(results, "mesh-1m"))
        std::printf("mesh: a 1-million-triangle OBJ to the first frame in %.0f ms (target <= 3000), peak RSS %.0f MB "
                    "(target <= 400)\n",
                    mesh->firstFrameMs, mesh->peakRssMb);
    printAdvice(results);
    if (options.steps)
        for (const char* name : {"clear", "scene"}) {
            std::printf("start-up steps of '%s', ms since main():", name);
            for (const auto& [step, ms] : find(results, name)->steps) std::printf(" %s %.1f", step.c_str(), ms);
            std::printf("; %ld page faults\n", find(results, name)->minorFaults);
        }
    // spheremap convert: a 4096x2048 HDR panorama to a 1024^2 pair (app/tools/convert_bench.cpp).
    const CaseResult convert = runCase(self, "convert", forwarded);
    std::printf("convert: 4096x2048 HDR to 1024^2 sharp + rough in %.0f ms (target <= 3000)%s\n", convert.medianMs,
                convert.ok ? "" : " (failed: run 'spheremap bench-case convert')");
    return 0;
}

int benchOneCase(const Overrides& overrides, const BenchOptions& options, const OpenDisplay& openDisplay)
{
    if (options.caseName == "convert") return benchConvertCase();  // no display needed
    const double mainStart = nowMs();  // about main(): parsing the flags takes microseconds
    // Each step: ms since main, then CLOCK_MONOTONIC in ms, to line it up with a profile
    // taken with `perf record -k CLOCK_MONOTONIC`.
    auto step = [&](const char* name) {
        const double now = nowMs();
        std::printf("step %s %.3f %.3f\n", name, now - mainStart, now);
        std::fflush(stdout);
    };
    Overrides o = overrides;
    if (!o.size) o.size = "1920x1080";
    WarningLog log;
    Settings settings = resolveSettings(o, log.warn());
    if (settings.display == "auto") settings.display = "surfaceless";
    const std::string& name = options.caseName;
    if (name != "clear" && name != "quad" && name != "scene" && name != "mesh")
        throw InputError("bench case '" + name + "': expected clear, quad, scene or mesh");
    Session session(settings, openDisplay, log.warn(), o.environment, step);
    const GlApi& gl = *session.gl;
    Renderer& renderer = session.stage->renderer();
    const glm::ivec2 size = session.size();

    Texture quadTexture;
    if (name == "quad") {  // a 1024^2 linear-filtered texture over the whole frame
        Image image(1024, 1024);
        for (int y = 0; y < 1024; ++y)
            for (int x = 0; x < 1024; ++x) {
                std::uint8_t* p = image.pixel(x, y);
                p[0] = std::uint8_t(x / 4), p[1] = std::uint8_t(y / 4), p[2] = std::uint8_t((x ^ y) & 255), p[3] = 255;
            }
        quadTexture = uploadTexture(gl, image, TextureUse::SphereMap);
    } else if (name == "mesh" && log.count > 0) {
        // The built-in object after a warning would time the wrong thing.
        throw InputError("bench case 'mesh': the mesh did not load (see the line above)");
    }
    // A mesh case measures its first frame; a few more give its frame time.
    const int frames = name == "mesh" ? std::min(options.frames, 5) : options.frames;
    Show show(session.stage->environmentCount(), settings.rotationSpeed,
              ShowState{session.startEnvironment, settings.startRoughness, false, 0.0});
    if (name == "scene" || name == "mesh") {  // the first frame's work, one step at a time
        session.stage->preloadOne();
        step("environment");
        renderer.prepare(settings.startRoughness);
        step("program");
    }
    std::vector<double> frameMs;
    double cpuFirstDone = 0;
    for (int frame = 0; frame < frames; ++frame) {
        const double start = nowMs();
        if (name == "clear") {
            gl.ClearColor(0.1f, 0.1f, 0.1f, 1.0f);
            gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        } else if (name == "quad") {
            renderer.drawQuad(quadTexture, size);
        } else {
            session.stage->draw(show.state(), size);
            show.advance(1.0 / settings.fps);
        }
        if (frame == 0) step("first-draw-issued");
        gl.Finish();  // the frame is done only when the rasteriser is
        if (frame == 0) {
            step("first-frame");
            std::cout << "first-frame" << std::endl;
            cpuFirstDone = cpuMs();
            std::cout << "cpu-first-ms " << cpuFirstDone << std::endl;
        } else {
            frameMs.push_back(nowMs() - start);  // frame 0 includes one-off uploads
        }
    }
    std::cout << "renderer " << renderer.describe() << "\n";
    std::cout << "cpu-ms " << (frames > 1 ? (cpuMs() - cpuFirstDone) / (frames - 1) : 0.0) << "\n";
    std::cout << "median-ms " << median(frameMs) << std::endl;
    return 0;
}

}  // namespace spheremap
