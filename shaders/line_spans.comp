// The `spans` strategy's raster pass: one invocation per span of LINE_SPAN
// steps of a line. Each resumes its line at step k from the state the
// set-up pass stored for step 0 (line_spans_setup.comp), in closed form for
// the integer algorithms:
//   bresenham (lavapipe's walk): at major step t the side planes 0 and 2
//     admit exactly one minor coordinate (they are one pixel apart and only
//     one of them is inclusive), so u(t) is the first u with e0 > 0: one
//     64-bit floor division, as the walk itself starts;
//   bresenham_classic: after k steps the minor axis has moved
//     q = floor((2k dmin + dmaj) / (2 dmaj)) times, and the error term is
//     -dmaj + 2k dmin - 2 dmaj q;
// and, for the f32 algorithms, from the state the set-up pass stored at
// the span's first step. Then it steps like the one-invocation pass
// (line_steps in line.glsl), so every span plots exactly the pixels the
// sequential algorithm plots there. Scene order as everywhere: atomicMax
// of 1-based ids; resolve.comp applies colours.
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
layout(std430, set = 0, binding = 1) readonly buffer States {
    LineState states[];
};
layout(std430, set = 0, binding = 2) readonly buffer Starts {
    uvec2 starts[];
};
// (line index, span index within the line), cheapest last.
layout(std430, set = 0, binding = 3) readonly buffer Spans {
    uvec2 spans[];
};
layout(std430, set = 0, binding = 4) buffer Ids {
    uint ids[];
};
#define COMPLETION_BINDING 5
#define COMPLETION_SLOT 0
#include "completion.glsl"

uint g_id;

void line_pixel(int x, int y) {
    // Clip, never wrap: negative coordinates fail the unsigned compare.
    int i = slice_index(x, y);
    // Most pixels already hold a later line's id: a plain load then
    // spares the (compare-and-swap) atomic.
    if (i >= 0 && in_clip(x, y) && ids[i] < g_id) {
        atomicMax(ids[i], g_id);
    }
}

// The state of `line` at step k (0 <= k < s.plots), from its step-0 state.
LineState line_at(SpanLine line, uint span, LineState s, int k) {
    int64_t k64 = int64_t(k);
    if (s.algorithm == ALGO_BRESENHAM) {
        int64_t e0 = s.e0 + s.dmaj0 * k64;
        int64_t du = floor_div64(-e0, s.dmin0) + 1l;
        s.q += int(du);
        s.e0 = e0 + s.dmin0 * du;
        s.e2 += s.dmaj2 * k64 + s.dmin2 * du;
    } else if (s.algorithm == ALGO_BRESENHAM_CLASSIC) {
        // dmaj0 = 2 dmin, dmin0 = 2 dmaj, e0 = -dmaj
        int64_t moves = (k64 * s.dmaj0 - s.e0) / s.dmin0;
        s.q += s.smin * int(moves);
        s.e0 += k64 * s.dmaj0 - s.dmin0 * moves;
    } else {
        uvec2 start = starts[line.first_span + span];
        s.q = int(start.x);
        s.fe = uintBitsToFloat(start.y);
    }
    s.p += s.smaj * k;
    s.plots -= k;
    return s;
}

void main() {
    uint i = interleaved_index();
    if (i >= pc.count) {
        return;
    }
    uvec2 item = spans[i];
    SpanLine line = lines[item.x];
    LineState s = states[item.x];
    g_id = line.id;
    int k = int(item.y) * LINE_SPAN;
    if (k < s.plots) {
        s = line_at(line, item.y, s, k);
        s.plots = min(s.plots, LINE_SPAN);
        // a loop per algorithm: the host sorts spans by algorithm, so a
        // vector runs one of them and merely enters the others
        if (s.algorithm == ALGO_BRESENHAM) {
            line_steps_as(s, ALGO_BRESENHAM);
        } else if (s.algorithm == ALGO_BRESENHAM_CLASSIC) {
            line_steps_as(s, ALGO_BRESENHAM_CLASSIC);
        } else if (s.algorithm == ALGO_BRESENHAM_FLOAT) {
            line_steps_as(s, ALGO_BRESENHAM_FLOAT);
        } else {
            line_steps_as(s, ALGO_DDA);
        }
    }
    record_completion();
}
