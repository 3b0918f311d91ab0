// Ray caster, pass 1 (one dispatch per chunk of items, in scene order):
// each invocation casts its pixel's primary ray against the chunk's items
// (triangles by the watertight test, solids by CSG classification, all in
// f64) and keeps the nearest hit in the pixel's state. On a tie the
// earlier object, then the earlier triangle in mesh order, keeps the pixel,
// as on the host (ray::world), whatever order the hierarchy walks items in.
// The ray is the primary ray, or with RAY_TRACE the pixel's current leg
// (ray_trace.glsl), cast from its t_min.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define RAY_BINDING 0
#include "ray_scene.glsl"
#ifdef RAY_TRACE
#define RAY_TRACE_BINDING 8
#include "ray_trace.glsl"
#endif

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 7) buffer States {
    RayState states[];
};

// The leg's parameter range: after t_min, and up to t_end (inclusive of
// the leg's t_max, as on the host) before any hit.
double t_min = 0.0LF;
double t_end = 1.0000000000000002LF;

double cast_limit(RayState s) {
    return s.item == 0xffffffffu ? t_end : ray_limit(s);
}

// A run of mesh triangles and their boxes.
void walk_triangles(DRay r, inout RayState s) {
    for (uint k = 0u; k < pc.item_count; ++k) {
        uint item = pc.item_first + k;
        uvec4 it = items[item];
        double limit = cast_limit(s);
        if (it.x == RAY_ITEM_BOUNDS) {
            // Skip what the box holds when the ray misses it.
            if (!box_hit(r, it.y, limit)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
            continue;
        }
        double t;
        dvec3 w;
        if (triangle_hit(r, triangle_vertices(triangles[it.y]), t_min, limit, t, w) &&
            ray_beats(t, item, s)) {
            s.t = t;
            s.item = item;
            dvec3 f = triangles[it.y].face.xyz;
            s.face = double[3](f.x, f.y, f.z);
        }
    }
}

// A run of solids and their boxes.
void walk_solids(DRay r, inout RayState s) {
    for (uint k = 0u; k < pc.item_count; ++k) {
        uint item = pc.item_first + k;
        uvec4 it = items[item];
        double limit = cast_limit(s);
        if (it.x == RAY_ITEM_BOUNDS) {
            if (!box_hit(r, it.y, limit)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
            continue;
        }
        double t;
        dvec3 n;
        if (solid_first_hit(solids[it.y], r, t_min, t, n) && t < limit &&
            ray_beats(t, item, s)) {
            s.t = t;
            s.item = item;
            s.face = double[3](n.x, n.y, n.z);
        }
    }
}

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    uint y = pc.slice_row0 + g.y;
    uint i = g.y * pc.width + g.x;
    RayState s = states[i];
    if ((pc.first & RAY_WALK_FIRST) != 0u) {
        s.t = 1.0LF;
        s.item = 0xffffffffu;
    }
#ifdef RAY_TRACE
    RayLeg leg;
    bool start = pc.wave == 0u && (pc.first & RAY_WALK_FIRST) != 0u;
    if (!current_leg(i, g.x, y, start, leg)) {
        states[i] = s;
        return;
    }
    DRay r = DRay(leg.origin.xyz, leg.dir.xyz);
    t_min = leg.origin.w;
    // t_max is 1 (a primary ray) or unbounded.
    t_end = leg.dir.w == 1.0LF ? 1.0000000000000002LF : leg.dir.w;
#else
    DRay r = primary_ray(double(g.x) + 0.5LF, double(y) + 0.5LF);
#endif
    // One loop per dispatch (the push constant is uniform): lavapipe runs
    // every branch of a loop body, so a loop over both kinds would pay for
    // the CSG evaluator on every triangle.
    if ((pc.first & RAY_WALK_SOLIDS) != 0u) {
        walk_solids(r, s);
    } else {
        walk_triangles(r, s);
    }
    states[i] = s;
}
