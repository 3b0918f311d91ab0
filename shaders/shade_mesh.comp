// Compute-path shading: one invocation per pixel reads the visibility
// buffer and shades the winning triangle there, and writes its id. One
// dispatch per triangle batch shades the pixels that batch won (ids
// pc.id_base .. + pc.id_count, vertices local to the batch); the first
// batch also writes the background. Barycentrics come from
// exact int64 edge functions at the pixel centre and are made perspective-
// correct with the vertices' 1/w, as the graphics path's noperspective
// varyings divided by interpolated 1/w are.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"
#include "mesh_vertex.glsl"
#define SHADOWS_BINDING 7
#include "lighting.glsl"

#ifndef SHADING_MODEL
#define SHADING_MODEL SHADING_PHONG
#endif

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 2) readonly buffer Visibility {
    uint64_t vis[];
};
layout(std430, set = 0, binding = 3) readonly buffer Vertices {
    MeshVertex vertices[];
};
// Per-vertex colours from light_vertices.comp (flat and Gouraud).
layout(std430, set = 0, binding = 4) readonly buffer Colors {
    vec4 colors[];
};
layout(set = 0, binding = 5, rgba8) uniform writeonly image2D target;
layout(set = 0, binding = 6, r32ui) uniform writeonly uimage2D ids;
// Textures (only a Phong variant that samples them binds 8 and 9; 7 is
// the shadow maps).
#if EFFECT_TEXTURES && SHADING_MODEL == SHADING_PHONG
#define TEX_INFO_BINDING 8
#define TEXELS_BINDING 9
#include "texture.glsl"
#endif
#include "compute_push.glsl"

int64_t edge(ivec2 a, ivec2 b, ivec2 p) {
    return int64_t(b.x - a.x) * int64_t(p.y - a.y) - int64_t(b.y - a.y) * int64_t(p.x - a.x);
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(pc.slice_row0));
    int i = slice_index(px.x, px.y);
    if (i < 0) {
        return;
    }
    uint64_t word = vis[i];
    if (word == ~uint64_t(0)) {
        if (pc.id_base == 0u) {
            imageStore(target, px, unpackUnorm4x8(pc.background));
            if ((pc.flags & FLAG_WRITE_IDS) != 0u) {
                imageStore(ids, px, uvec4(0xffffffffu));
            }
        }
        return;
    }
    uint id = uint(word & 0xffffffffUL);
    if (id < pc.id_base || id - pc.id_base >= pc.id_count) {
        return;
    }
    if ((pc.flags & FLAG_WRITE_IDS) != 0u) {
        imageStore(ids, px, uvec4(id));
    }
    uint first = 3u * (id - pc.id_base);
#if SHADING_MODEL == SHADING_FLAT
    vec3 color = colors[first].rgb;
#else
    MeshVertex v0 = vertices[first];
    MeshVertex v1 = vertices[first + 1u];
    MeshVertex v2 = vertices[first + 2u];
    ivec2 p = px * FIXED_ONE + FIXED_ONE / 2;
    ivec2 a = ivec2(v0.pos.xy);
    ivec2 b = ivec2(v1.pos.xy);
    ivec2 c = ivec2(v2.pos.xy);
    // Screen-space barycentrics (exact numerators), then perspective weights.
    float l0 = float(edge(b, c, p));
    float l1 = float(edge(c, a, p));
    float l2 = float(edge(a, b, p));
    float w0 = l0 * v0.pos.w;
    float w1 = l1 * v1.pos.w;
    float w2 = l2 * v2.pos.w;
    float inv_sum = 1.0 / (w0 + w1 + w2);
    w0 *= inv_sum;
    w1 *= inv_sum;
    w2 *= inv_sum;
#if SHADING_MODEL == SHADING_GOURAUD
    vec3 color = w0 * colors[first].rgb + w1 * colors[first + 1u].rgb + w2 * colors[first + 2u].rgb;
#else
    vec3 world = w0 * v0.world.xyz + w1 * v1.world.xyz + w2 * v2.world.xyz;
    vec3 normal = w0 * v0.normal.xyz + w1 * v1.normal.xyz + w2 * v2.normal.xyz;
#if EFFECT_TEXTURES
    uint material = floatBitsToUint(v0.world.w);
    if (tex_info[material].x != 0xffffffffu) {
        surface_texel = sample_material(material, surface_uv(px, v0, v1, v2));
    }
#endif
#if TRAZO_SHADOWS
    vec3 sp = shadow_position(px, v0, v1, v2);
    vec3 color = light_point_shadowed(world, normal, v0.face.xyz, floatBitsToUint(v0.world.w), sp);
#else
    vec3 color = light_point(world, normal, v0.face.xyz, floatBitsToUint(v0.world.w));
#endif
#endif
#endif
    imageStore(target, px, vec4(clamp(color, 0.0, 1.0), 1.0));
}
