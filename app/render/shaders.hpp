// The GLSL ES 1.00 sources from shaders/, embedded at build time.
#pragma once

#include <string_view>

namespace spheremap {

// The source of shaders/<name> (e.g. "object.frag"); empty if there is no such shader.
std::string_view shaderSource(std::string_view name);

}  // namespace spheremap
