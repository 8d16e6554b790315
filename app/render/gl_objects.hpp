// Small owners of GL objects: each deletes what it made, and can be moved, not copied.
#pragma once

#include <string>
#include <utility>

#include <glm/glm.hpp>

#include "gl_api.hpp"
#include "image.hpp"

namespace spheremap {

template <typename Deleter>
class GlName {
public:
    GlName() = default;
    GlName(const GlApi& gl, GLuint name) : gl_(&gl), name_(name) {}
    GlName(GlName&& other) noexcept : gl_(other.gl_), name_(std::exchange(other.name_, 0)) {}
    GlName& operator=(GlName&& other) noexcept
    {
        std::swap(gl_, other.gl_);
        std::swap(name_, other.name_);
        return *this;
    }
    ~GlName()
    {
        if (name_) Deleter{}(*gl_, name_);
    }
    GLuint get() const { return name_; }
    explicit operator bool() const { return name_ != 0; }

private:
    const GlApi* gl_ = nullptr;
    GLuint name_ = 0;
};

struct DeleteTexture {
    void operator()(const GlApi& gl, GLuint n) const { gl.DeleteTextures(1, &n); }
};
struct DeleteBuffer {
    void operator()(const GlApi& gl, GLuint n) const { gl.DeleteBuffers(1, &n); }
};
struct DeleteProgram {
    void operator()(const GlApi& gl, GLuint n) const { gl.DeleteProgram(n); }
};
struct DeleteFramebuffer {
    void operator()(const GlApi& gl, GLuint n) const { gl.DeleteFramebuffers(1, &n); }
};
struct DeleteRenderbuffer {
    void operator()(const GlApi& gl, GLuint n) const { gl.DeleteRenderbuffers(1, &n); }
};

using Texture = GlName<DeleteTexture>;
using Buffer = GlName<DeleteBuffer>;
using Program = GlName<DeleteProgram>;

enum class TextureUse {
    SphereMap,  // linear, no mipmaps, clamp: any size works in ES 2.0, no blur at silhouettes
    // Repeat, linear, no mipmaps: resized to a power of two first (ES 2.0 requires it for
    // repeat). No mipmaps: the mask's blobs are large, and llvmpipe's first
    // glGenerateMipmap compiles a blit shader, ~90 ms of start-up.
    Tiled,
};

// Uploads image (rows bottom-up) as RGBA8; resizes maps larger than the GPU allows.
Texture uploadTexture(const GlApi& gl, const Image& image, TextureUse use);

// Compiles and links a program from embedded shaders, with `defines` (#define lines)
// after their #version line. Throws std::runtime_error with the driver's log.
Program buildProgram(const GlApi& gl, const char* vertexName, const char* fragmentName,
                     const std::string& defines = {});

// An offscreen colour + depth target for displays with no framebuffer of their own.
class Framebuffer {
public:
    Framebuffer(const GlApi& gl, glm::ivec2 size);
    void bind() const;
    glm::ivec2 size() const { return size_; }
    const Texture& colour() const { return colour_; }

private:
    const GlApi& gl_;
    glm::ivec2 size_;
    Texture colour_;
    GlName<DeleteRenderbuffer> depth_;
    GlName<DeleteFramebuffer> framebuffer_;
};

// Reads the bound framebuffer's pixels (rows bottom-up, as GL gives them).
Image readPixels(const GlApi& gl, glm::ivec2 size);

}  // namespace spheremap
