// GPU geometry stage, pass 1: runs the stage on each input triangle
// without writing it, as far as the clipper: it stores how many triangles
// each outputs (counts[]) and lists those that cross a clip plane for the
// clip pass (clip_list, counts[] NEEDS_CLIPPER meanwhile). GeometryStats
// are summed per workgroup, then once into the header. Passes, in order:
// count, args, clip, prefix, scan, emit. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 0
#define GEOMETRY_CLIPPER 0
#include "geometry.glsl"

shared uint group_stats[8];

void main() {
    uint lid = gl_LocalInvocationID.x;
    if (lid < 8u) {
        group_stats[lid] = 0u;
    }
    uint tri = gl_GlobalInvocationID.x;
    uint n = 0u;
    if (tri < pc.triangle_count) {
        count_stat(STAT_INPUT);
        n = run_triangle(tri, 0u);
        counts[tri] = n;
    }
    append(LIST_CLIP, n == NEEDS_CLIPPER, tri);
    uint sums[STAT_OUTPUT];
    for (uint k = 0u; k < uint(STAT_OUTPUT); k++) {
        sums[k] = subgroupAdd(stats[k]);
    }
    barrier();
    if (subgroupElect()) {
        for (uint k = 0u; k < uint(STAT_OUTPUT); k++) {
            if (sums[k] != 0u) {
                atomicAdd(group_stats[k], sums[k]);
            }
        }
    }
    barrier();
    if (lid < uint(STAT_OUTPUT) && group_stats[lid] != 0u) {
        atomicAdd(header.stats[lid], group_stats[lid]);
    }
}
