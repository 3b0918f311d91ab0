// GPU geometry stage, pass 1 of 3: runs the stage on each input triangle
// without writing it, and stores how many triangles it outputs (counts[])
// and each workgroup's sum (blocks[]), which the scan turns into output
// slots; the GeometryStats counters are summed per workgroup, then once
// into the header. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 0
#include "geometry.glsl"

void main() {
    uint lid = gl_LocalInvocationID.x;
    if (lid < 8u) {
        group_stats[lid] = 0u;
    }
    barrier();
    uint tri = gl_GlobalInvocationID.x;
    if (tri < pc.triangle_count) {
        atomicAdd(group_stats[STAT_INPUT], 1u);
        uint n = run_triangle(tri, 0u);
        counts[tri] = n;
        atomicAdd(group_stats[STAT_OUTPUT], n);
    }
    barrier();
    if (lid < 8u && group_stats[lid] != 0u) {
        atomicAdd(header.stats[lid], group_stats[lid]);
    }
    if (lid == 0u) {
        blocks[gl_WorkGroupID.x] = group_stats[STAT_OUTPUT];
    }
}
