// GPU geometry stage, pass 1 of 3: runs the stage on each input triangle
// without writing it, and stores how many triangles it outputs (counts[])
// and each workgroup's sum (blocks[]), which the scan turns into output
// slots; the GeometryStats counters are summed per workgroup, then once
// into the header. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 0
#include "geometry.glsl"

// Per workgroup: the stats, then (index STAT_OUTPUT) the triangles out.
shared uint group_stats[8];

void main() {
    uint lid = gl_LocalInvocationID.x;
    if (lid < 8u) {
        group_stats[lid] = 0u;
    }
    uint tri = gl_GlobalInvocationID.x;
    if (tri < pc.triangle_count) {
        count_stat(STAT_INPUT);
        uint n = run_triangle(tri, 0u);
        counts[tri] = n;
        stats[STAT_OUTPUT] = n;
    }
    // Sums do not depend on the order, so subgroups may add them up.
    uint sums[7];
    for (uint k = 0u; k < 7u; k++) {
        sums[k] = subgroupAdd(stats[k]);
    }
    barrier();
    if (subgroupElect()) {
        for (uint k = 0u; k < 7u; k++) {
            if (sums[k] != 0u) {
                atomicAdd(group_stats[k], sums[k]);
            }
        }
    }
    barrier();
    if (lid < 7u && group_stats[lid] != 0u) {
        atomicAdd(header.stats[lid], group_stats[lid]);
    }
    if (lid == 0u) {
        blocks[gl_WorkGroupID.x] = group_stats[STAT_OUTPUT];
    }
}
