// Line algorithms, repeating src/raster/cpu/line.rs operation for operation
// (the set-up is in line_setup.glsl). The includer defines
// `void line_pixel(int x, int y)`, called once per pixel, in order from
// start to end, unclipped.
//
// Needs GL_EXT_shader_explicit_arithmetic_types_int64 and trazo_constants.glsl.

#include "line_setup.glsl"

void line_pixel(int x, int y);

void line_plot(int major, int a, int b) {
    if (major == 0) {
        line_pixel(a, b);
    } else {
        line_pixel(b, a);
    }
}

// A line being stepped, every algorithm's variables in one struct: the
// one-invocation pass (draw_line) keeps it in registers, the span passes
// store it per line (line_spans_setup.comp) and resume it at any step.
// `precise` cannot qualify struct members, so the steps below copy fe and m
// into precise locals.
struct LineState {
    // classic: e0 error term, + dmaj0 (2 dmin) per step, - dmin0 (2 dmaj)
    //   per minor step;
    // walk (lavapipe's bresenham): side planes 0 and 2 (e0, e2), their
    //   change per major step (dmaj0, dmaj2) and per minor step (dmin0,
    //   dmin2).
    int64_t e0;
    int64_t e2;
    int64_t dmaj0;
    int64_t dmaj2;
    int64_t dmin0;
    int64_t dmin2;
    uint algorithm;
    int major; // 0: x-major
    int p;     // major coordinate
    int q;     // minor coordinate (all but dda)
    int smaj;
    int smin;
    int plots; // pixels left to plot
    float fe;  // float: error term; dda: minor coordinate
    float m;   // float: |slope|; dda: slope
    uint pad;
};

// bresenham: lavapipe's walk (line_setup.glsl): after a major step, minor
//   moves up while e0 <= 0, then down while e2 <= 0, then the pixel is
//   plotted.
// bresenham_classic: textbook integer Bresenham: E = -dmaj; per step
//   E += 2 dmin; E >= 0 steps the minor axis and E -= 2 dmaj.
// bresenham_float: an f32 error term: e += |m|; e >= 0.5 steps, e -= 1.
// dda: minor starts at the start's minor coordinate, += m per step (f32),
//   pixel = floor(minor + 0.5).
LineState line_start(ivec2 from, ivec2 to, uint algorithm) {
    LineState s;
    s.algorithm = algorithm;
    s.major = 0;
    s.p = 0;
    s.q = 0;
    s.smaj = 1;
    s.smin = 1;
    s.plots = 0;
    s.fe = 0.0;
    s.m = 0.0;
    s.pad = 0u;
    s.e0 = 0l;
    s.e2 = 0l;
    s.dmaj0 = 0l;
    s.dmaj2 = 0l;
    s.dmin0 = 0l;
    s.dmin2 = 0l;
    if (algorithm == ALGO_BRESENHAM) {
        if (!lavapipe_walk(from, to, s.major, s.p, s.q, s.smaj, s.plots, s.e0, s.e2, s.dmaj0,
                           s.dmaj2, s.dmin0, s.dmin2)) {
            s.plots = 0;
        }
        return s;
    }
    LineAxes a = line_axes(from, to);
    s.major = a.major;
    s.p = from[a.major];
    s.q = from[1 - a.major];
    s.smaj = a.smaj;
    s.smin = a.smin;
    s.plots = a.dmaj;
    if (a.dmaj != 0) {
        if (algorithm == ALGO_BRESENHAM_CLASSIC) {
            s.e0 = -int64_t(a.dmaj);
            s.dmaj0 = 2l * int64_t(a.dmin);
            s.dmin0 = 2l * int64_t(a.dmaj);
        } else if (algorithm == ALGO_BRESENHAM_FLOAT) {
            s.m = div_rn(a.dmin, a.dmaj);
        } else {
            s.m = div_rn(a.smin * a.dmin, a.dmaj);
            s.fe = float(s.q);
        }
    }
    return s;
}

// The f32 algorithms' step after a pixel (the minor axis and fe; the
// caller moves p). No closed form repeats this accumulation bit for bit,
// so these lines are only ever stepped one pixel at a time.
void line_step_f32(inout LineState s) {
    precise float fe = s.fe;
    precise float m = s.m;
    fe = fe + m;
    if (s.algorithm == ALGO_BRESENHAM_FLOAT && fe >= 0.5) {
        s.q += s.smin;
        fe = fe - 1.0;
    }
    s.fe = fe;
}

// Every algorithm steps in this one loop. llvmpipe counts loop iterations
// per SIMD vector across all loops, so lanes running different algorithms
// in loops of their own would add their lengths up; here they share
// iterations, and a vector costs as much as its longest line. An iteration
// plots one pixel and takes one major step; lavapipe's walk first moves the
// minor coordinate once up and once down as needed, and spends a pass of
// its own on any further move. A line costs at most its pixels plus its
// minor moves, which the host bounds (see line_iterations in compute.rs).
// Plots s.plots pixels from the state's current step; the first is
// plotted where the state stands (a walk state must be on its pixel).
// `algorithm` is s.algorithm; a caller that passes a constant gets a loop
// for that algorithm alone once inlined (llvmpipe runs both sides of every
// branch under a lane mask, but skips a loop no lane enters).
void line_steps_as(LineState s, uint algorithm) {
    bool walk = algorithm == ALGO_BRESENHAM;
    int phase = 2; // walk: 0 may move up, 1 only down, 2 plot now (first pixel)
    for (;;) {
        if (s.plots <= 0) {
            break;
        }
        if (walk && phase != 2) {
            // One move up and one down in this pass; a pass of its own for
            // each further move (a slope of at most 1 rarely needs one).
            if (phase == 0 && s.e0 <= 0l) {
                s.q += 1;
                s.e0 += s.dmin0;
                s.e2 += s.dmin2;
            }
            if (phase == 0 && s.e0 <= 0l) {
                continue;
            }
            phase = 1;
            if (s.e2 <= 0l) {
                s.q -= 1;
                s.e0 -= s.dmin0;
                s.e2 -= s.dmin2;
            }
            if (s.e2 <= 0l) {
                continue;
            }
        }
        int minor = s.q;
        if (algorithm == ALGO_DDA) {
            precise float fe = s.fe;
            precise float centre = fe + 0.5;
            minor = int(floor(centre));
        }
        line_plot(s.major, s.p, minor);
        s.plots -= 1;
        s.p += s.smaj;
        if (walk) {
            s.e0 += s.dmaj0;
            s.e2 += s.dmaj2;
            phase = 0;
        } else if (algorithm == ALGO_BRESENHAM_CLASSIC) {
            s.e0 += s.dmaj0;
            if (s.e0 >= 0l) {
                s.q += s.smin;
                s.e0 -= s.dmin0;
            }
        } else {
            line_step_f32(s);
        }
    }
}

void line_steps(LineState s) {
    line_steps_as(s, s.algorithm);
}

void draw_line(ivec2 from, ivec2 to, uint algorithm) {
    line_steps(line_start(from, to, algorithm));
}
