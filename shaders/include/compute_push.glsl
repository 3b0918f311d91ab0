// Push constants of every compute-path pass (the Rust twin is `Push` in
// src/raster/compute.rs, 48 bytes). The id buffer holds one slice of the
// target, rows slice_row0 .. slice_row0 + slice_rows, because one storage
// buffer binding may not exceed maxStorageBufferRange (128 MiB on lavapipe).
layout(push_constant) uniform Push {
    uint width;       // target width
    uint height;      // target height
    uint count;       // invocations with work (lines or band items)
    uint slice_row0;  // first target row held in the id buffer
    uint slice_rows;  // rows held in the id buffer
    uint background;  // RGBA8 (3D shading pass only)
    uint clip_min;    // 2D raster passes: clip rectangle, x | y << 16,
    uint clip_max;    // [min, max) (the whole target when none is set)
    uint id_base;     // 3D passes: first triangle id of this batch,
    uint id_count;    // and how many it holds
    uint flags;       // 3D passes: DEPTH_FLAG_FUSED, FLAG_WRITE_IDS
    uint pad;
} pc;

// Whether pixel (x, y) lies in the 2D scene's clip rectangle.
bool in_clip(int x, int y) {
    ivec2 lo = ivec2(pc.clip_min & 0xffffu, pc.clip_min >> 16);
    ivec2 hi = ivec2(pc.clip_max & 0xffffu, pc.clip_max >> 16);
    return x >= lo.x && x < hi.x && y >= lo.y && y < hi.y;
}

// Index of target pixel (x, y) in the id buffer, or -1 when it is outside
// the target or the slice (clipped, never wrapped).
int slice_index(int x, int y) {
    int row = y - int(pc.slice_row0);
    if (uint(x) >= pc.width || y < 0 || uint(y) >= pc.height || uint(row) >= pc.slice_rows) {
        return -1;
    }
    return row * int(pc.width) + x;
}
