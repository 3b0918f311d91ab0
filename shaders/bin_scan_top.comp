// Binned strategy, pass 2b: one invocation turns the block sums into each
// block's first entry and writes the fine pass's indirect dispatch
// (bin_common.glsl): every (tile, chunk) pair for as many chunks as the
// longest list has, dealt round-robin into pc.interleave runs so each of
// lavapipe's threads, which take contiguous blocks of workgroups, gets
// tiles from all over the slice.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 2
#include "bin_common.glsl"

layout(local_size_x = 1) in;

void main() {
    uint sum = 0u;
    for (uint b = 0u; b < pc.count; b++) {
        uint s = blocks[b];
        blocks[b] = sum;
        sum += s;
    }
    uint chunks = (grid[GRID_MAX] + pc.chunk - 1u) / pc.chunk;
    uint total = slice_tiles() * chunks;
    uint runs = max(pc.interleave, 1u);
    uint stride = (total + runs - 1u) / runs;
    uint groups = runs * stride;
    uint gx = min(groups, FINE_GX);
    grid[GRID_X] = gx;
    grid[GRID_Y] = gx == 0u ? 0u : (groups + gx - 1u) / gx;
    grid[GRID_Z] = gx == 0u ? 0u : 1u;
    grid[GRID_STRIDE] = stride;
    grid[GRID_CHUNKS] = chunks;
    grid[GRID_ENTRIES] = sum;
    grid[BIN_GRID_FINE_ITEMS] += grid[GRID_ITEMS];
    if (sum > pc.capacity) {
        grid[BIN_GRID_OVERFLOW] += 1u;
    }
    record_completion();
}
