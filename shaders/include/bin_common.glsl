// The binned strategy's buffers and push constants, shared by all its
// passes (src/raster/binned.rs): every pass declares the same twelve
// bindings, so one descriptor set per primitive batch serves them all.
//
// The passes, per slice of the target and per batch of primitives:
//   bin_count     per work item (a primitive's tile rectangle, or a band of
//                 it): counts[tile] += 1 for every tile it may cover;
//   bin_scan_blocks, bin_scan_top
//                 an exclusive prefix sum of the counts (blocks of
//                 BIN_SCAN_BLOCK tiles, then the blocks), the largest
//                 count, and the fine dispatch written into `grid`;
//   bin_scatter   the same walk as bin_count, appending the primitive to
//                 each tile's list at offsets[tile] + blocks[block];
//   bin_fine      one workgroup per (tile, chunk of its list), one
//                 invocation per pixel: edge functions at the centre.
// The includer defines COMPLETION_SLOT first.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "polygon.glsl"

// Mirrors BinPush in src/raster/binned.rs (64 bytes).
layout(push_constant) uniform BinPush {
    uint width;      // target
    uint height;
    uint slice_row0; // first target row of the output slice (a multiple
    uint slice_rows; // of BIN_TILE) and its rows
    uint tiles_x;    // tiles per row
    uint tile_row0;  // slice_row0 / BIN_TILE
    uint tile_rows;  // tile rows of the slice
    uint count;      // work items (bin_count, bin_scatter) or blocks (scans)
    uint clip_min;   // 2D: clip rectangle, x | y << 16, [min, max)
    uint clip_max;
    uint chunk;      // list entries per fine work item
    uint interleave; // fine work items dealt round-robin into this many runs
    uint id_base;    // 3D: first triangle id of the batch
    uint flags;      // 3D: DEPTH_FLAG_FUSED
    uint capacity;   // entries the entry buffer holds
    uint pad;
} pc;

layout(std430, set = 0, binding = 0) readonly buffer Polygons {
    GpuPolygon polys[];
};
// Vertices in fixed point (1/FIXED_ONE pixel), y down.
layout(std430, set = 0, binding = 1) readonly buffer Points {
    ivec2 points[];
};
// x: primitive; y: tile columns x0 | x1 << 16; z: tile rows y0 | y1 << 16
// (global tile coordinates, [0, 1) ranges), at most BIN_ITEM_TILES tiles.
layout(std430, set = 0, binding = 2) readonly buffer Items {
    uvec4 items[];
};
// Per tile of the slice: list length, offset within its scan block, and
// the scatter's cursor.
layout(std430, set = 0, binding = 3) buffer Counts {
    uint counts[];
};
layout(std430, set = 0, binding = 4) buffer Offsets {
    uint offsets[];
};
// Per scan block: its sum, then (after bin_scan_top) its first entry.
layout(std430, set = 0, binding = 5) buffer Blocks {
    uint blocks[];
};
layout(std430, set = 0, binding = 6) buffer Cursor {
    uint cursor[];
};
// Every tile's list of primitives (batch-local indices).
layout(std430, set = 0, binding = 7) buffer Entries {
    uint entries[];
};
// The fine pass's indirect dispatch and the sizes that made it (words
// 0..BIN_GRID_RUN_WORDS), then the frame's totals (src/constants.rs).
layout(std430, set = 0, binding = 8) buffer Grid {
    uint grid[];
};
#define GRID_X 0
#define GRID_Y 1
#define GRID_Z 2
#define GRID_ITEMS 3   // fine work items of this run
#define GRID_MAX 4     // longest list
#define GRID_STRIDE 5  // work items per interleaved run
#define GRID_CHUNKS 6  // chunks of the longest list
#define GRID_ENTRIES 7 // entries of all lists
// Most workgroups along x of the fine dispatch (the rest go along y).
#define FINE_GX 32768u

#define COMPLETION_BINDING 9
#include "completion.glsl"

uint slice_tiles() {
    return pc.tiles_x * pc.tile_rows;
}
