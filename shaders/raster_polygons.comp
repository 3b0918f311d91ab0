// Compute-path polygons: one invocation per (polygon, band of scanlines,
// chunk of columns), filled by the shared scanline code in scanline.glsl.
// Overlaps resolve by atomicMax on 1-based scene-order ids (colours come
// from resolve.comp).
//
// A row's spans are collected first and filled once the row's crossings
// are done (row_end): its first span by a loop of its own, all the others
// by one second loop. llvmpipe counts loop iterations per SIMD vector, so a
// fill loop per span would cost, per row, the widest first span of any lane
// plus the widest second span, and so on, up to 8 chunks wide; this costs
// at most two chunks (one for triangles), plus a pass per span. Most rows
// have one span, which then never touches the arrays.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 3) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 4
#define COMPLETION_SLOT 1
#include "completion.glsl"
#define SCAN_ROW_END
#include "scanline.glsl"

// The current row's spans, cut to the item's chunk, the target and the
// clip: the first in registers, the others in arrays (a row of n <= 256
// crossings has at most n / 2 spans).
int s_a = 0;
int s_b = 0;
int s_more_a[MAX_POLYGON_POINTS / 2];
int s_more_b[MAX_POLYGON_POINTS / 2];
int s_count = 0;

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
    if (a >= b) {
        return;
    }
    if (s_count == 0) {
        s_a = a;
        s_b = b;
    } else {
        s_more_a[s_count - 1] = a;
        s_more_b[s_count - 1] = b;
    }
    s_count++;
}

// The first span, then one pass per pixel of the others plus one to reach
// each of them (see item_iterations in src/raster/compute.rs).
void row_end(uint row, uint id) {
    int base = (int(row) - int(pc.slice_row0)) * int(pc.width);
    int end = s_count > 0 ? s_b : s_a;
    for (int x = s_a; x < end; x++) {
        atomicMax(ids[base + x], id);
    }
    int k = 1;
    int x = 0;
    end = 0;
    for (;;) {
        if (x >= end) {
            if (k >= s_count) {
                break;
            }
            x = s_more_a[k - 1];
            end = s_more_b[k - 1];
            k++;
            continue;
        }
        atomicMax(ids[base + x], id);
        x++;
    }
    s_count = 0;
}

void main() {
    scan_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
