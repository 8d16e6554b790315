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

#include "convert.hpp"
#include "decoder.hpp"
#include "errors.hpp"
#include "image_codec.hpp"
#include "log.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

const char* const kShapes =
    "spheremap convert understands 2:1 equirectangular, 4:3 or 3:4 cube crosses, 6:1 or 1:6 strips, "
    "six faces ({face} or six files) and square mirror-ball photos (or --ball X,Y,R)";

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

// The --layout word for a layout, for messages.
const char* layoutFlag(PanoramaLayout layout)
{
    switch (layout) {
    case PanoramaLayout::Equirect: return "equirect";
    case PanoramaLayout::CrossHorizontal:
    case PanoramaLayout::CrossVertical:
    case PanoramaLayout::Cross: return "cross";
    case PanoramaLayout::StripHorizontal:
    case PanoramaLayout::StripVertical:
    case PanoramaLayout::Strip: return "strip";
    case PanoramaLayout::Faces: return "faces";
    case PanoramaLayout::MirrorBall: return "ball";
    default: return "auto";
    }
}

// A layout with its shape: "equirectangular 2:1", "cube cross 4:3", "mirror ball 1:1".
std::string shapeName(PanoramaLayout layout)
{
    const std::string name = layoutName(layout);
    return name.find(':') == std::string::npos ? name + " " + layoutAspect(layout) : name;
}

// The layout an image is converted as: the one asked for if the picture's shape fits it
// (layoutFits, the rule the shape is recognised by), a cross or a strip the way round
// that fits, or the one its shape has; anything else is refused in one line.
PanoramaLayout chooseLayout(const std::string& name, int width, int height, PanoramaLayout asked, bool ball)
{
    const PanoramaLayout byShape = layoutFromShape(width, height);
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    if (ball && asked != PanoramaLayout::Auto && asked != PanoramaLayout::MirrorBall)
        throw InputError(name + ": --ball gives a mirror ball's circle, and --layout " + layoutFlag(asked) +
                         " is not a mirror ball; leave out one of them");
    if (ball) return PanoramaLayout::MirrorBall;  // any shape: the circle says where the ball is
    if (asked == PanoramaLayout::Auto) {
        if (byShape == PanoramaLayout::Auto) throw InputError(name + ": a " + size + " image is no layout spheremap knows; " + kShapes);
        return byShape;
    }
    if (layoutFits(asked, width, height)) {
        if (asked == PanoramaLayout::Cross || asked == PanoramaLayout::Strip) return byShape;  // the way round that fits
        return asked;
    }
    const std::string needs = asked == PanoramaLayout::MirrorBall
                                  ? "1:1 (a photo cropped square to the ball; otherwise give --ball X,Y,R)"
                                  : layoutAspect(asked) + " (" + layoutName(asked) + ")";
    const std::string fits = byShape == PanoramaLayout::Auto
                                 ? std::string("it fits no layout: ") + kShapes
                                 : "it fits " + shapeName(byShape) + " (--layout " + layoutFlag(byShape) + " or auto)";
    throw InputError(name + ": " + size + " does not fit --layout " + layoutFlag(asked) + ", which needs " + needs + "; " + fits);
}

// Six face files: one {face} pattern, tried with the usual spellings, or six names.
std::array<fs::path, 6> facePaths(const std::vector<std::string>& inputs)
{
    std::array<fs::path, 6> paths;
    if (inputs.front().find("{face}") == std::string::npos) {
        if (inputs.size() != 6) throw InputError(inputs.front() + ": --layout faces needs six files (+X -X +Y -Y +Z -Z) or a {face} pattern");
        for (std::size_t i = 0; i < 6; ++i) paths[i] = inputs[i];
        return paths;
    }
    const std::string& pattern = inputs.front();
    const std::array<std::array<const char*, 6>, 4> spellings{{
        {"px", "nx", "py", "ny", "pz", "nz"},
        {"posx", "negx", "posy", "negy", "posz", "negz"},
        {"+x", "-x", "+y", "-y", "+z", "-z"},
        {"right", "left", "top", "bottom", "front", "back"},
    }};
    const auto named = [&](const char* face) {
        std::string path = pattern;
        path.replace(path.find("{face}"), 6, face);
        return fs::path(path);
    };
    for (const auto& names : spellings) {
        std::error_code error;
        if (!fs::exists(named(names[0]), error)) continue;
        for (std::size_t i = 0; i < 6; ++i) {
            paths[i] = named(names[i]);
            if (!fs::exists(paths[i], error))
                throw InputError(paths[i].string() + ": missing cube face " + kFaceNames[i] + " of " + pattern +
                                 " (all six are needed: " + names[0] + " " + names[1] + " " + names[2] + " " + names[3] +
                                 " " + names[4] + " " + names[5] + ")");
        }
        return paths;
    }
    throw InputError(pattern + ": no face files found (expected {face} to be px/nx/py/ny/pz/nz, posx..., +x... or right/left/top/bottom/front/back)");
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

struct Loaded {
    std::unique_ptr<Environment> world;
    PanoramaLayout layout = PanoramaLayout::Auto;
    bool hdr = false;
    int width = 0, height = 0;
    long replaced = 0;
};

// The command decodes in this process (the user's own file, and the bench's 3 s); the
// kiosk's settings decode in the confined child like every other image. A file with not
// one usable pixel is refused here, in one line; `replaced` counts those set to 0.
FloatImage readInput(const fs::path& path, bool confined, long& replaced)
{
    FloatImage image = confined ? decodeFloatImageAtArmsLength(path) : loadFloatImage(path);
    if (image.hdr) {
        const long bad = sanitizeHdr(image);
        if (bad > 0 && std::size_t(bad) * 3 == image.rgb.size())
            throw InputError(path.string() + ": every pixel is NaN, infinite or negative; there is no picture in it (re-export it)");
        replaced += bad;
    } else {
        decodeSrgb(image);
    }
    return image;
}

// Whether any pixel holds light (after sanitizeHdr: no NaN, nothing negative).
bool holdsLight(const FloatImage& image)
{
    return std::any_of(image.rgb.begin(), image.rgb.end(), [](float v) { return v > 0.0f; });
}

// A world black everywhere would make black maps: refused, in one line, instead.
void refuseBlack(const std::string& name, const std::string& what, long replaced)
{
    std::string line = name + ": " + what + " black everywhere";
    if (replaced > 0) line += " once its " + std::to_string(replaced) + " NaN, infinite or negative pixels are set to 0";
    throw InputError(line + "; the maps would be black (check the file's exposure, or re-export it)");
}

Loaded loadWorld(const std::vector<std::string>& inputs, PanoramaLayout layout, const std::optional<BallCircle>& ball,
                 float ballDistance, bool confined)
{
    Loaded loaded;
    long replaced = 0;
    const std::string& name = inputs.front();
    if (layout == PanoramaLayout::Faces || inputs.size() == 6 || name.find("{face}") != std::string::npos) {
        if (layout != PanoramaLayout::Auto && layout != PanoramaLayout::Faces)
            throw InputError(name + ": six cube faces do not go with --layout " + layoutFlag(layout) +
                             "; leave out --layout or give --layout faces");
        if (ball) throw InputError(name + ": --ball gives a mirror ball's circle, not six cube faces; leave it out");
        std::array<FloatImage, 6> faces;
        const auto paths = facePaths(inputs);
        bool light = false;
        for (std::size_t i = 0; i < 6; ++i) {
            faces[i] = readInput(paths[i], confined, replaced);
            if (faces[i].width != faces[i].height || faces[i].width != faces[0].width)
                throw InputError(paths[i].string() + ": cube face " + kFaceNames[i] + " is " + std::to_string(faces[i].width) +
                                 "x" + std::to_string(faces[i].height) + "; all six must be square and of one size");
            light = light || holdsLight(faces[i]);
        }
        if (!light) refuseBlack(name, "all six faces are", replaced);
        loaded.layout = PanoramaLayout::Faces;
        loaded.width = faces[0].width, loaded.height = faces[0].height, loaded.hdr = faces[0].hdr;
        loaded.world = cubeEnvironment(std::move(faces));
    } else {
        FloatImage image = readInput(name, confined, replaced);
        loaded.width = image.width, loaded.height = image.height, loaded.hdr = image.hdr;
        loaded.layout = chooseLayout(name, image.width, image.height, layout, ball.has_value());
        // The ball is found automatically only in a photo cropped square to it (chooseLayout
        // made sure): centre in the middle, radius half the side.
        const BallCircle circle =
            ball.value_or(BallCircle{{image.width / 2.0f, image.height / 2.0f}, std::min(image.width, image.height) / 2.0f});
        if (loaded.layout == PanoramaLayout::MirrorBall &&
            (circle.centre.x - circle.radius < -0.5f || circle.centre.y - circle.radius < -0.5f ||
             circle.centre.x + circle.radius > image.width + 0.5f || circle.centre.y + circle.radius > image.height + 0.5f))
            throw InputError(name + ": the ball's circle (--ball) reaches outside the " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " photo; give a centre and radius inside it");
        if (!holdsLight(image)) refuseBlack(name, "the picture is", replaced);  // after what is wrong with its shape
        switch (loaded.layout) {
        case PanoramaLayout::Equirect: loaded.world = equirectEnvironment(std::move(image)); break;
        case PanoramaLayout::MirrorBall: loaded.world = mirrorBallEnvironment(image, circle, ballDistance); break;
        default: loaded.world = cubeEnvironment(facesFromLayout(image, loaded.layout)); break;
        }
    }
    loaded.replaced = replaced;
    return loaded;
}

}  // namespace

ConvertedLayers convertInputs(const std::vector<std::string>& inputs, PanoramaLayout layout,
                              const std::optional<BallCircle>& ball, const ConvertOptions& options)
{
    const Loaded loaded = loadWorld(inputs, layout, ball, options.ballDistance, options.confinedDecode);
    ConvertedLayers out;
    out.layout = loaded.layout, out.hdr = loaded.hdr, out.width = loaded.width, out.height = loaded.height;
    out.replacedPixels = loaded.replaced;
    // One float map (12 bytes a texel) at a time: the sharp one is encoded and gone before
    // the rough one is made.
    {
        const LinearMap sharp = renderSharpMap(*loaded.world, options);
        out.exposureEV = loaded.hdr ? options.exposureEV.value_or(autoExposureEV(sharp)) : 0.0f;
        out.sharp = encodeMap(sharp, loaded.hdr, out.exposureEV);
    }
    out.rough = encodeMap(renderRoughMap(*loaded.world, options), loaded.hdr, out.exposureEV);
    return out;
}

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
