// Compute-path lines: one invocation per line, walking its pixels with the
// same integer/f32 steps as the CPU oracle (include/line.glsl), every
// algorithm in one shared loop. Overlaps resolve by atomicMax on 1-based
// scene-order ids, so the later primitive wins whatever order invocations
// run in; colours are applied by resolve.comp.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

struct GpuLine {
    ivec2 from;
    ivec2 to;
    uint algorithm;
    uint id;
    uint pad0;
    uint pad1;
};

layout(std430, set = 0, binding = 0) readonly buffer Lines {
    GpuLine lines[];
};
layout(std430, set = 0, binding = 1) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 2
#define COMPLETION_SLOT 0
#include "completion.glsl"

uint g_id;

#include "line.glsl"

void line_pixel(int x, int y) {
    // Clip, never wrap: negative coordinates fail the unsigned compare.
    int i = slice_index(x, y);
    if (i >= 0 && in_clip(x, y)) {
        atomicMax(ids[i], g_id);
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    GpuLine line = lines[i];
    g_id = line.id;
    draw_line(line.from, line.to, line.algorithm);
    record_completion();
}
