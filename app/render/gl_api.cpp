#include "gl_api.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

namespace spheremap {

GlApi::GlApi(GetProcAddress getProcAddress)
{
#define SPHEREMAP_GL_LOAD(name, type)                                                        \
    name = reinterpret_cast<type>(getProcAddress("gl" #name));                              \
    if (!name) throw std::runtime_error("OpenGL ES function gl" #name " is missing (driver too old?)");
    SPHEREMAP_GL_FUNCTIONS(SPHEREMAP_GL_LOAD)
#undef SPHEREMAP_GL_LOAD
    if (hasExtension("GL_OES_get_program_binary")) {
        GetProgramBinaryOES = reinterpret_cast<PFNGLGETPROGRAMBINARYOESPROC>(getProcAddress("glGetProgramBinaryOES"));
        ProgramBinaryOES = reinterpret_cast<PFNGLPROGRAMBINARYOESPROC>(getProcAddress("glProgramBinaryOES"));
    }
}

bool GlApi::hasExtension(const char* name) const
{
    const char* all = reinterpret_cast<const char*>(GetString(GL_EXTENSIONS));
    if (!all) return false;
    const std::size_t length = std::strlen(name);
    for (const char* at = std::strstr(all, name); at; at = std::strstr(at + 1, name)) {
        const bool starts = at == all || at[-1] == ' ';
        const bool ends = at[length] == '\0' || at[length] == ' ';
        if (starts && ends) return true;
    }
    return false;
}

}  // namespace spheremap
