#version 100
// A fullscreen quad: the benchmark's floor, and a way to show a texture as it is.
attribute vec2 a_position;
varying vec2 v_uv;

void main()
{
    v_uv = a_position * 0.5 + 0.5;
    gl_Position = vec4(a_position, 0.0, 1.0);
}
