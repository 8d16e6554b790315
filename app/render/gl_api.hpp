// The OpenGL ES 2.0 entry points the renderer uses, loaded through the display's
// getProcAddress. A table instead of linking libGLESv2 lets one binary drive both EGL
// and OSMesa contexts (each has its own dispatch) without symbol clashes.
#pragma once

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>

namespace spheremap {

#define SPHEREMAP_GL_FUNCTIONS(X)                                        \
    X(ActiveTexture, PFNGLACTIVETEXTUREPROC)                             \
    X(AttachShader, PFNGLATTACHSHADERPROC)                               \
    X(BindAttribLocation, PFNGLBINDATTRIBLOCATIONPROC)                   \
    X(BindBuffer, PFNGLBINDBUFFERPROC)                                   \
    X(BindFramebuffer, PFNGLBINDFRAMEBUFFERPROC)                         \
    X(BindRenderbuffer, PFNGLBINDRENDERBUFFERPROC)                       \
    X(BindTexture, PFNGLBINDTEXTUREPROC)                                 \
    X(BufferData, PFNGLBUFFERDATAPROC)                                   \
    X(CheckFramebufferStatus, PFNGLCHECKFRAMEBUFFERSTATUSPROC)           \
    X(Clear, PFNGLCLEARPROC)                                             \
    X(ClearColor, PFNGLCLEARCOLORPROC)                                   \
    X(CompileShader, PFNGLCOMPILESHADERPROC)                             \
    X(CreateProgram, PFNGLCREATEPROGRAMPROC)                             \
    X(CreateShader, PFNGLCREATESHADERPROC)                               \
    X(CullFace, PFNGLCULLFACEPROC)                                       \
    X(DeleteBuffers, PFNGLDELETEBUFFERSPROC)                             \
    X(DeleteFramebuffers, PFNGLDELETEFRAMEBUFFERSPROC)                   \
    X(DeleteProgram, PFNGLDELETEPROGRAMPROC)                             \
    X(DeleteRenderbuffers, PFNGLDELETERENDERBUFFERSPROC)                 \
    X(DeleteShader, PFNGLDELETESHADERPROC)                               \
    X(DeleteTextures, PFNGLDELETETEXTURESPROC)                           \
    X(DepthFunc, PFNGLDEPTHFUNCPROC)                                     \
    X(Disable, PFNGLDISABLEPROC)                                         \
    X(DisableVertexAttribArray, PFNGLDISABLEVERTEXATTRIBARRAYPROC)       \
    X(DrawArrays, PFNGLDRAWARRAYSPROC)                                   \
    X(DrawElements, PFNGLDRAWELEMENTSPROC)                               \
    X(Enable, PFNGLENABLEPROC)                                           \
    X(EnableVertexAttribArray, PFNGLENABLEVERTEXATTRIBARRAYPROC)         \
    X(Finish, PFNGLFINISHPROC)                                           \
    X(FramebufferRenderbuffer, PFNGLFRAMEBUFFERRENDERBUFFERPROC)         \
    X(FramebufferTexture2D, PFNGLFRAMEBUFFERTEXTURE2DPROC)               \
    X(FrontFace, PFNGLFRONTFACEPROC)                                     \
    X(GenBuffers, PFNGLGENBUFFERSPROC)                                   \
    X(GenFramebuffers, PFNGLGENFRAMEBUFFERSPROC)                         \
    X(GenRenderbuffers, PFNGLGENRENDERBUFFERSPROC)                       \
    X(GenTextures, PFNGLGENTEXTURESPROC)                                 \
    X(GetError, PFNGLGETERRORPROC)                                       \
    X(GetIntegerv, PFNGLGETINTEGERVPROC)                                 \
    X(GetProgramInfoLog, PFNGLGETPROGRAMINFOLOGPROC)                     \
    X(GetProgramiv, PFNGLGETPROGRAMIVPROC)                               \
    X(GetShaderInfoLog, PFNGLGETSHADERINFOLOGPROC)                       \
    X(GetShaderPrecisionFormat, PFNGLGETSHADERPRECISIONFORMATPROC)       \
    X(GetShaderiv, PFNGLGETSHADERIVPROC)                                 \
    X(GetString, PFNGLGETSTRINGPROC)                                     \
    X(GetUniformLocation, PFNGLGETUNIFORMLOCATIONPROC)                   \
    X(IsBuffer, PFNGLISBUFFERPROC)                                       \
    X(IsFramebuffer, PFNGLISFRAMEBUFFERPROC)                             \
    X(IsProgram, PFNGLISPROGRAMPROC)                                     \
    X(IsRenderbuffer, PFNGLISRENDERBUFFERPROC)                           \
    X(IsShader, PFNGLISSHADERPROC)                                       \
    X(IsTexture, PFNGLISTEXTUREPROC)                                     \
    X(LinkProgram, PFNGLLINKPROGRAMPROC)                                 \
    X(PixelStorei, PFNGLPIXELSTOREIPROC)                                 \
    X(ReadPixels, PFNGLREADPIXELSPROC)                                   \
    X(RenderbufferStorage, PFNGLRENDERBUFFERSTORAGEPROC)                 \
    X(ShaderSource, PFNGLSHADERSOURCEPROC)                               \
    X(TexImage2D, PFNGLTEXIMAGE2DPROC)                                   \
    X(TexParameteri, PFNGLTEXPARAMETERIPROC)                             \
    X(Uniform1f, PFNGLUNIFORM1FPROC)                                     \
    X(Uniform1i, PFNGLUNIFORM1IPROC)                                     \
    X(UniformMatrix3fv, PFNGLUNIFORMMATRIX3FVPROC)                       \
    X(UniformMatrix4fv, PFNGLUNIFORMMATRIX4FVPROC)                       \
    X(UseProgram, PFNGLUSEPROGRAMPROC)                                   \
    X(VertexAttribPointer, PFNGLVERTEXATTRIBPOINTERPROC)                 \
    X(Viewport, PFNGLVIEWPORTPROC)

using GetProcAddress = void* (*)(const char* name);

struct GlApi {
#define SPHEREMAP_GL_MEMBER(name, type) type name = nullptr;
    SPHEREMAP_GL_FUNCTIONS(SPHEREMAP_GL_MEMBER)
#undef SPHEREMAP_GL_MEMBER

    // GL_OES_get_program_binary where the driver offers it, else null (the program cache).
    PFNGLGETPROGRAMBINARYOESPROC GetProgramBinaryOES = nullptr;
    PFNGLPROGRAMBINARYOESPROC ProgramBinaryOES = nullptr;

    // Fills every entry; throws std::runtime_error naming the first one missing.
    explicit GlApi(GetProcAddress getProcAddress);

    bool hasExtension(const char* name) const;
};

}  // namespace spheremap
