// Compute-path visibility: rasterizes the 3D triangle soup into a
// visibility buffer, one 64-bit word per pixel holding
// (~depth bits << 32 | triangle index), by atomicMin. Depth is reversed Z
// (nearer is larger) computed exactly as lavapipe computes it
// (depth.glsl); depths in (0, 1] are positive floats, whose bit patterns
// order like the values, so the inverted bits make the nearest triangle
// win and an exact depth tie go to the lower index, whatever order
// invocations run in: the graphics path's GREATER test, in draw order.
// Coverage is the shared scanline fill, so it is exactly the 2D polygon
// rule (top-left, half-open). One dispatch draws one batch of triangles,
// whose ids start at pc.id_base.
//
// With PEEL defined it finds one transparent layer instead (see
// src/raster/peel.rs): binding 3 is that layer's buffer, and a fragment
// counts only when it is strictly nearer than the pixel's opaque surface
// (binding 6, the opaque visibility buffer: the graphics path's GREATER
// test) and its key is greater than the previous layer's (binding 7), so
// the minimum is the next layer front to back.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "trazo_constants.glsl"

#define SCAN_MAX_POINTS 3

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 3) buffer Visibility {
    uint64_t vis[];
};
// Depth plane of triangle t: z = plane.z + plane.x * x + plane.y * y at
// integer pixel (x, y) (lavapipe's set-up, see src/geom/depth.rs).
layout(std430, set = 0, binding = 4) readonly buffer Planes {
    vec4 planes[];
};
#include "compute_push.glsl"
#ifdef PEEL
layout(std430, set = 0, binding = 6) readonly buffer Opaque {
    uint64_t opaque[];
};
layout(std430, set = 0, binding = 7) readonly buffer Previous {
    uint64_t previous[];
};
#endif
#define COMPLETION_BINDING 5
#define COMPLETION_SLOT 0
#include "completion.glsl"
#include "scanline.glsl"
#include "depth.glsl"

void fill(uint row, int x0, int x1, uint id) {
    int srow = int(row) - int(pc.slice_row0);
    if (srow < 0 || srow >= int(pc.slice_rows)) {
        return;
    }
    int a = max(x0, max(g_col0, 0));
    int b = min(x1, min(g_col0 + FILL_CHUNK, int(pc.width)));
    vec4 plane = planes[id];
    bool fused = (pc.flags & DEPTH_FLAG_FUSED) != 0u;
    uint64_t tri = uint64_t(pc.id_base + id);
    for (int x = a; x < b; x++) {
        float z = plane_depth(plane, x, int(row), fused);
        // GREATER against the cleared depth 0 never passes at 0.
        if (!(z > 0.0)) {
            continue;
        }
        uint key = ~floatBitsToUint(z);
        int i = srow * int(pc.width) + x;
        uint64_t word = (uint64_t(key) << 32) | tri;
#ifdef PEEL
        // No opaque surface: its word is all ones, ~ of which is depth 0.
        float opaque_z = uintBitsToFloat(~uint(opaque[i] >> 32));
        if (!(z > opaque_z) || word <= previous[i]) {
            continue;
        }
#endif
        atomicMin(vis[i], word);
    }
}


void main() {
    scan_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
