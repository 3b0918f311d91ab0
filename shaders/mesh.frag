// Graphics-path fragment shader for 3D meshes: undoes the 1/w weighting of
// the varyings and lights per pixel (Phong) or takes the vertex colours
// (Gouraud: interpolated, flat: the provoking, i.e. first, vertex's).
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"
#include "mesh_vertex.glsl"
// Shadows: the triangle soup as a storage buffer too, so the shadow test's
// point is computed from the same vertices and edge functions as on the
// compute path (`shadow.glsl`).
#define SHADOWS_BINDING 3
#include "lighting.glsl"

#ifndef SHADING_MODEL
#define SHADING_MODEL SHADING_PHONG
#endif

// Textures: the triangle's vertices (binding 2), so the texture
// coordinates come from its exact edge functions as on the compute path.
#if EFFECT_TEXTURES && SHADING_MODEL == SHADING_PHONG
#define SAMPLES_TEXTURES 1
#define TEX_INFO_BINDING 4
#define TEXELS_BINDING 5
#include "texture.glsl"
#endif
#if TRAZO_SHADOWS || defined(SAMPLES_TEXTURES)
layout(std430, set = 0, binding = 2) readonly buffer Vertices {
    MeshVertex vertices[];
};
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
#if !defined(NO_IDS) || defined(SAMPLES_TEXTURES) || TRAZO_SHADOWS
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
#if TRAZO_SHADOWS
    // The soup is bound only while some light casts shadows (the header
    // then describes the lights); otherwise it is not read.
    vec3 sp = vec3(0.0);
    if (shadow_uword(0u).x > 0u) {
        uint first = 3u * v_triangle;
        sp = shadow_position(ivec2(gl_FragCoord.xy), vertices[first], vertices[first + 1u],
                             vertices[first + 2u]);
    }
    vec3 color = light_point_shadowed(v_world * w, v_normal * w, v_face, v_material, sp);
#else
    vec3 color = light_point(v_world * w, v_normal * w, v_face, v_material);
#endif
#endif
    out_color = vec4(clamp(color, 0.0, 1.0), 1.0);
#ifndef NO_IDS
    out_triangle = v_triangle;
#endif
}
