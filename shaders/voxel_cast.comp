// Voxel strategies, pass 1: ray_cast.comp's loop over chunks of items
// (triangles and exact primitives as there), with voxelised CSG objects
// marched through their grid or octree (voxel_march.glsl). The hit's face
// code goes in the state's spare word for the shading pass. Ties go to the
// earlier object (ray_beats), as in `rays`.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define RAY_BINDING 0
#include "ray_scene.glsl"
#define VOXEL_BINDING 8
#include "voxel_march.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// The item kind of a voxelised object (src/raster/voxels.rs VOXEL_ITEM);
// y indexes voxel_objects.
const uint VOXEL_ITEM = 100u;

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
        s.pad = 0u;
    }
    DRay r = primary_ray(double(g.x) + 0.5LF, double(y) + 0.5LF);
    for (uint k = 0u; k < pc.item_count; ++k) {
        uint item = pc.item_first + k;
        uvec4 it = items[item];
        double limit = ray_limit(s);
        double t;
        if (it.x == RAY_ITEM_BOUNDS) {
            if (!box_hit(r, it.y, limit)) {
                k += min(it.w, pc.item_count - 1u - k);
            }
        } else if (it.x == RAY_ITEM_TRIANGLE) {
            dvec3 w;
            if (triangle_hit(r, triangle_vertices(triangles[it.y]), 0.0LF, limit, t, w) && ray_beats(t, item, s)) {
                s.t = t;
                s.item = item;
            }
        } else if (it.x == VOXEL_ITEM) {
            // Marched to t = 1 (the back plane), as on the host, then
            // compared: the same hit whatever came before.
            // The spare word: the face code, and VOXEL_TRUNCATED (sticky)
            // if any walk ran out of steps.
            uint face;
            if (voxel_hit(voxel_objects[it.y], r, 1.0LF, t, face)) {
                if (t < limit && ray_beats(t, item, s)) {
                    s.t = t;
                    s.item = item;
                    s.pad = (s.pad & VOXEL_TRUNCATED) | face;
                }
            } else {
                s.pad |= face & VOXEL_TRUNCATED;
            }
        } else {
            dvec3 n;
            if (solid_first_hit(solids[it.y], r, 0.0LF, t, n) && t < limit && ray_beats(t, item, s)) {
                s.t = t;
                s.item = item;
            }
        }
    }
    states[i] = s;
}
