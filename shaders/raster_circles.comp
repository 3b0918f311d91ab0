// Compute-path circles: one invocation per circle, every algorithm in
// include/circle.glsl (integer arithmetic, as the CPU oracle). Overlaps
// resolve by atomicMax on 1-based scene-order ids, as in raster_lines.comp.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

#include "circle.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Circles {
    GpuCircle circles[];
};
layout(std430, set = 0, binding = 1) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 2
#define COMPLETION_SLOT 3
#include "completion.glsl"

void circle_pixel(int x, int y) {
    int i = slice_index(x, y);
    if (i >= 0 && in_clip(x, y)) {
        atomicMax(ids[i], g_circle.id);
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    g_circle = circles[i];
    draw_circle();
    record_completion();
}
