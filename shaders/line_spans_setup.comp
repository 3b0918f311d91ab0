// The `spans` strategy's set-up: one invocation per line (in the host's
// cost order) repeats the one-invocation pass's set-up (line_start in
// line.glsl, lavapipe's parallelogram included) once and stores the state
// at step 0, which every span of the line starts from. The f32 algorithms
// have no closed form that repeats their accumulation bit for bit, so for
// them this pass steps the whole line, f32 arithmetic only (no pixels),
// and stores the state at the start of each span.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

#include "compute_push.glsl"
#include "line_spans.glsl"
#include "line.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Lines {
    SpanLine lines[];
};
// Line indices, cheapest last (see order_by_cost in line_spans.rs).
layout(std430, set = 0, binding = 1) readonly buffer Order {
    uint order[];
};
layout(std430, set = 0, binding = 2) writeonly buffer States {
    LineState states[];
};
// Per span slot, f32 lines only: (q, fe bits) at the span's first step.
layout(std430, set = 0, binding = 3) writeonly buffer Starts {
    uvec2 starts[];
};
#define COMPLETION_BINDING 4
#define COMPLETION_SLOT 2
#include "completion.glsl"

void main() {
    uint i = interleaved_index();
    if (i >= pc.count) {
        return;
    }
    uint index = order[i];
    SpanLine line = lines[index];
    LineState s = line_start(line.from, line.to, line.algorithm);
    states[index] = s;
    int plots = s.plots;
    if (line.algorithm == ALGO_BRESENHAM_FLOAT || line.algorithm == ALGO_DDA) {
        uint slot = line.first_span;
        uint end = line.first_span + line.spans;
        int left = 0;
        for (; s.plots > 0; s.plots--) {
            if (left == 0) {
                if (slot < end) {
                    starts[slot] = uvec2(uint(s.q), floatBitsToUint(s.fe));
                }
                slot++;
                left = LINE_SPAN;
            }
            left--;
            line_step_f32(s);
        }
    }
    // A line with more pixels than its spans hold would lose some: the
    // host sized them from its end points (see spans_of in line_spans.rs),
    // and a line it sized wrongly is not counted, so the render fails.
    if (uint(max(plots, 0)) <= line.spans * uint(LINE_SPAN)) {
        record_completion();
    }
}
