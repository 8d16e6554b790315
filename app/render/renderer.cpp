#include "renderer.hpp"

#include <cstddef>
#include <stdexcept>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "program_cache.hpp"
#include "texture_cache.hpp"

namespace spheremap {

namespace {

// Texture units, fixed for the life of the renderer.
constexpr GLint kEnvironmentUnit = 0, kBlurredUnit = 1, kMaskUnit = 2, kQuadUnit = 0;

bool fragmentHighpAvailable(const GlApi& gl)
{
    GLint range[2] = {0, 0}, precision = 0;
    gl.GetShaderPrecisionFormat(GL_FRAGMENT_SHADER, GL_HIGH_FLOAT, range, &precision);
    return precision > 0;  // 0 means highp is not supported in fragment shaders
}

}  // namespace

Renderer::Renderer(const GlApi& gl, bool forceMediump)
    : gl_(gl), highPrecision_(fragmentHighpAvailable(gl) && !forceMediump),
      defines_(forceMediump ? "#define FORCE_MEDIUMP 1\n" : "")
{
    setMask(Image(1, 1));  // no mask yet: all polished
}

Renderer::ObjectProgram Renderer::makeObjectProgram(bool roughness) const
{
    ObjectProgram p{buildCachedProgram(gl_, textureCacheFolder(), "object.vert", "object.frag",
                                       defines_ + (roughness ? "#define ROUGHNESS 1\n" : "")),
                    0, 0, 0, 0};
    const GLuint id = p.program.get();
    p.modelView = gl_.GetUniformLocation(id, "u_modelView");
    p.projection = gl_.GetUniformLocation(id, "u_projection");
    p.normalMatrix = gl_.GetUniformLocation(id, "u_normalMatrix");
    p.orthographic = gl_.GetUniformLocation(id, "u_orthographic");
    gl_.UseProgram(id);
    gl_.Uniform1i(gl_.GetUniformLocation(id, "u_environment"), kEnvironmentUnit);
    if (roughness) {
        gl_.Uniform1i(gl_.GetUniformLocation(id, "u_blurred"), kBlurredUnit);
        gl_.Uniform1i(gl_.GetUniformLocation(id, "u_mask"), kMaskUnit);
    }
    return p;
}

void Renderer::setMesh(const Mesh& mesh)
{
    GLuint name = 0;
    gl_.GenBuffers(1, &name);
    vertices_ = Buffer(gl_, name);
    gl_.GenBuffers(1, &name);
    indices_ = Buffer(gl_, name);

    // ES 2.0 guarantees 16-bit indices only; 32-bit ones need OES_element_index_uint,
    // and without it a large mesh is drawn unindexed.
    const bool fits16 = mesh.vertices.size() <= 65536;
    const bool has32 = gl_.hasExtension("GL_OES_element_index_uint");
    std::vector<Vertex> unindexed;
    gl_.BindBuffer(GL_ARRAY_BUFFER, vertices_.get());
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.get());
    if (fits16) {
        const std::vector<GLushort> shorts(mesh.indices.begin(), mesh.indices.end());
        gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(shorts.size() * sizeof(GLushort)), shorts.data(), GL_STATIC_DRAW);
        indexType_ = GL_UNSIGNED_SHORT;
    } else if (has32) {
        gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(std::uint32_t)), mesh.indices.data(), GL_STATIC_DRAW);
        indexType_ = GL_UNSIGNED_INT;
    } else {
        for (const std::uint32_t i : mesh.indices) unindexed.push_back(mesh.vertices[i]);
        indexType_ = GL_NONE;
    }
    const std::vector<Vertex>& upload = indexType_ == GL_NONE ? unindexed : mesh.vertices;
    gl_.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(upload.size() * sizeof(Vertex)), upload.data(), GL_STATIC_DRAW);
    indexCount_ = GLsizei(mesh.indices.size());
    cullBackFaces_ = mesh.closed;
}

void Renderer::prepare(bool roughness)
{
    std::optional<ObjectProgram>& program = roughness ? rough_ : mirror_;
    if (!program) program = makeObjectProgram(roughness);
}

void Renderer::setMask(const Image& mask) { mask_ = uploadTexture(gl_, mask, TextureUse::Tiled); }

void Renderer::bindMesh() const
{
    gl_.BindBuffer(GL_ARRAY_BUFFER, vertices_.get());
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.get());
    const auto stride = GLsizei(sizeof(Vertex));
    gl_.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, position)));
    gl_.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, normal)));
    gl_.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, uv)));
    for (GLuint i = 0; i < 3; ++i) gl_.EnableVertexAttribArray(i);
}

void Renderer::draw(const View& view, const GpuEnvironment& environment, bool roughness,
                    glm::ivec2 viewport, glm::vec3 background)
{
    gl_.Viewport(0, 0, viewport.x, viewport.y);
    gl_.ClearColor(background.r, background.g, background.b, 1.0f);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (indexCount_ == 0) return;

    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);
    gl_.FrontFace(GL_CCW);
    gl_.CullFace(GL_BACK);
    if (cullBackFaces_) gl_.Enable(GL_CULL_FACE); else gl_.Disable(GL_CULL_FACE);

    prepare(roughness);
    const ObjectProgram& p = *(roughness ? rough_ : mirror_);
    gl_.UseProgram(p.program.get());
    gl_.UniformMatrix4fv(p.modelView, 1, GL_FALSE, glm::value_ptr(view.modelView));
    gl_.UniformMatrix4fv(p.projection, 1, GL_FALSE, glm::value_ptr(view.projection));
    gl_.UniformMatrix3fv(p.normalMatrix, 1, GL_FALSE, glm::value_ptr(view.normalMatrix));
    gl_.Uniform1f(p.orthographic, view.orthographic ? 1.0f : 0.0f);
    gl_.ActiveTexture(GL_TEXTURE0 + kEnvironmentUnit);
    gl_.BindTexture(GL_TEXTURE_2D, environment.sharp.get());
    if (roughness) {
        gl_.ActiveTexture(GL_TEXTURE0 + kBlurredUnit);
        gl_.BindTexture(GL_TEXTURE_2D, environment.blurred.get());
        gl_.ActiveTexture(GL_TEXTURE0 + kMaskUnit);
        gl_.BindTexture(GL_TEXTURE_2D, mask_.get());
    }
    bindMesh();
    if (indexType_ == GL_NONE)
        gl_.DrawArrays(GL_TRIANGLES, 0, indexCount_);
    else
        gl_.DrawElements(GL_TRIANGLES, indexCount_, indexType_, nullptr);
}

void Renderer::drawQuad(const Texture& texture, glm::ivec2 viewport)
{
    if (!quad_) {
        quad_ = buildCachedProgram(gl_, textureCacheFolder(), "quad.vert", "quad.frag");
        gl_.UseProgram(quad_.get());
        gl_.Uniform1i(gl_.GetUniformLocation(quad_.get(), "u_texture"), kQuadUnit);
        const float corners[] = {-1, -1, 1, -1, -1, 1, 1, 1};
        GLuint name = 0;
        gl_.GenBuffers(1, &name);
        quadVertices_ = Buffer(gl_, name);
        gl_.BindBuffer(GL_ARRAY_BUFFER, name);
        gl_.BufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
    }
    gl_.Viewport(0, 0, viewport.x, viewport.y);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Disable(GL_CULL_FACE);
    gl_.UseProgram(quad_.get());
    gl_.ActiveTexture(GL_TEXTURE0 + kQuadUnit);
    gl_.BindTexture(GL_TEXTURE_2D, texture.get());
    gl_.BindBuffer(GL_ARRAY_BUFFER, quadVertices_.get());
    gl_.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl_.EnableVertexAttribArray(0);
    gl_.DisableVertexAttribArray(1);
    gl_.DisableVertexAttribArray(2);
    gl_.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
}

std::string Renderer::describe() const
{
    auto text = [&](GLenum what) {
        const auto* s = reinterpret_cast<const char*>(gl_.GetString(what));
        return std::string(s ? s : "?");
    };
    return text(GL_RENDERER) + ", " + text(GL_VERSION) + ", fragment precision " +
           (highPrecision_ ? "highp" : "mediump");
}

}  // namespace spheremap
