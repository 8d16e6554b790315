// Converting a world: a panorama (equirectangular, cube cross, six faces, strip) or a
// mirror-ball photo, LDR or HDR, to a sphere map and its rough layer. The command
// (`spheremap convert`) is tools/convert_command.hpp.
//
// Directions. The world is given in the eye space of the map (app/world/sphere_map.hpp): at yaw
// and pitch 0, +z is the direction the centre of the map shows (what faces the camera),
// +y is up and -z is the rim. A panorama is what an observer standing at the object sees:
//   equirectangular: the image centre looks along +z; longitude grows to the observer's
//     right (towards -x), u = 1/2 + atan2(-x, z) / 2pi; latitude up is the top row,
//     v = 1/2 + asin(y) / pi (v = 1 the top row of the file);
//   cube faces: OpenGL cube-map faces (the major-axis table of the GL spec, t = 0 the top
//     row of the file) in cube space q = (-x, y, z), so the +Z face is the front (the
//     panorama's centre) and a cross is the usual unfolded cube seen from inside;
//   mirror ball: the photo of a ball seen from the camera already is a sphere map of the
//     camera's world (orthographic approximation), so a direction d is looked up at
//     sphereMapUV(d) inside the ball's circle; with a camera distance D (ball radii), the
//     ball point that reflects the camera's ray into d is found instead and projected
//     through the pinhole.
// --yaw turns the observer to the right, --pitch up: the map centre shows the panorama's
// direction at longitude yaw, latitude pitch.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "image.hpp"

namespace spheremap {

// Cross and Strip: a cross or a strip asked for (--layout cross|strip), either way round,
// which one by the picture's shape.
enum class PanoramaLayout { Auto, Equirect, CrossHorizontal, CrossVertical, StripHorizontal, StripVertical, Faces, MirrorBall, Cross, Strip };

// The layout name for messages ("equirectangular", "cube cross 4:3", ...).
std::string layoutName(PanoramaLayout layout);
// The shape a layout needs, for messages: "2:1", "4:3 or 3:4" (Cross), "1:1" (ball), ...
std::string layoutAspect(PanoramaLayout layout);
// The one shape rule, for the layout found from the shape and for one asked for alike: a
// layout of a x b cells fits a width x height picture when the cell side measured across
// (width / a) and down (height / b) differ by at most a pixel or 1 % (a resize, or
// the decoder's reduction of a large file, rounds each side by a pixel); a mirror-ball
// photo, cropped square by hand, by 2 %. Cross and Strip fit either way round; Auto and
// Faces fit nothing here.
bool layoutFits(PanoramaLayout layout, int width, int height);
// The layout an image of this shape has, or Auto if none: 2:1, 4:3, 3:4, 6:1, 1:6, 1:1
// (ball), by layoutFits.
PanoramaLayout layoutFromShape(int width, int height);

// The mirror ball's circle in photo pixels (x right, y down from the top-left corner).
struct BallCircle {
    glm::vec2 centre{0.0f};
    float radius = 0.0f;
};

// Float RGB image with a box mip pyramid: trilinear lookups by footprint.
class Pyramid {
public:
    explicit Pyramid(FloatImage base);
    // Linear RGB at (u, v) in [0,1]^2 (v = 0 the bottom row), level of detail `lod` (0 = base,
    // fractional between levels); u wraps when `wrapU`, else clamps.
    glm::vec3 sample(float u, float v, float lod, bool wrapU) const;
    int width() const { return levels_.front().width; }
    int height() const { return levels_.front().height; }

private:
    glm::vec3 bilinear(const FloatImage& level, float u, float v, bool wrapU) const;
    std::vector<FloatImage> levels_;
};

// An environment in linear light: radiance by world direction, filtered over a footprint.
class Environment {
public:
    virtual ~Environment() = default;
    // Mean radiance around unit direction `d` over a footprint of about `angle` radians across.
    virtual glm::vec3 radiance(glm::vec3 d, float angle) const = 0;
};

// Cube-map face order, as GL numbers them: +X, -X, +Y, -Y, +Z, -Z.
inline constexpr std::array<const char*, 6> kFaceNames{"px", "nx", "py", "ny", "pz", "nz"};

std::unique_ptr<Environment> equirectEnvironment(FloatImage image);
// Six square faces of one size, in kFaceNames order, each as read from its file.
std::unique_ptr<Environment> cubeEnvironment(std::array<FloatImage, 6> faces);
// Cuts the six faces out of a cross or a strip (layout says which), of the side that fits
// inside the picture (a picture a pixel or two off the shape loses those pixels).
std::array<FloatImage, 6> facesFromLayout(const FloatImage& image, PanoramaLayout layout);
// `distance`: the camera's distance from the ball's centre in ball radii (> 1), for a
// perspective photo; 0 reads the photo as orthographic (a sphere map as it is).
std::unique_ptr<Environment> mirrorBallEnvironment(const FloatImage& photo, BallCircle circle, float distance = 0.0f);

// Direction <-> cube face texel, in the conventions above (for tests and the cube source):
// face index, and (s, t) in [0,1] with t = 0 the top row of the face's file.
struct FaceTexel {
    int face;
    glm::vec2 st;
};
FaceTexel cubeFaceTexel(glm::vec3 d);
glm::vec3 cubeFaceDirection(int face, glm::vec2 st);
// Direction <-> equirectangular (u, v), v = 1 the top row of the file.
glm::vec2 equirectUV(glm::vec3 d);
glm::vec3 equirectDirection(glm::vec2 uv);

struct ConvertOptions {
    int size = 1024;             // side of both output maps: 16 to kMaxDecodedSide (what the show uses)
    float yawDegrees = 0.0f;     // what the map centre shows: panorama longitude...
    float pitchDegrees = 0.0f;   // ...and latitude
    float roughnessDegrees = 8.0f;  // the lobe's angular width (sigma)
    std::optional<float> exposureEV;  // HDR only; empty: auto
    float ballDistance = 0.0f;   // mirror ball: camera distance in ball radii; 0: orthographic
    int threads = 0;             // 0: by the machine
    bool confinedDecode = false;  // decode in the confined child (app/decode/decoder.hpp): the kiosk's settings
};

// Linear RGB sphere map, rows bottom-up (t = 0 first), `size` x `size`.
struct LinearMap {
    int size = 0;
    std::vector<glm::vec3> texels;
    glm::vec3& at(int x, int y) { return texels[std::size_t(y) * size + x]; }
    const glm::vec3& at(int x, int y) const { return texels[std::size_t(y) * size + x]; }
};

// World direction of eye-space direction r for these yaw and pitch.
glm::vec3 worldDirection(glm::vec3 r, float yawDegrees, float pitchDegrees);

// The sharp layer: each texel is the environment integrated over its footprint (see
// convert_map.cpp); outside the disc, the rim's direction (-z), as bakeSphereMap does.
LinearMap renderSharpMap(const Environment& world, const ConvertOptions& options);
// The rough layer: the environment convolved with a normalised lobe exp((cos a - 1) /
// sigma^2) around each direction, sigma = roughnessDegrees; computed on a small cube.
LinearMap renderRoughMap(const Environment& world, const ConvertOptions& options);
// The same convolution brute force, on every texel of `map` itself (the reference for tests).
LinearMap convolveBruteForce(const LinearMap& map, float roughnessDegrees, int outputSize);

// Exposure: 2^EV multiplies linear radiance, EV within +-kMaxExposureEV (what --exposure
// takes). Auto: EV = log2(0.18 / Lavg), Lavg the solid-angle-weighted log-average
// luminance exp(mean(ln(1e-4 + Y))) over the sharp map, summed in double (texels that are
// not finite are left out), clamped to that range.
inline constexpr float kMaxExposureEV = 30.0f;
float autoExposureEV(const LinearMap& sharp);
// The tone curve for HDR after exposure: Narkowicz's fit of the ACES filmic curve per
// channel, f(x) = x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), clamped to [0, 1]; then sRGB.
// It reaches 1 at x = 7.24: any larger x (infinity included) is 1, NaN is 0.
float toneCurve(float x);
// The sRGB encode (IEC 61966-2-1) of linear light, clamped to [0, 1].
float encodeSrgb(float linear);
// Linear map to 8-bit sRGB: HDR through exposure and the tone curve, LDR encoded unchanged.
Image encodeMap(const LinearMap& map, bool hdr, float exposureEV);

// The brightest linear value conversion keeps: far above any real radiance (the sun is
// ~1.6e9 cd/m^2), far enough below the float's largest (3.4e38) that the filters' sums of
// up to thousands of texels cannot overflow to infinity.
inline constexpr float kMaxRadiance = 1e30f;
// HDR pixels that are NaN, infinite or negative are set to 0; returns how many were.
// Finite values above kMaxRadiance are clamped to it (not counted: they are light).
long sanitizeHdr(FloatImage& image);
// 0..1 sRGB-encoded samples (an LDR file) to linear light, in place.
void decodeSrgb(FloatImage& image);

}  // namespace spheremap
