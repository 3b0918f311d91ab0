// Compute-path visibility: rasterizes the 3D triangle soup into a
// visibility buffer, one 64-bit word per pixel holding
// (depth bits << 32 | triangle index), by atomicMin. Depths in [0, 1) are
// non-negative floats, whose bit patterns order like the values, so the
// nearest triangle wins and an exact depth tie goes to the lower index,
// whatever order invocations run in. Coverage is the shared scanline fill,
// so it is exactly the 2D polygon rule (top-left, half-open).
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
// Depth plane of triangle t in pixels relative to its first vertex:
// z = w + x * dx + y * dy (x, y, w of the vec4).
layout(std430, set = 0, binding = 4) readonly buffer Planes {
    vec4 planes[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 5
#define COMPLETION_SLOT 0
#include "completion.glsl"
#include "scanline.glsl"

void fill(uint row, int x0, int x1, uint id) {
    int srow = int(row) - int(pc.slice_row0);
    if (srow < 0 || srow >= int(pc.slice_rows)) {
        return;
    }
    int a = max(x0, max(g_col0, 0));
    int b = min(x1, min(g_col0 + FILL_CHUNK, int(pc.width)));
    vec4 plane = planes[id];
    ivec2 v0 = points[3u * id];
    const float inv_one = 1.0 / float(FIXED_ONE);
    float dy = float(int(row) * FIXED_ONE + FIXED_ONE / 2 - v0.y) * inv_one;
    float zrow = plane.w + plane.y * dy;
    for (int x = a; x < b; x++) {
        float dx = float(x * FIXED_ONE + FIXED_ONE / 2 - v0.x) * inv_one;
        float z = zrow + plane.x * dx;
        // Vulkan's LESS test against a cleared depth of 1.0 never passes at 1.
        if (!(z < 1.0)) {
            continue;
        }
        uint bits = z > 0.0 ? floatBitsToUint(z) : 0u;
        atomicMin(vis[srow * int(pc.width) + x], (uint64_t(bits) << 32) | uint64_t(id));
    }
}


void main() {
    scan_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
