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
        atomicMin(vis[srow * int(pc.width) + x], (uint64_t(key) << 32) | tri);
    }
}


void main() {
    scan_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
