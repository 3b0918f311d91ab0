// Graphics-path fragment shader for 3D meshes: undoes the 1/w weighting of
// the varyings and lights per pixel (Phong) or takes the vertex colours
// (Gouraud: interpolated, flat: the provoking, i.e. first, vertex's).
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"
#include "lighting.glsl"

#ifndef SHADING_MODEL
#define SHADING_MODEL SHADING_PHONG
#endif

// Textures: the triangle's vertices as a storage buffer, so the texture
// coordinates come from its exact edge functions as on the compute path.
#if EFFECT_TEXTURES && SHADING_MODEL == SHADING_PHONG
#define SAMPLES_TEXTURES 1
#include "mesh_vertex.glsl"
layout(std430, set = 0, binding = 2) readonly buffer Vertices {
    MeshVertex vertices[];
};
#define TEX_INFO_BINDING 3
#define TEXELS_BINDING 4
#include "texture.glsl"
#endif

#if SHADING_MODEL == SHADING_PHONG
layout(location = 0) noperspective in float v_inv_w;
layout(location = 1) noperspective in vec3 v_world;
layout(location = 2) noperspective in vec3 v_normal;
layout(location = 3) flat in vec3 v_face;
layout(location = 4) flat in uint v_material;
#elif SHADING_MODEL == SHADING_GOURAUD
layout(location = 0) noperspective in float v_inv_w;
layout(location = 5) noperspective in vec3 v_color;
#else
layout(location = 6) flat in vec3 v_flat;
#endif

layout(location = 0) out vec4 out_color;
// NO_IDS (MSAA): no id attachment, so no visible-triangle output.
#if !defined(NO_IDS) || defined(SAMPLES_TEXTURES)
layout(location = 7) flat in uint v_triangle;
#endif
#ifndef NO_IDS
layout(location = 1) out uint out_triangle;
#endif

void main() {
#if SHADING_MODEL == SHADING_FLAT
    vec3 color = v_flat;
#elif SHADING_MODEL == SHADING_GOURAUD
    vec3 color = v_color / v_inv_w;
#else
    float w = 1.0 / v_inv_w;
#ifdef SAMPLES_TEXTURES
    if (tex_info[v_material].x != 0xffffffffu) {
        uint first = 3u * v_triangle;
        // Under MSAA the shader runs once per pixel, at its centre.
        ivec2 px = ivec2(floor(gl_FragCoord.xy));
        surface_texel = sample_material(v_material,
            surface_uv(px, vertices[first], vertices[first + 1u], vertices[first + 2u]));
    }
#endif
    vec3 color = light_point(v_world * w, v_normal * w, v_face, v_material);
#endif
    out_color = vec4(clamp(color, 0.0, 1.0), 1.0);
#ifndef NO_IDS
    out_triangle = v_triangle;
#endif
}
