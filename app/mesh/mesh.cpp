// Procedural meshes with analytic normals, and the normal / fitting helpers every mesh uses.
#include "mesh.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace spheremap {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTau = 2.0 * std::numbers::pi;

struct SurfacePoint {
    glm::dvec3 position;
    glm::dvec3 normal;
};

// A (cols + 1) x (rows + 1) vertex grid with uv = (i / cols, j / rows); the last column and
// row repeat the first so u and v reach exactly 1. pointAt(i, j) gives the surface there;
// its u and v directions must turn counter-clockwise about the outward normal
// (d/du x d/dv outward), which makes (a, b, c), (a, c, d) front faces.
template <class PointAt>
Mesh grid(int cols, int rows, PointAt pointAt)
{
    Mesh mesh;
    mesh.closed = true;
    mesh.vertices.reserve(std::size_t(cols + 1) * (rows + 1));
    for (int j = 0; j <= rows; ++j) {
        for (int i = 0; i <= cols; ++i) {
            const SurfacePoint s = pointAt(i, j);
            mesh.vertices.push_back({glm::vec3(s.position), glm::vec3(glm::normalize(s.normal)),
                                     glm::vec2(float(i) / float(cols), float(j) / float(rows))});
        }
    }
    auto at = [cols](int i, int j) { return std::uint32_t(j * (cols + 1) + i); };
    auto add = [&mesh](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        const glm::vec3 pa = mesh.vertices[a].position;
        const glm::vec3 e = glm::cross(mesh.vertices[b].position - pa, mesh.vertices[c].position - pa);
        if (glm::dot(e, e) == 0.0f) return;  // collapsed at a sphere pole: skip, it draws nothing
        mesh.indices.insert(mesh.indices.end(), {a, b, c});
    };
    for (int j = 0; j < rows; ++j) {
        for (int i = 0; i < cols; ++i) {
            add(at(i, j), at(i + 1, j), at(i + 1, j + 1));
            add(at(i, j), at(i + 1, j + 1), at(i, j + 1));
        }
    }
    return mesh;
}

// Angle of grid step k of n, wrapped so the seam copy has bit-identical positions.
double turn(int k, int n) { return kTau * double(k % n) / double(n); }

void require(bool ok, const char* what)
{
    if (!ok) throw std::invalid_argument(what);
}

}  // namespace

Mesh makeSphere(int segments, int rings)
{
    require(segments >= 3 && rings >= 2, "makeSphere: needs segments >= 3 and rings >= 2");
    return grid(segments, rings, [&](int i, int j) {
        if (j == 0 || j == rings) {
            // Exact poles, so the cap triangles collapse cleanly and get dropped.
            const glm::dvec3 pole(0.0, j == 0 ? -1.0 : 1.0, 0.0);
            return SurfacePoint{pole, pole};
        }
        const double theta = turn(i, segments);
        const double phi = kPi * double(j) / double(rings) - 0.5 * kPi;
        const glm::dvec3 n(std::cos(phi) * std::cos(theta), std::sin(phi), -std::cos(phi) * std::sin(theta));
        return SurfacePoint{n, n};
    });
}

Mesh makeTorus(float ringRadius, float tubeRadius, int ringSegments, int tubeSegments)
{
    require(ringSegments >= 3 && tubeSegments >= 3, "makeTorus: needs at least 3 segments");
    require(tubeRadius > 0.0f && tubeRadius < ringRadius, "makeTorus: needs 0 < tube < ring radius");
    return grid(ringSegments, tubeSegments, [&](int i, int j) {
        const double theta = turn(i, ringSegments);
        const double phi = turn(j, tubeSegments);
        const glm::dvec3 n(std::cos(phi) * std::cos(theta), std::sin(phi), -std::cos(phi) * std::sin(theta));
        const glm::dvec3 centre(std::cos(theta), 0.0, -std::sin(theta));
        return SurfacePoint{double(ringRadius) * centre + double(tubeRadius) * n, n};
    });
}

Mesh makeTorusKnot(int p, int q, float tubeRadius, int curveSegments, int tubeSegments)
{
    require(p != 0 || q != 0, "makeTorusKnot: p and q cannot both be 0");
    require(curveSegments >= 3 && tubeSegments >= 3, "makeTorusKnot: needs at least 3 segments");
    require(tubeRadius > 0.0f, "makeTorusKnot: needs a positive tube radius");
    // The curve lies on a torus with ring radius 1 and tube radius 0.5 around the y axis:
    // p turns around the axis, q through the hole.
    constexpr double R = 1.0, a = 0.5;
    const double dp = p, dq = q, r = tubeRadius;
    return grid(curveSegments, tubeSegments, [&](int i, int j) {
        const double t = turn(i, curveSegments);
        const double cp = std::cos(dp * t), sp = std::sin(dp * t);
        const double cq = std::cos(dq * t), sq = std::sin(dq * t);
        const double rho = R + a * cq, rho1 = -a * dq * sq, rho2 = -a * dq * dq * cq;
        const glm::dvec3 c(rho * cp, a * sq, -rho * sp);
        const glm::dvec3 c1(rho1 * cp - rho * dp * sp, a * dq * cq, -(rho1 * sp + rho * dp * cp));
        const glm::dvec3 c2(rho2 * cp - 2.0 * rho1 * dp * sp - rho * dp * dp * cp, -a * dq * dq * sq,
                            -(rho2 * sp + 2.0 * rho1 * dp * cp - rho * dp * dp * sp));
        // Frenet frame from the analytic derivatives: exact and periodic, so the seam closes.
        const glm::dvec3 T = glm::normalize(c1);
        const glm::dvec3 B = glm::normalize(glm::cross(c1, c2));
        const glm::dvec3 N = glm::cross(B, T);
        // cos N - sin B (not + sin B) keeps d/dt x d/dphi outward.
        const double phi = turn(j, tubeSegments);
        const glm::dvec3 n = std::cos(phi) * N - std::sin(phi) * B;
        return SurfacePoint{c + r * n, n};
    });
}

namespace {

// Groups the vertices by position: groupOf[i] is the same for vertices at the same place
// (bit for bit, -0 taken as 0); returns the number of groups. An open-addressing table of
// representatives: linear time, a few MB, no sorting.
std::size_t groupByPosition(const std::vector<Vertex>& vertices, std::vector<std::uint32_t>& groupOf)
{
    auto bits = [](float f) { return std::bit_cast<std::uint32_t>(f == 0.0f ? 0.0f : f); };
    auto key = [&](const glm::vec3& p) { return std::array<std::uint32_t, 3>{bits(p.x), bits(p.y), bits(p.z)}; };
    constexpr std::uint32_t kEmpty = UINT32_MAX;
    const std::size_t slots = std::bit_ceil(std::max<std::size_t>(16, 2 * vertices.size()));  // at most half full
    std::vector<std::uint32_t> representative(slots, kEmpty);
    groupOf.resize(vertices.size());
    std::size_t groups = 0;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
        const auto k = key(vertices[i].position);
        std::size_t slot = std::size_t((k[0] * 0x9E3779B185EBCA87ull ^ k[1] * 0xC2B2AE3D27D4EB4Full ^
                                        k[2] * 0x165667B19E3779F9ull) >> 24);
        for (;; ++slot) {
            std::uint32_t& r = representative[slot & (slots - 1)];
            if (r == kEmpty) {
                r = std::uint32_t(i);
                groupOf[i] = std::uint32_t(groups++);
                break;
            }
            if (key(vertices[r].position) == k) {
                groupOf[i] = groupOf[r];
                break;
            }
        }
    }
    return groups;
}

}  // namespace

std::vector<glm::vec3> smoothNormals(const Mesh& mesh)
{
    // Vertices at one position (UV seams, split OBJ corners) share a normal, so seams do
    // not show as creases in the reflection. Sums are in double, so coordinates near the
    // float limit do not overflow.
    std::vector<std::uint32_t> groupOf;
    const std::size_t groups = groupByPosition(mesh.vertices, groupOf);
    std::vector<glm::dvec3> sums(groups, glm::dvec3(0.0));
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const std::uint32_t ia = mesh.indices[t], ib = mesh.indices[t + 1], ic = mesh.indices[t + 2];
        const glm::dvec3 a(mesh.vertices[ia].position);
        const glm::dvec3 n = glm::cross(glm::dvec3(mesh.vertices[ib].position) - a,
                                        glm::dvec3(mesh.vertices[ic].position) - a);  // |n| = twice the area
        for (std::uint32_t i : {ia, ib, ic}) sums[groupOf[i]] += n;
    }
    std::vector<glm::vec3> normals(mesh.vertices.size());
    for (std::size_t i = 0; i < normals.size(); ++i) {
        const glm::dvec3 sum = sums[groupOf[i]];
        const double length = glm::length(sum);
        // A vertex on no real triangle never lights anything; any unit vector will do.
        normals[i] = length > 0.0 && std::isfinite(length) ? glm::vec3(sum / length) : glm::vec3(0.0f, 0.0f, 1.0f);
    }
    return normals;
}

void computeNormals(Mesh& mesh)
{
    const std::vector<glm::vec3> normals = smoothNormals(mesh);
    for (std::size_t i = 0; i < normals.size(); ++i) mesh.vertices[i].normal = normals[i];
}

BoundingSphere boundingSphere(const Mesh& mesh)
{
    if (mesh.vertices.empty()) return {};
    glm::dvec3 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
    for (const Vertex& v : mesh.vertices) {
        lo = glm::min(lo, glm::dvec3(v.position));
        hi = glm::max(hi, glm::dvec3(v.position));
    }
    BoundingSphere sphere{0.5 * (lo + hi), 0.0};
    for (const Vertex& v : mesh.vertices)
        sphere.radius = std::max(sphere.radius, glm::length(glm::dvec3(v.position) - sphere.centre));
    return sphere;
}

void fitToUnitSphere(Mesh& mesh)
{
    if (mesh.vertices.empty()) return;
    const auto [centre, radius] = boundingSphere(mesh);
    const double scale = radius > 0.0 ? 1.0 / radius : 1.0;  // a single point: centred, nothing to scale
    for (Vertex& v : mesh.vertices) v.position = glm::vec3((glm::dvec3(v.position) - centre) * scale);
}

bool isProceduralMesh(const std::string& nameOrPath)
{
    return nameOrPath == "sphere" || nameOrPath == "torus" || nameOrPath == "torus-knot";
}

Mesh makeNamedMesh(const std::string& nameOrPath)
{
    // The procedural UVs run 0..1 once around each direction; repeating them along the
    // longer one keeps the roughness mask's blobs roughly round on the surface.
    glm::vec2 uvRepeat{1.0f, 1.0f};
    Mesh mesh;
    if (nameOrPath == "sphere") {
        mesh = makeSphere();
        uvRepeat = {2.0f, 1.0f};  // equator twice the meridian
    } else if (nameOrPath == "torus") {
        mesh = makeTorus();
        uvRepeat = {3.0f, 1.0f};  // ring 1.0 around, tube 0.4
    } else if (nameOrPath == "torus-knot") {
        mesh = makeTorusKnot();
        uvRepeat = {8.0f, 1.0f};  // the knot's curve is ~8 tube circumferences long
    } else {
        mesh = loadMesh(nameOrPath);
    }
    for (Vertex& v : mesh.vertices) v.uv *= uvRepeat;
    fitToUnitSphere(mesh);
    return mesh;
}

}  // namespace spheremap
