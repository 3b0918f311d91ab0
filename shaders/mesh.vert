// Graphics-path vertex shader for 3D meshes. The geometry stage already
// clipped, projected and mapped every vertex to the framebuffer, so the
// position goes out with w = 1 through the same exact power-of-two viewport
// mapping as raster2d.vert, and the rasterizer sees the compute path's
// numbers. Perspective-correct interpolation is done by hand: attributes
// times 1/w and 1/w itself travel as noperspective varyings.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "lighting.glsl"

#ifndef SHADING_MODEL
#define SHADING_MODEL SHADING_PHONG
#endif

layout(location = 0) in vec4 in_pos;
layout(location = 1) in vec4 in_world;
layout(location = 2) in vec4 in_normal;
layout(location = 3) in vec4 in_face;

layout(push_constant) uniform Push {
    vec2 center_fixed;
    float inv_half_fixed;
    float pad;
} pc;

// Only what the shading model reads is passed on.
#if SHADING_MODEL == SHADING_PHONG
layout(location = 0) noperspective out float v_inv_w;
layout(location = 1) noperspective out vec3 v_world;  // times 1/w
layout(location = 2) noperspective out vec3 v_normal; // times 1/w
layout(location = 3) flat out vec3 v_face;
layout(location = 4) flat out uint v_material;
#elif SHADING_MODEL == SHADING_GOURAUD
layout(location = 0) noperspective out float v_inv_w;
layout(location = 5) noperspective out vec3 v_color;  // times 1/w
#else
layout(location = 6) flat out vec3 v_flat;            // the provoking vertex's
#endif
layout(location = 7) flat out uint v_triangle;        // geometry-stage index

void main() {
    precise vec2 ndc = (in_pos.xy - pc.center_fixed) * pc.inv_half_fixed;
    gl_Position = vec4(ndc, in_pos.z, 1.0);
    float inv_w = in_pos.w;
    uint material = floatBitsToUint(in_world.w);
    v_triangle = uint(gl_VertexIndex) / 3u;
#if SHADING_MODEL == SHADING_PHONG
    v_inv_w = inv_w;
    v_world = in_world.xyz * inv_w;
    v_normal = in_normal.xyz * inv_w;
    v_face = in_face.xyz;
    v_material = material;
#else
    vec3 c = light_point(in_world.xyz, in_normal.xyz, in_face.xyz, material);
#if SHADING_MODEL == SHADING_GOURAUD
    v_inv_w = inv_w;
    v_color = c * inv_w;
#else
    v_flat = c;
#endif
#endif
}
