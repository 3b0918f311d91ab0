#version 460
// Graphics path vertex shader. Positions arrive in the same 1/FIXED_ONE
// fixed point the CPU and compute paths use; the mapping to NDC subtracts an
// integer centre and scales by a power of two, and the viewport scales back
// by the inverse power of two, so every framebuffer coordinate comes out
// exactly and the rasterizer sees the same numbers as the other paths.
#include "trazo_constants.glsl"

layout(location = 0) in ivec2 in_pos;
layout(location = 1) in vec4 in_color;

layout(push_constant) uniform Push {
    vec2 center_fixed; // viewport centre, in fixed-point units
    float inv_half_fixed; // 1 / (half the viewport size in fixed-point units)
    float pad;
} pc;

layout(location = 0) flat out vec4 v_color;

void main() {
    precise vec2 ndc = (vec2(in_pos) - pc.center_fixed) * pc.inv_half_fixed;
    gl_Position = vec4(ndc, 0.0, 1.0);
    v_color = in_color;
}
