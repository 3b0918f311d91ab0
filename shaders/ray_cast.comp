// Ray caster, pass 1 (one dispatch per chunk of items, in scene order):
// each invocation casts its pixel's primary ray against the chunk's items
// (triangles by the watertight test, solids by CSG classification, all in
// f64) and keeps the nearest hit in the pixel's state. Strictly nearer
// wins, so on a tie the earlier item (the earlier object, then the earlier
// triangle) keeps the pixel, as on the host (ray::world).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define RAY_BINDING 0
#include "ray_scene.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 7) buffer States {
    RayState states[];
};

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    uint y = pc.slice_row0 + g.y;
    uint i = g.y * pc.width + g.x;
    RayState s = states[i];
    if (pc.first != 0u) {
        s.t = 1.0LF;
        s.item = 0xffffffffu;
    }
    DRay r = primary_ray(double(g.x) + 0.5LF, double(y) + 0.5LF);
    // t <= 1 for the first hit (the back plane is inside the view volume).
    const double past_one = 1.0000000000000002LF;
    for (uint k = 0u; k < pc.item_count; ++k) {
        uint item = pc.item_first + k;
        uvec4 it = items[item];
        double limit = s.item == 0xffffffffu ? past_one : s.t;
        double t;
        if (it.x == RAY_ITEM_BOUNDS) {
            // Skip what the box holds when the ray misses it.
            if (!box_hit(r, it.y, limit)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
        } else if (it.x == RAY_ITEM_TRIANGLE) {
            dvec3 w;
            if (triangle_hit(r, triangle_vertices(triangles[it.y]), 0.0LF, limit, t, w)) {
                s.t = t;
                s.item = item;
                s.face = triangles[it.y].face;
            }
        } else {
            vec3 n;
            if (solid_first_hit(solids[it.y], r, 0.0LF, t, n) && t < limit) {
                s.t = t;
                s.item = item;
                s.face = vec4(n, 0.0);
            }
        }
    }
    states[i] = s;
}
