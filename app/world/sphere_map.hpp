// The sphere-mapping formula on the CPU: the reference the shader, the baker and the
// tests all agree with. Conventions (docs/platform-notes.md, Formula conventions): eye space, camera at the origin
// looking down -z, +y up; u is the unit vector camera -> fragment, n the unit normal.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace spheremap {

// Reflection of the eye vector u about the normal n (both unit, eye space): GLSL reflect().
inline glm::vec3 reflectEye(glm::vec3 u, glm::vec3 n) { return u - 2.0f * glm::dot(n, u) * n; }

// Below this m^2 (|r + z| < 1e-4) r counts as -z; the shader uses the same threshold.
inline constexpr float kSingularM2 = 1e-8f;

// Texture coordinate of reflection direction r (unit): s = rx/m + 1/2, t = ry/m + 1/2 with
// m = 2 sqrt(rx^2 + ry^2 + (rz+1)^2). t = 0 is the bottom row of the map (the first row
// given to GL); image files are flipped on load so that their top row is t = 1.
//
// Defined behaviour at the singular direction r = (0,0,-1), where m = 0: the bottom point
// of the rim, (1/2, 0). Every rim point of a true sphere map shows that same direction
// (straight away from the viewer), and our maps fill the rim and the corners with its
// colour, so any rim point is right; the shader makes the same choice.
inline glm::vec2 sphereMapUV(glm::vec3 r)
{
    const float m2 = r.x * r.x + r.y * r.y + (r.z + 1.0f) * (r.z + 1.0f);
    if (m2 < kSingularM2) return {0.5f, 0.0f};
    const float m = 2.0f * std::sqrt(m2);
    return {r.x / m + 0.5f, r.y / m + 0.5f};
}

// The inverse: the unit reflection direction that texel coordinate (s,t) shows. Outside
// the disc (x^2 + y^2 > 1) it clamps to the rim, i.e. returns the -z direction's limit.
inline glm::vec3 sphereMapDirection(glm::vec2 st)
{
    const float x = 2.0f * st.x - 1.0f;
    const float y = 2.0f * st.y - 1.0f;
    const float z = std::sqrt(std::max(0.0f, 1.0f - x * x - y * y));
    return {2.0f * z * x, 2.0f * z * y, 2.0f * z * z - 1.0f};
}

// Whether (s,t) lies inside the sphere-map disc.
inline bool insideDisc(glm::vec2 st)
{
    const float x = 2.0f * st.x - 1.0f, y = 2.0f * st.y - 1.0f;
    return x * x + y * y <= 1.0f;
}

}  // namespace spheremap
