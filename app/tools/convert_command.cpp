// `spheremap convert INPUT... --output DIR|FILE`: reading the inputs, naming the outputs,
// the summary line, and the bench case.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>

#include "convert_command.hpp"
#include "decoder.hpp"
#include "errors.hpp"
#include "image_codec.hpp"
#include "log.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

PanoramaLayout parseLayout(const std::string& name)
{
    if (name == "auto") return PanoramaLayout::Auto;
    if (name == "equirect") return PanoramaLayout::Equirect;
    if (name == "cross") return PanoramaLayout::Cross;  // which way round: by shape
    if (name == "strip") return PanoramaLayout::Strip;
    if (name == "faces") return PanoramaLayout::Faces;
    if (name == "ball") return PanoramaLayout::MirrorBall;
    throw InputError("--layout " + name + ": expected auto, equirect, cross, strip, faces or ball");
}
// A name for the outputs: the input's stem, or a face pattern's without its {face}.
std::string outputStem(const std::string& input)
{
    std::string stem = fs::path(input).stem().string();
    if (const auto at = stem.find("{face}"); at != std::string::npos) stem.erase(at, 6);
    while (!stem.empty() && (stem.back() == '_' || stem.back() == '-' || stem.back() == '.')) stem.pop_back();
    while (!stem.empty() && (stem.front() == '_' || stem.front() == '-')) stem.erase(0, 1);
    return stem.empty() ? "world" : stem;
}

std::optional<BallCircle> parseBall(const std::optional<std::string>& text)
{
    if (!text) return std::nullopt;
    BallCircle ball;
    char c1 = 0, c2 = 0;
    std::istringstream in(*text);
    if (!(in >> ball.centre.x >> c1 >> ball.centre.y >> c2 >> ball.radius) || c1 != ',' || c2 != ',' || !(ball.radius > 0.0f))
        throw InputError("--ball " + *text + ": expected X,Y,R in photo pixels (centre and radius of the ball)");
    return ball;
}

}  // namespace


void addConvertOptions(CLI::App& command, ConvertRequest& r)
{
    command.add_option("inputs", r.inputs, "Panorama, cross, strip, {face} pattern, six faces or ball photo")->required();
    command.add_option("-o,--output", r.output, "Folder for NAME.png and NAME-blurred.png, or the sharp map's .png")->required();
    command.add_option("--size", r.options.size, "Side of both maps, 16 to " + std::to_string(kMaxDecodedSide) + " (default 1024)");
    command.add_option("--yaw", r.options.yawDegrees, "Degrees to the right the map centre looks")->check(CLI::Range(-360.0, 360.0));
    command.add_option("--pitch", r.options.pitchDegrees, "Degrees up the map centre looks")->check(CLI::Range(-90.0, 90.0));
    command.add_option("--roughness", r.options.roughnessDegrees, "Width of the rough layer's lobe, degrees (default 8)")
        ->check(CLI::Range(0.5, 90.0));
    command.add_option("--exposure", r.exposure, "HDR: EV (stops) or auto (log-average luminance to 0.18)");
    command.add_option("--layout", r.layout, "auto, equirect, cross, strip, faces or ball");
    command.add_option("--ball", r.ball, "Mirror ball: X,Y,R of its circle in photo pixels");
    command.add_option("--ball-distance", r.options.ballDistance,
                       "Mirror ball: camera distance from the ball's centre in ball radii (20 for a 10 cm ball from 1 m). "
                       "Without it the photo is taken as orthographic, which bends directions by up to asin(r/D) at the "
                       "rim (2.9 deg in that example)");
}

int runConvert(const ConvertRequest& request)
{
    ConvertRequest r = request;
    if (r.exposure != "auto") {
        char* end = nullptr;
        const float ev = std::strtof(r.exposure.c_str(), &end);
        if (end == r.exposure.c_str() || *end != '\0' || !std::isfinite(ev) || std::fabs(ev) > kMaxExposureEV)
            throw InputError("--exposure " + r.exposure + ": expected auto or a number of stops between -30 and 30");
        r.options.exposureEV = ev;
    }
    // The show's decoder reduces every map to kMaxDecodedSide on its longer side (what the
    // boards' GPUs show): a larger map is only slower and bigger (8192: ~56 s, 2.2 GB).
    if (r.options.size < 16 || r.options.size > kMaxDecodedSide)
        throw InputError("--size " + std::to_string(r.options.size) + ": expected 16 to " + std::to_string(kMaxDecodedSide) +
                         " (the show reduces every map to " + std::to_string(kMaxDecodedSide) +
                         " pixels on its longer side, so a larger one is only slower and bigger)");
    if (r.options.ballDistance != 0.0f && !(r.options.ballDistance > 1.01f && r.options.ballDistance < 1e6f))
        throw InputError("--ball-distance " + std::to_string(r.options.ballDistance) +
                         ": expected the camera's distance from the ball's centre in ball radii, above 1 (or 0: orthographic)");
    const PanoramaLayout layout = parseLayout(r.layout);
    const auto ball = parseBall(r.ball);
    // Six inputs are the six faces (+X -X +Y -Y +Z -Z) unless --layout names another
    // layout; otherwise each input (a {face} pattern included) is one world.
    std::vector<std::vector<std::string>> jobs;
    if (r.inputs.size() == 6 && (layout == PanoramaLayout::Faces || layout == PanoramaLayout::Auto)) {
        jobs.push_back(r.inputs);
    } else {
        for (const auto& input : r.inputs) jobs.push_back({input});
    }
    const bool toFile = fs::path(r.output).extension() == ".png";
    // Another picture's name is not a folder to make (maps/out.jpg became a folder of that name).
    if (const std::string ext = fs::path(r.output).extension().string();
        !toFile && !fs::is_directory(r.output) &&
        (ext == ".jpg" || ext == ".jpeg" || ext == ".exr" || ext == ".hdr" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp" || ext == ".tga" || ext == ".webp" || ext == ".ppm" || ext == ".gif"))
        throw InputError("--output " + r.output + ": the maps are PNG files; name a .png or a folder");
    if (toFile && jobs.size() > 1) throw InputError("--output " + r.output + ": several inputs need a folder, not one .png");
    for (const auto& job : jobs) {
        const auto start = std::chrono::steady_clock::now();
        const ConvertedLayers loaded = convertInputs(job, layout, ball, r.options);
        if (loaded.replacedPixels > 0)
            logWarning(job.front() + ": " + std::to_string(loaded.replacedPixels) +
                       " pixels were NaN, infinite or negative; set to 0");
        const float ev = loaded.exposureEV;
        const std::string stem = outputStem(job.front());
        const fs::path sharpPath = toFile ? fs::path(r.output) : fs::path(r.output) / (stem + ".png");
        const fs::path roughPath = sharpPath.parent_path() / (sharpPath.stem().string() + "-blurred.png");
        {  // PNG compression is serial: the two layers side by side (the module is loaded by now)
            std::exception_ptr failure;
            std::jthread rough([&] {
                try {
                    writeImage(roughPath, loaded.rough);
                } catch (...) {
                    failure = std::current_exception();
                }
            });
            writeImage(sharpPath, loaded.sharp);
            rough.join();
            if (failure) std::rethrow_exception(failure);
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        char exposure[64];
        if (loaded.hdr) std::snprintf(exposure, sizeof exposure, "exposure %+.2f EV%s", double(ev), r.options.exposureEV ? "" : " (auto)");
        else std::snprintf(exposure, sizeof exposure, "LDR, no exposure");
        std::printf("%s: %s %dx%d%s -> %s + %s, %dx%d, %s, roughness %g deg, %.2f s\n", job.front().c_str(),
                    layoutName(loaded.layout).c_str(), loaded.width, loaded.height, loaded.hdr ? " HDR" : "",
                    sharpPath.c_str(), roughPath.c_str(), r.options.size, r.options.size, exposure,
                    double(r.options.roughnessDegrees), seconds);
        std::fflush(stdout);
    }
    return 0;
}

}  // namespace spheremap
