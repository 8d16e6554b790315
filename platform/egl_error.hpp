// One line for a failed EGL call: what failed and EGL's error code.
#pragma once

#include <cstdio>
#include <string>

#include <EGL/egl.h>

namespace spheremap {

inline std::string eglErrorText(const char* what)
{
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", eglGetError());
    return std::string(what) + " failed (EGL error " + code + ")";
}

}  // namespace spheremap
