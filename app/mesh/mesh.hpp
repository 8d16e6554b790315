// Triangle meshes: the procedural ones we ship and OBJ / glTF files through libraries.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace spheremap {

struct Vertex {
    glm::vec3 position;
    glm::vec3 normal;  // unit
    glm::vec2 uv;      // carries the roughness mask
};

struct Mesh {
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;  // triangles, counter-clockwise seen from outside
    bool closed = false;                 // closed meshes get back-face culling
};

// Unit sphere: `segments` around the y axis, `rings` from pole to pole. u follows the
// longitude (0..1 once around), v the latitude (0 at the south pole, 1 at the north).
Mesh makeSphere(int segments = 64, int rings = 32);

// Torus around the y axis: ring radius R, tube radius r. u around the ring, v around the tube.
Mesh makeTorus(float ringRadius = 1.0f, float tubeRadius = 0.4f, int ringSegments = 96,
               int tubeSegments = 32);

// (p,q) torus knot as a tube of radius tubeRadius; normals exact for the tube (the
// offset direction from the analytic curve, perpendicular to its analytic tangent).
// The curve lies on the torus with radii 1 and 0.5 around the y axis: p turns around the
// axis, q through the hole. u follows the curve, v goes around the tube.
Mesh makeTorusKnot(int p = 2, int q = 3, float tubeRadius = 0.35f, int curveSegments = 192,
                   int tubeSegments = 16);

// Loads .obj (tinyobjloader), .gltf and .glb (tinygltf). Missing normals are computed
// (area-weighted, smooth), missing UVs become a spherical projection. Throws InputError
// naming the file and the problem (missing file, bad index, no triangles, no visible area,
// over the vertex budget, a glTF URI outside the model's folder, ...).
Mesh loadMesh(const std::filesystem::path& path);

// Smooth, area-weighted vertex normals from the triangles, one per vertex (vertices at one
// position share theirs). Linear time.
std::vector<glm::vec3> smoothNormals(const Mesh& mesh);
void computeNormals(Mesh& mesh);  // the same, written into the mesh

// Moves the bounding-box centre to the origin and scales so the bounding sphere about it
// has radius 1: every mesh fits the same view.
// The centre of the mesh's bounding box and the largest distance of a vertex from it, in
// double: float coordinates near 3e38 overflow a float box.
struct BoundingSphere {
    glm::dvec3 centre{0.0};
    double radius = 0.0;
};
BoundingSphere boundingSphere(const Mesh& mesh);
void fitToUnitSphere(Mesh& mesh);

// "sphere", "torus", "torus-knot" make a procedural mesh; anything else is a file path.
Mesh makeNamedMesh(const std::string& nameOrPath);
bool isProceduralMesh(const std::string& nameOrPath);  // one of those three names

}  // namespace spheremap
