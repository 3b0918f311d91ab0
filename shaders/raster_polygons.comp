// Compute-path polygons: one invocation per (polygon, band of scanlines,
// chunk of columns), filled by the shared scanline code in scanline.glsl.
// Overlaps resolve by atomicMax on 1-based scene-order ids (colours come
// from resolve.comp).
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 3) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"
#include "scanline.glsl"

void fill(uint row, int x0, int x1, uint id) {
    int srow = int(row) - int(pc.slice_row0);
    if (srow < 0 || srow >= int(pc.slice_rows)) {
        return;
    }
    int a = max(x0, max(g_col0, 0));
    int b = min(x1, min(g_col0 + FILL_CHUNK, int(pc.width)));
    // the 2D scene's clip rectangle
    if (int(row) < int(pc.clip_min >> 16) || int(row) >= int(pc.clip_max >> 16)) {
        return;
    }
    a = max(a, int(pc.clip_min & 0xffffu));
    b = min(b, int(pc.clip_max & 0xffffu));
    for (int x = a; x < b; x++) {
        atomicMax(ids[srow * int(pc.width) + x], id);
    }
}


void main() {
    scan_item(gl_GlobalInvocationID.x);
}
