// GPU geometry stage, pass 3 of 3: runs the stage again on each input
// triangle that outputs any, and writes its triangles from its slot: the
// workgroup's exclusive prefix (from the scan) plus the prefix of the
// counts within the workgroup. The output is thus in the CPU stage's
// order. A triangle that now outputs another count than pass 1 counted
// sets an error bit, which the host reports. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 1
#include "geometry.glsl"

void main() {
    uint lid = gl_LocalInvocationID.x;
    uint tri = gl_GlobalInvocationID.x;
    uint n = tri < pc.triangle_count ? counts[tri] : 0u;
    group_counts[lid] = n;
    barrier();
    // Inclusive scan of the workgroup's counts (Hillis-Steele).
    for (uint d = 1u; d < WORKGROUP_SIZE; d <<= 1u) {
        uint v = lid >= d ? group_counts[lid - d] : 0u;
        barrier();
        group_counts[lid] += v;
        barrier();
    }
    if (n > 0u) {
        uint slot = blocks[gl_WorkGroupID.x] + group_counts[lid] - n;
        if (run_triangle(tri, slot) != n) {
            atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_RECOUNT));
        }
    }
}
