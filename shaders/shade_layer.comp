// One transparent layer, shaded and folded (both GPU paths): each pixel's
// nearest not-yet-folded transparent fragment (the layer buffer, found by
// raster_mesh.comp with PEEL or by the pipeline's peel.frag) is lit with
// light_point as an opaque surface is (flat: its first vertex; Gouraud:
// its vertices' colours interpolated; Phong: per pixel), folded into the
// running sums (transparency.glsl), and becomes the previous layer.
// Barycentrics are shade_mesh.comp's: exact int64 edge functions at the
// pixel centre, made perspective-correct with the vertices' 1/w.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"
#include "mesh_vertex.glsl"
#include "lighting.glsl"
#define TRANSMIT_BINDING 4
#include "transparency.glsl"

#ifndef SHADING_MODEL
#define SHADING_MODEL SHADING_PHONG
#endif

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 2) readonly buffer Layer {
    uint64_t layer[];
};
// The transparent triangles only: triangle pc.id_base + k is vertices 3k..
layout(std430, set = 0, binding = 3) readonly buffer Vertices {
    MeshVertex vertices[];
};
layout(std430, set = 0, binding = 5) buffer Previous {
    uint64_t previous[];
};
layout(std430, set = 0, binding = 6) buffer Acc {
    vec4 acc[];
};
layout(std430, set = 0, binding = 7) buffer Through {
    vec4 through[];
};
#include "compute_push.glsl"

int64_t edge(ivec2 a, ivec2 b, ivec2 p) {
    return int64_t(b.x - a.x) * int64_t(p.y - a.y) - int64_t(b.y - a.y) * int64_t(p.x - a.x);
}

vec3 lit(MeshVertex v) {
    return light_point(v.world.xyz, v.normal.xyz, v.face.xyz, floatBitsToUint(v.world.w));
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(pc.slice_row0));
    int i = slice_index(px.x, px.y);
    if (i < 0) {
        return;
    }
    uint64_t word = layer[i];
    if (word == ~uint64_t(0)) {
        return;
    }
    uint id = uint(word & 0xffffffffUL);
    uint first = 3u * (id - pc.id_base);
    MeshVertex v0 = vertices[first];
    uint material = floatBitsToUint(v0.world.w);
#if SHADING_MODEL == SHADING_FLAT
    vec3 color = lit(v0);
#else
    MeshVertex v1 = vertices[first + 1u];
    MeshVertex v2 = vertices[first + 2u];
    ivec2 p = px * FIXED_ONE + FIXED_ONE / 2;
    ivec2 a = ivec2(v0.pos.xy);
    ivec2 b = ivec2(v1.pos.xy);
    ivec2 c = ivec2(v2.pos.xy);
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
    vec3 color = w0 * lit(v0) + w1 * lit(v1) + w2 * lit(v2);
#else
    vec3 world = w0 * v0.world.xyz + w1 * v1.world.xyz + w2 * v2.world.xyz;
    vec3 normal = w0 * v0.normal.xyz + w1 * v1.normal.xyz + w2 * v2.normal.xyz;
    vec3 color = light_point(world, normal, v0.face.xyz, material);
#endif
#endif
    vec4 a_ = acc[i];
    vec4 t_ = through[i];
    fold_layer(a_, t_, color, material);
    acc[i] = a_;
    through[i] = t_;
    previous[i] = word;
}
