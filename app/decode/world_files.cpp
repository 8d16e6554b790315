// Worlds read from files: a panorama, cube cross, strip, six faces or a mirror-ball
// photo, decoded (in the decoder child when confined) and converted (world/convert.hpp);
// the settings' panoramas through the texture cache.
#include "world_files.hpp"

#include <algorithm>
#include <cstdio>

#include "decoder.hpp"
#include "errors.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace fs = std::filesystem;

namespace {

const char* const kShapes =
    "spheremap convert understands 2:1 equirectangular, 4:3 or 3:4 cube crosses, 6:1 or 1:6 strips, "
    "six faces ({face} or six files) and square mirror-ball photos (or --ball X,Y,R)";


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

// What the conversion depends on besides the file: change "convert-v2" when the code's
// output changes (v2: values near the float's largest made black maps under v1, and
// such entries must not be shown again).
std::string conversionVariant(const ConvertOptions& o, const char* layer)
{
    char text[160];
    char exposure[32] = "auto";
    if (o.exposureEV) std::snprintf(exposure, sizeof exposure, "%.3f", double(*o.exposureEV));
    std::snprintf(text, sizeof text, "convert-v2 %s size=%d exposure=%s yaw=%.3f pitch=%.3f roughness=%.3f", layer, o.size,
                  exposure, double(o.yawDegrees), double(o.pitchDegrees), double(o.roughnessDegrees));
    return text;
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

PanoramaLayers loadPanorama(const std::filesystem::path& file, const ConvertOptions& options)
{
    const std::filesystem::path folder = textureCacheFolder();
    const std::string sharpKey = folder.empty() ? std::string{} : textureCacheKey(file, conversionVariant(options, "sharp"));
    const std::string roughKey = folder.empty() ? std::string{} : textureCacheKey(file, conversionVariant(options, "rough"));
    auto sharp = readCachedTexture(folder, sharpKey);
    auto rough = readCachedTexture(folder, roughKey);
    if (sharp && rough) return {std::move(*sharp), std::move(*rough), false, 0};
    ConvertedLayers layers = convertInputs({file.string()}, PanoramaLayout::Auto, std::nullopt, options);
    writeCachedTexture(folder, sharpKey, layers.sharp);
    writeCachedTexture(folder, roughKey, layers.rough);
    return {std::move(layers.sharp), std::move(layers.rough), true, layers.replacedPixels};
}

}  // namespace spheremap
