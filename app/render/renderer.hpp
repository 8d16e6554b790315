// Draws the scene with GLES2: the turning object, sphere-mapped per fragment.
#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "camera.hpp"
#include "gl_api.hpp"
#include "gl_objects.hpp"
#include "mesh.hpp"

namespace spheremap {

// One environment on the GPU: the sharp layer and the blurred one roughness mixes in.
struct GpuEnvironment {
    Texture sharp;
    Texture blurred;
};

class Renderer {
public:
    // forceMediump: use the fallback a GPU without fragment highp gets (for tests).
    explicit Renderer(const GlApi& gl, bool forceMediump = false);

    void setMesh(const Mesh& mesh);
    void setMask(const Image& mask);  // the roughness mask, mapped through the mesh UVs
    // Builds the object program draw() will use, if not built yet.
    void prepare(bool roughness);
    void draw(const View& view, const GpuEnvironment& environment, bool roughness,
              glm::ivec2 viewport, glm::vec3 background);
    // A fullscreen textured quad: the benchmark's floor.
    void drawQuad(const Texture& texture, glm::ivec2 viewport);

    const GlApi& gl() const { return gl_; }
    bool highPrecision() const { return highPrecision_; }
    std::string describe() const;  // renderer, version and precision, for logs

private:
    struct ObjectProgram {
        Program program;
        GLint modelView, projection, normalMatrix, orthographic;
    };
    ObjectProgram makeObjectProgram(bool roughness) const;
    void bindMesh() const;

    const GlApi& gl_;
    bool highPrecision_ = false;
    std::string defines_;  // prepended to every object program
    // Programs are built on first use: each costs start-up time on a software rasteriser.
    std::optional<ObjectProgram> mirror_;  // one fetch: the common case
    std::optional<ObjectProgram> rough_;   // sharp + blurred + mask
    Program quad_;
    Buffer quadVertices_;
    Buffer vertices_;
    Buffer indices_;
    GLsizei indexCount_ = 0;
    GLenum indexType_ = GL_UNSIGNED_SHORT;
    bool cullBackFaces_ = false;
    Texture mask_;
};

}  // namespace spheremap
