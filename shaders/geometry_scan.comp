// GPU geometry stage, pass 5: one workgroup turns the per-workgroup
// output counts of the prefix pass into exclusive prefixes (each invocation sums a
// contiguous chunk, the chunk sums are scanned in shared memory, then each
// chunk is rewritten), and writes the total and the indirect draw command
// (three vertices per triangle that fits the capacity) and the emit
// passes' dispatches (a workgroup per WORKGROUP_SIZE listed triangles)
// into the header.
// Each invocation loops twice over ceil(block_count / WORKGROUP_SIZE)
// blocks; the host keeps that within the loop budget.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "geometry_io.glsl"

shared uint chunk_sums[WORKGROUP_SIZE];

void main() {
    uint lid = gl_LocalInvocationID.x;
    uint per = (pc.block_count + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    uint first = lid * per;
    uint last = min(first + per, pc.block_count);
    uint sum = 0u;
    for (uint b = first; b < last; b++) {
        sum += blocks[b];
    }
    chunk_sums[lid] = sum;
    barrier();
    for (uint d = 1u; d < WORKGROUP_SIZE; d <<= 1u) {
        uint v = lid >= d ? chunk_sums[lid - d] : 0u;
        barrier();
        chunk_sums[lid] += v;
        barrier();
    }
    uint run = chunk_sums[lid] - sum;
    for (uint b = first; b < last; b++) {
        uint v = blocks[b];
        blocks[b] = run;
        run += v;
    }
    if (lid == WORKGROUP_SIZE - 1u) {
        uint total = chunk_sums[lid];
        uint written = min(total, pc.capacity);
        header.total = total;
        header.written = written;
        header.vertex_count = 3u * written;
        header.instance_count = 1u;
        header.first_vertex = 0u;
        header.first_instance = 0u;
        uint g = WORKGROUP_SIZE;
        header.emit_groups = uvec3((header.list_counts[LIST_EMIT] + g - 1u) / g, 1u, 1u);
        header.emit_clipped_groups =
            uvec3((header.list_counts[LIST_EMIT_CLIPPED] + g - 1u) / g, 1u, 1u);
    }
}
