#version 100
// The turning object: positions and normals into eye space for per-fragment sphere mapping.
attribute vec3 a_position;
attribute vec3 a_normal;
attribute vec2 a_uv;

uniform mat4 u_modelView;
uniform mat4 u_projection;
uniform mat3 u_normalMatrix;  // inverse-transpose of the model-view's 3x3

varying vec3 v_positionEye;
varying vec3 v_normalEye;
varying vec2 v_uv;

void main()
{
    vec4 positionEye = u_modelView * vec4(a_position, 1.0);
    v_positionEye = positionEye.xyz;
    v_normalEye = u_normalMatrix * a_normal;
    v_uv = a_uv;
    gl_Position = u_projection * positionEye;
}
