// Ray caster, pass 2: each pixel's nearest hit is found again (its item
// alone) for the shading normal, then lit with the shared lighting model
// at the hit point. Rays shade per hit whatever the scene's shading model
// (an exact surface has no vertices to light).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#ifdef RAY_SHADOWS
// Bit i: a shadow ray toward light i was blocked (ray_shadow.comp).
layout(std430, set = 0, binding = 11) readonly buffer Masks {
    uint masks[];
};
uint ray_mask = 0u;
float ray_lit(uint i) {
    return (ray_mask & (1u << i)) != 0u ? 0.0 : 1.0;
}
#define RAY_SHADOW_LIT ray_lit
#endif
#include "lighting.glsl"
#define RAY_BINDING 2
#include "ray_scene.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 9) readonly buffer States {
    RayState states[];
};
layout(set = 0, binding = 10, rgba8) uniform writeonly image2D target;

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    uint y = pc.slice_row0 + g.y;
    ivec2 px = ivec2(g.x, y);
    RayState s = states[g.y * pc.width + g.x];
    if (s.item == 0xffffffffu) {
        imageStore(target, px, unpackUnorm4x8(pc.background));
        return;
    }
    DRay r = primary_ray(double(g.x) + 0.5LF, double(y) + 0.5LF);
    uvec4 it = items[s.item];
    dvec3 normal;
    dvec3 face;
    hit_normals(r, s, it, 0.0LF, normal, face);
#ifdef RAY_SHADOWS
    ray_mask = masks[g.y * pc.width + g.x];
#endif
    vec3 p = vec3(ray_at(r, s.t));
    vec3 color = light_point(p, vec3(normal), vec3(face), it.w);
    imageStore(target, px, vec4(clamp(color, 0.0, 1.0), 1.0));
}
