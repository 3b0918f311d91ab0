// The `spans` strategy's raster pass: one invocation per span of LINE_SPAN
// steps of a line. Each resumes its line at its first step k from the
// state the set-up pass stored for step 0 (line_spans_setup.comp) and
// plots exactly the pixels the sequential algorithm plots there:
//   bresenham (lavapipe's walk): at major step t the side planes 0 and 2
//     admit exactly one minor coordinate (they are one pixel apart and only
//     one of them is inclusive), so u(t) is the first u with e0 > 0, one
//     64-bit floor division at step k, as the walk itself starts; from
//     there the quotient is stepped (integer_span below), so the band
//     tests, 64-bit in the walk, become one 32-bit remainder;
//   bresenham_classic: after k steps the minor axis has moved
//     q = floor((2k dmin + dmaj) / (2 dmaj)) times, and the error term is
//     -dmaj + 2k dmin - 2 dmaj q; then the same stepping;
//   bresenham_float and dda: no closed form repeats their f32 accumulation
//     bit for bit, so the set-up pass stepped the line and stored the f32
//     state at each span's first step; the span steps on from it
//     (line_steps_as in line.glsl).
// Scene order as everywhere: atomicMax of 1-based ids; resolve.comp
// applies colours.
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
    if (i >= 0 && in_clip(x, y)) {
        atomicMax(ids[i], g_id);
    }
}

// floor(a / b) for b > 0, with one division.
int64_t floor_div_once(int64_t a, int64_t b) {
    return (a - (a < 0l ? b - 1l : 0l)) / b;
}
int floor_div_once(int a, int b) {
    return (a - (a < 0 ? b - 1 : 0)) / b;
}

// Both Bresenhams as one 32-bit stepping: per step the minor coordinate u
// moves by `a`, the remainder r drops by b (0 <= b <= m), and when r goes
// negative it wraps by m and u moves by `s` once more.
//   classic: r = -E - 1 in [0, 2 dmaj); a = 0, b = 2 dmin, m = 2 dmaj.
//   walk: at step k the pixel is u = floor(N / D) + 1 with N the negated
//     plane-0 edge function at u = 0 and D = 256 kmin0 its change per minor
//     step; N falls by 256 K = dmaj0 per major step. N mod D is 256 r + rho,
//     with rho = (-c0) mod 256 fixed, so r in [0, kmin0) carries it all:
//     K = A kmin0 + B (floor division), a = -A, b = B, m = kmin0, s = -1.
void integer_span(int major, int p, int smaj, int u, int r, int a, int b, int m, int s,
                  int count) {
    for (int n = 0; n < count; n++) {
        line_plot(major, p, u);
        p += smaj;
        u += a;
        r -= b;
        if (r < 0) {
            r += m;
            u += s;
        }
    }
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
        int count = min(s.plots - k, LINE_SPAN);
        int p = s.p + s.smaj * k;
        int64_t k64 = int64_t(k);
        bool walk = s.algorithm == ALGO_BRESENHAM;
        bool classic = s.algorithm == ALGO_BRESENHAM_CLASSIC;
        if (walk || classic) {
            // one 64-bit division finds the minor coordinate at step k
            int64_t num = walk ? s.dmin0 * int64_t(s.q) - s.e0 - s.dmaj0 * k64
                               : k64 * s.dmaj0 - s.e0;
            int64_t den = max(s.dmin0, 1l);
            int64_t quo = floor_div_once(num, den);
            int rem = int(num - quo * den);
            int kk = int(s.dmaj0 >> 8);
            int km = max(int(s.dmin0 >> 8), 1);
            int whole = floor_div_once(kk, km);
            if (walk) {
                integer_span(s.major, p, s.smaj, int(quo) + 1, rem >> 8, -whole,
                             kk - whole * km, km, -1, count);
            } else {
                integer_span(s.major, p, s.smaj, s.q + s.smin * int(quo),
                             int(s.dmin0) - rem - 1, 0, int(s.dmaj0), int(s.dmin0), s.smin,
                             count);
            }
        } else {
            uvec2 start = starts[line.first_span + item.y];
            s.q = int(start.x);
            s.fe = uintBitsToFloat(start.y);
            s.p = p;
            s.plots = count;
            if (s.algorithm == ALGO_BRESENHAM_FLOAT) {
                line_steps_as(s, ALGO_BRESENHAM_FLOAT);
            } else {
                line_steps_as(s, ALGO_DDA);
            }
        }
    }
    record_completion();
}
