// Ray caster, shadow rays (one dispatch per chunk of items, after the cast
// pass, only for scenes with shadowing lights): from each pixel's hit,
// moved off the surface, toward every light that casts shadows; a light
// whose ray meets any item of the chunk strictly before it is marked
// blocked in the pixel's mask (bit = light index), as ray::trace::lit.
// With RAY_TRACE the hit is that of the pixel's current leg.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define RAY_BINDING 0
#include "ray_scene.glsl"
#ifdef RAY_TRACE
#define RAY_TRACE_BINDING 10
#include "ray_trace.glsl"
#endif

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 7) readonly buffer States {
    RayState states[];
};
// Per light: xyz toward it (directional: the unit direction to the light;
// point, spot: its camera-relative position), w: 0 no shadows, 1
// directional, 2 positional.
layout(std430, set = 0, binding = 8) readonly buffer ShadowLights {
    dvec4 shadow_lights[];
};
layout(std430, set = 0, binding = 9) buffer Masks {
    uint masks[];
};

// Whether the ray meets an item of the chunk with 0 < t < t_max; one loop
// per kind of run, as in ray_cast.comp.
bool blocked_by_triangles(DRay r, double t_max) {
    for (uint k = 0u; k < pc.item_count; ++k) {
        uvec4 it = items[pc.item_first + k];
        if (it.x == RAY_ITEM_BOUNDS) {
            if (!box_hit(r, it.y, t_max)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
            continue;
        }
        double t;
        dvec3 w;
        if (triangle_hit(r, triangle_vertices(triangles[it.y]), 0.0LF, t_max, t, w)) {
            return true;
        }
    }
    return false;
}

bool blocked_by_solids(DRay r, double t_max) {
    for (uint k = 0u; k < pc.item_count; ++k) {
        uvec4 it = items[pc.item_first + k];
        if (it.x == RAY_ITEM_BOUNDS) {
            if (!box_hit(r, it.y, t_max)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
            continue;
        }
        double t;
        dvec3 n;
        if (solid_first_hit(solids[it.y], r, 0.0LF, t, n) && t < t_max) {
            return true;
        }
    }
    return false;
}

bool blocked(DRay r, double t_max) {
    return (pc.first & RAY_WALK_SOLIDS) != 0u ? blocked_by_solids(r, t_max)
                                               : blocked_by_triangles(r, t_max);
}

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    uint i = g.y * pc.width + g.x;
    uint mask = (pc.first & RAY_WALK_FIRST) != 0u ? 0u : masks[i];
    RayState s = states[i];
    if (s.item != 0xffffffffu) {
#ifdef RAY_TRACE
        RayLeg leg;
        current_leg(i, g.x, pc.slice_row0 + g.y, false, leg);
        DRay r = DRay(leg.origin.xyz, leg.dir.xyz);
#else
        DRay r = primary_ray(double(g.x) + 0.5LF, double(pc.slice_row0 + g.y) + 0.5LF);
#endif
        dvec3 p = ray_at(r, s.t);
        dvec3 face = dvec3(s.face[0], s.face[1], s.face[2]);
        // pc.background holds the light count here.
        for (uint l = 0u; l < pc.background; ++l) {
            dvec4 sl = shadow_lights[l];
            if (sl.w == 0.0LF || (mask & (1u << l)) != 0u) {
                continue;
            }
            bool directional = sl.w == 1.0LF;
            dvec3 dir = directional ? sl.xyz : sl.xyz - p;
            double t_max = directional ? 1e300LF : 1.0LF;
            if (blocked(DRay(offset_origin(p, face, dir), dir), t_max)) {
                mask |= 1u << l;
            }
        }
    }
    masks[i] = mask;
}
