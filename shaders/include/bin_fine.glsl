// The binned strategy's fine pass (bin_common.glsl): one workgroup per
// (tile, chunk of the tile's list), one invocation per pixel, which tests
// its centre against every listed primitive with integer edge functions
// (polygon.glsl) and keeps the winner in a register: the largest scene id
// in 2D (the later shape wins), the smallest (~depth bits << 32 | id) in
// 3D (the nearest, ties to the lower id), exactly the visibility buffer's
// rule. So nothing per pixel needs an atomic while a tile's list fits in
// one chunk: the pixel is read, combined and written once (earlier batches
// were ordered before by a barrier; the line pass after it uses atomicMax).
// Only tiles whose list is split over several chunks combine atomically.
//
// Work item i of the slice is (tile i % T, chunk i / T); the dispatch deals
// them round-robin over pc.interleave runs (workgroup w does item
// (w % runs) * stride + w / runs), so the contiguous blocks of workgroups
// lavapipe's threads take hold tiles from the whole slice.
//
// The includer defines OUTPUT_BINDING's buffer, FINE_MESH for 3D, and
// COMPLETION_SLOT.
layout(local_size_x = BIN_TILE, local_size_y = BIN_TILE) in;

#ifdef FINE_MESH
#include "depth.glsl"
// Depth plane of triangle t (see raster_mesh.comp).
layout(std430, set = 0, binding = 11) readonly buffer Planes {
    vec4 planes[];
};
layout(std430, set = 0, binding = 10) buffer Visibility {
    uint64_t vis[];
};
#else
layout(std430, set = 0, binding = 10) buffer Ids {
    uint ids[];
};
#endif

void main() {
    uint w = gl_WorkGroupID.x + gl_WorkGroupID.y * grid[GRID_X];
    uint runs = max(pc.interleave, 1u);
    uint stride = grid[GRID_STRIDE];
    // the grid's last row may run past the runs
    if (w >= runs * stride) {
        return;
    }
    uint i = (w % runs) * stride + w / runs;
    uint tiles = slice_tiles();
    if (i >= tiles * grid[GRID_CHUNKS]) {
        return;
    }
    uint tile = i % tiles;
    uint n = counts[tile];
    uint start = (i / tiles) * pc.chunk;
    if (start >= n) {
        return;
    }
    uint end = min(n, start + pc.chunk);
    bool split = n > pc.chunk;
    uint base = offsets[tile] + blocks[tile / BIN_SCAN_BLOCK];
    int px = int((tile % pc.tiles_x) * BIN_TILE + gl_LocalInvocationID.x);
    int py = int((pc.tile_row0 + tile / pc.tiles_x) * BIN_TILE + gl_LocalInvocationID.y);
    ivec2 c = ivec2(px, py) * FIXED_ONE + FIXED_ONE / 2;

#ifdef FINE_MESH
    bool fused = (pc.flags & DEPTH_FLAG_FUSED) != 0u;
    uint64_t best = ~0ul;
    for (uint k = start; k < end; k++) {
        uint t = entries[base + k];
        ivec2 a = points[3u * t];
        ivec2 b = points[3u * t + 1u];
        ivec2 d = points[3u * t + 2u];
        int wind = edge_winding(a, b, c) + edge_winding(b, d, c) + edge_winding(d, a, c);
        if (wind == 0) {
            continue;
        }
        float z = plane_depth(planes[t], px, py, fused);
        // GREATER against the cleared depth 0 never passes at 0.
        if (!(z > 0.0)) {
            continue;
        }
        uint64_t key = (uint64_t(~floatBitsToUint(z)) << 32) | uint64_t(pc.id_base + t);
        best = min(best, key);
    }
    bool write = best != ~0ul;
#else
    uint best = 0u;
    for (uint k = start; k < end; k++) {
        GpuPolygon poly = polys[entries[base + k]];
        if (poly.id <= best) {
            continue;
        }
        uint m = poly.point_count;
        ivec2 a = points[poly.first_point + m - 1u];
        int wind = 0;
        for (uint e = 0u; e < m; e++) {
            ivec2 b = points[poly.first_point + e];
            wind += edge_winding(a, b, c);
            a = b;
        }
        if (inside_by_rule(wind, poly.rule)) {
            best = poly.id;
        }
    }
    ivec2 lo = ivec2(pc.clip_min & 0xffffu, pc.clip_min >> 16);
    ivec2 hi = ivec2(pc.clip_max & 0xffffu, pc.clip_max >> 16);
    bool write = best != 0u && all(greaterThanEqual(ivec2(px, py), lo)) && all(lessThan(ivec2(px, py), hi));
#endif
    int row = py - int(pc.slice_row0);
    if (write && uint(px) < pc.width && uint(py) < pc.height && uint(row) < pc.slice_rows) {
        uint at = uint(row) * pc.width + uint(px);
#ifdef FINE_MESH
        if (split) {
            atomicMin(vis[at], best);
        } else {
            vis[at] = min(vis[at], best);
        }
#else
        if (split) {
            atomicMax(ids[at], best);
        } else {
            ids[at] = max(ids[at], best);
        }
#endif
    }
    record_completion();
}
