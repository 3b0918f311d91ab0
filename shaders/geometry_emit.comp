// GPU geometry stage, pass 3 of 3: runs the stage again on each input
// triangle that outputs any, and writes its triangles from its slot: the
// workgroup's exclusive prefix (from the scan) plus the sum of the counts
// of the workgroup's earlier triangles. The output is thus in the CPU stage's
// order. A triangle that now outputs another count than pass 1 counted
// sets an error bit, which the host reports. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 1
#include "geometry.glsl"

shared uint group_counts[WORKGROUP_SIZE];

void main() {
    uint lid = gl_LocalInvocationID.x;
    uint tri = gl_GlobalInvocationID.x;
    uint n = tri < pc.triangle_count ? counts[tri] : 0u;
    group_counts[lid] = n;
    barrier();
    if (n > 0u) {
        // The workgroup's earlier triangles come first (a serial prefix:
        // at most WORKGROUP_SIZE - 1 shared loads, one barrier).
        uint slot = blocks[gl_WorkGroupID.x];
        for (uint j = 0u; j < lid; j++) {
            slot += group_counts[j];
        }
        if (run_triangle(tri, slot) != n) {
            atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_RECOUNT));
        }
    }
}
