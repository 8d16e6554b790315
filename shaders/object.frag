#version 100
// Per-fragment sphere mapping (docs/platform-notes.md, Formula conventions, app/world/sphere_map.hpp is the CPU twin).
// Built twice: plain (one fetch), and with ROUGHNESS defined, where a mask mapped
// through the mesh UVs mixes the sharp and the blurred layer per pixel.
#if defined(GL_FRAGMENT_PRECISION_HIGH) && !defined(FORCE_MEDIUMP)
precision highp float;
#define SINGULAR_M2 1e-8
#else
// mediump cannot hold 1e-8; the wider threshold still lands on the rim.
precision mediump float;
#define SINGULAR_M2 1e-4
#endif

uniform sampler2D u_environment;
#ifdef ROUGHNESS
uniform sampler2D u_blurred;
uniform sampler2D u_mask;
#endif
uniform float u_orthographic;  // 1: every eye ray is -z; 0: rays from the origin

varying vec3 v_positionEye;
varying vec3 v_normalEye;
varying vec2 v_uv;

vec2 sphereMapUV(vec3 r)
{
    vec3 p = vec3(r.x, r.y, r.z + 1.0);
    float m2 = dot(p, p);
    // r = -z: m = 0. Defined as the bottom of the rim, like the CPU reference.
    if (m2 < SINGULAR_M2) return vec2(0.5, 0.0);
    return r.xy * (0.5 * inversesqrt(m2)) + 0.5;
}

void main()
{
    vec3 u = mix(normalize(v_positionEye), vec3(0.0, 0.0, -1.0), u_orthographic);
    vec3 n = normalize(v_normalEye);
    if (!gl_FrontFacing) n = -n;  // open meshes show their inside
    vec2 st = sphereMapUV(reflect(u, n));
    vec3 colour = texture2D(u_environment, st).rgb;
#ifdef ROUGHNESS
    // Both layers are fetched unconditionally: no branch around a fetch (docs/platform-notes.md, OpenGL ES 2.0 constraints).
    vec3 blurred = texture2D(u_blurred, st).rgb;
    colour = mix(colour, blurred, texture2D(u_mask, v_uv).r);
#endif
    gl_FragColor = vec4(colour, 1.0);
}
