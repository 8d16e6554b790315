#include "gl_objects.hpp"

#include <stdexcept>

#include "shaders.hpp"

namespace spheremap {

namespace {

bool isPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

int nextPowerOfTwo(int n)
{
    int p = 1;
    while (p < n) p *= 2;
    return p;
}

GLuint compile(const GlApi& gl, GLenum type, const char* name, const std::string& defines)
{
    const std::string_view body = shaderSource(name);
    if (body.empty()) throw std::runtime_error(std::string("shader ") + name + " is not embedded");
    // Defines go after the #version line, which must come first. Desktop GL (OSMesa)
    // needs "#version 100" spelled out: without it, it assumes 110 and rejects precision.
    std::string source(body);
    const auto versionEnd = source.rfind("#version", 0) == 0 ? source.find('\n') + 1 : 0;
    source.insert(versionEnd, defines);
    const char* text = source.c_str();
    const GLuint shader = gl.CreateShader(type);
    gl.ShaderSource(shader, 1, &text, nullptr);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetShaderInfoLog(shader, sizeof log, nullptr, log);
        gl.DeleteShader(shader);
        throw std::runtime_error(std::string("shader ") + name + " failed to compile: " + log);
    }
    return shader;
}

}  // namespace

Texture uploadTexture(const GlApi& gl, const Image& source, TextureUse use)
{
    GLint maxSize = 0;
    gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    int width = std::min(source.width, int(maxSize)), height = std::min(source.height, int(maxSize));
    if (use == TextureUse::Tiled && !(isPowerOfTwo(width) && isPowerOfTwo(height))) {
        width = std::min(nextPowerOfTwo(width), int(maxSize));
        height = std::min(nextPowerOfTwo(height), int(maxSize));
    }
    const bool resize = width != source.width || height != source.height;
    const Image resized = resize ? resizeImage(source, width, height) : Image{};
    const Image& image = resize ? resized : source;

    GLuint name = 0;
    gl.GenTextures(1, &name);
    Texture texture(gl, name);
    gl.BindTexture(GL_TEXTURE_2D, name);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, image.width, image.height, 0, GL_RGBA,
                  GL_UNSIGNED_BYTE, image.rgba.data());
    const bool tiled = use == TextureUse::Tiled;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, tiled ? GL_REPEAT : GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, tiled ? GL_REPEAT : GL_CLAMP_TO_EDGE);
    return texture;
}

Program buildProgram(const GlApi& gl, const char* vertexName, const char* fragmentName,
                     const std::string& defines)
{
    const GLuint vertex = compile(gl, GL_VERTEX_SHADER, vertexName, defines);
    GLuint fragment = 0;
    try {
        fragment = compile(gl, GL_FRAGMENT_SHADER, fragmentName, defines);
    } catch (...) {
        gl.DeleteShader(vertex);
        throw;
    }
    Program program(gl, gl.CreateProgram());
    gl.AttachShader(program.get(), vertex);
    gl.AttachShader(program.get(), fragment);
    // Fixed attribute slots, shared by every program.
    gl.BindAttribLocation(program.get(), 0, "a_position");
    gl.BindAttribLocation(program.get(), 1, "a_normal");
    gl.BindAttribLocation(program.get(), 2, "a_uv");
    gl.LinkProgram(program.get());
    gl.DeleteShader(vertex);  // the program keeps them alive while attached
    gl.DeleteShader(fragment);
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program.get(), GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetProgramInfoLog(program.get(), sizeof log, nullptr, log);
        throw std::runtime_error(std::string("program ") + vertexName + " + " + fragmentName +
                                 " failed to link: " + log);
    }
    return program;
}

Framebuffer::Framebuffer(const GlApi& gl, glm::ivec2 size) : gl_(gl), size_(size)
{
    GLuint name = 0;
    gl.GenTextures(1, &name);
    colour_ = Texture(gl, name);
    gl.BindTexture(GL_TEXTURE_2D, name);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, size.x, size.y, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);

    gl.GenRenderbuffers(1, &name);
    depth_ = GlName<DeleteRenderbuffer>(gl, name);
    gl.BindRenderbuffer(GL_RENDERBUFFER, name);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT16, size.x, size.y);

    gl.GenFramebuffers(1, &name);
    framebuffer_ = GlName<DeleteFramebuffer>(gl, name);
    bind();
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_.get(), 0);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.get());
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw std::runtime_error("cannot create a " + std::to_string(size.x) + "x" +
                                 std::to_string(size.y) + " offscreen framebuffer (too large?)");
}

void Framebuffer::bind() const { gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get()); }

Image readPixels(const GlApi& gl, glm::ivec2 size)
{
    Image image(size.x, size.y);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(0, 0, size.x, size.y, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
    return image;
}

}  // namespace spheremap
