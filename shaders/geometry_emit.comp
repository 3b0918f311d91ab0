// GPU geometry stage, pass 6: runs the stage again on each input
// triangle of emit_list (those that output any; an indirect dispatch of
// as many) and writes its triangles from its slot: its workgroup's
// exclusive prefix (the scan's) plus its offset within the workgroup (the
// prefix pass's). The output is thus in the CPU stage's order, whatever
// order the list is in. A triangle that now outputs another count than
// the count and clip passes counted sets an error bit, which the host reports. See
// include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 1
#define GEOMETRY_CLIPPER 1
#include "geometry.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= header.list_counts[LIST_EMIT]) {
        return;
    }
    uint tri = emit_list[i];
    uint c = counts[tri];
    uint n = c & 15u;
    uint slot = blocks[tri / WORKGROUP_SIZE] + (c >> 4u);
    if (run_triangle(tri, slot) != n) {
        atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_RECOUNT));
    }
}
