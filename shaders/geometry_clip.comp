// GPU geometry stage, pass 3: the triangles of clip_list (those that cross
// a clip plane) through the whole stage, clipper included: their counts
// and the stats from the clipper on. An indirect dispatch of as many
// invocations as the list holds. See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 0
#define GEOMETRY_CLIPPER 1
#include "geometry.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint n = 0u;
    if (i < header.list_counts[LIST_CLIP]) {
        uint tri = clip_list[i];
        n = run_triangle(tri, 0u);
        counts[tri] = n | CLIPPED_FLAG;
    }
    // Few triangles clip: one atomic per subgroup and counter.
    for (uint k = 0u; k < uint(STAT_OUTPUT); k++) {
        uint sum = subgroupAdd(stats[k]);
        if (subgroupElect() && sum != 0u) {
            atomicAdd(header.stats[k], sum);
        }
    }
}
