// Binned strategy, pass 2a: one invocation per block of BIN_SCAN_BLOCK
// tiles writes each tile's offset within its block and the block's sum,
// and adds its longest list and its fine work items to the grid
// (bin_common.glsl).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 2
#include "bin_common.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

void main() {
    uint b = gl_GlobalInvocationID.x;
    if (b >= pc.count) {
        return;
    }
    uint t0 = b * BIN_SCAN_BLOCK;
    uint t1 = min(t0 + BIN_SCAN_BLOCK, slice_tiles());
    uint sum = 0u;
    uint longest = 0u;
    uint work = 0u;
    for (uint t = t0; t < t1; t++) {
        uint c = counts[t];
        offsets[t] = sum;
        sum += c;
        longest = max(longest, c);
        work += (c + pc.chunk - 1u) / pc.chunk;
    }
    blocks[b] = sum;
    atomicMax(grid[GRID_MAX], longest);
    atomicAdd(grid[GRID_ITEMS], work);
    record_completion();
}
