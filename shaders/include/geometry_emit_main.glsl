// GPU geometry stage, the emit passes (geometry_emit.comp without the
// clipper, on the triangles inside every clip plane; geometry_emit_clipped
// with it, on those that crossed one): each listed input triangle runs
// through the stage again and writes its triangles from its slot, its
// workgroup's exclusive prefix (the scan's) plus its offset within the
// workgroup (the prefix pass's). The output is thus in the CPU stage's
// order, whatever order the lists are in. A triangle that now outputs
// another count than the count and clip passes counted sets an error
// bit, which the host reports. See geometry.glsl.
#define GEOMETRY_EMIT 1
#include "geometry.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
#if GEOMETRY_CLIPPER
    if (i >= header.list_counts[LIST_EMIT_CLIPPED]) {
        return;
    }
    uint tri = emit_clipped_list[i];
#else
    if (i >= header.list_counts[LIST_EMIT]) {
        return;
    }
    uint tri = emit_list[i];
#endif
    uint c = counts[tri];
    uint n = c & 15u;
    uint slot = blocks[tri / WORKGROUP_SIZE] + (c >> 4u);
    if (run_triangle(tri, slot) != n) {
        atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_RECOUNT));
    }
}
