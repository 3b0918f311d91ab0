// Line set-up, repeating src/raster/cpu/line.rs operation for operation:
// the major/minor axes, the exact f32 quotient, and lavapipe's Bresenham
// parallelogram and where its walk starts. Shared by the one-invocation
// line pass (line.glsl) and the span passes (line_spans*.comp).
//
// Every f32 operation is a single `precise` IEEE operation in the CPU's
// order, so no fusing or reassociation can move a tie. Vulkan does not
// require `/` to be correctly rounded, so each quotient (always of two
// integers) comes from div_rn's integer algorithm instead.
//
// Needs GL_EXT_shader_explicit_arithmetic_types_int64 and trazo_constants.glsl.

// The line in major/minor terms (major 0: x-major, ties go to x).
struct LineAxes {
    int major;
    int dmaj;
    int dmin;
    int smaj;
    int smin;
};

LineAxes line_axes(ivec2 from, ivec2 to) {
    ivec2 d = to - from;
    LineAxes a;
    a.major = abs(d.x) < abs(d.y) ? 1 : 0;
    int dmaj = d[a.major];
    int dmin = d[1 - a.major];
    a.dmaj = abs(dmaj);
    a.dmin = abs(dmin);
    a.smaj = dmaj < 0 ? -1 : 1;
    a.smin = dmin < 0 ? -1 : 1;
    return a;
}

// n / d rounded to nearest-even f32, with integers only (d != 0,
// |n|, |d| < 2^24): the IEEE quotient, whatever the device's `/` does.
float div_rn(int n, int d) {
    bool negative = (n < 0) != (d < 0);
    if (n == 0) {
        return negative ? uintBitsToFloat(0x80000000u) : 0.0;
    }
    int64_t a = int64_t(abs(n));
    int64_t b = int64_t(abs(d));
    // Scale a by 2^k (0 <= k <= 47) so the quotient has exactly 24 bits.
    int k = 23 + findMSB(abs(d)) - findMSB(abs(n));
    if ((a << k) < (b << 23)) {
        k += 1;
    }
    int64_t q = (a << k) / b;
    int64_t r = (a << k) - q * b;
    if (2l * r > b || (2l * r == b && (q & 1l) == 1l)) {
        q += 1l;
    }
    // q <= 2^24 and 2^-k are exact, and so is their product.
    precise float v = float(q) * uintBitsToFloat(uint(127 - k) << 23);
    return negative ? -v : v;
}

// lavapipe's parallelogram: a pixel (px, py) is inside when, for each i,
// c[i] - dcdx[i] * 256 px + dcdy[i] * 256 py > 0.
struct LinePlanes {
    bool x_major;
    int64_t c[4];
    int64_t dcdx[4];
    int64_t dcdy[4];
};

// util_iround(FIXED_ONE * a) as Mesa builds it on x86-64: ties away from
// zero after an f32 add (not roundEven), then truncation.
int subpixel_snap(float a) {
    precise float s = float(FIXED_ONE) * a;
    precise float r = s >= 0.0 ? s + 0.5 : s - 0.5;
    return int(r);
}

float fracf(float f) {
    precise float r = f - floor(f);
    return r;
}

bool sign_ge0(float v) {
    return v >= 0.0;
}

// Repeats lavapipe's (Mesa 22.3.6) try_setup_line for a 1-pixel Bresenham
// line, pixel_offset 0.5, bottom_edge_rule 0, on pixel-centre end points;
// see lavapipe_line_planes in line.rs. False for a zero-length line.
bool lavapipe_line_planes(ivec2 from, ivec2 to, out LinePlanes lp) {
    const float pixel_offset = 0.5;
    const int half_width = FIXED_ONE / 2;
    precise vec2 v1 = vec2(from) + 0.5;
    precise vec2 v2 = vec2(to) + 0.5;
    ivec2 idelta = from - to; // v1 - v2, exactly

    precise float dx = v1.x - v2.x;
    precise float dy = v1.y - v2.y;
    precise float dx2 = dx * dx;
    precise float dy2 = dy * dy;
    precise float area = dx2 + dy2;
    if (area == 0.0) {
        return false;
    }

    precise float x1diff = (v1.x - floor(v1.x)) - 0.5;
    precise float y1diff = (v1.y - floor(v1.y)) - 0.5;
    precise float x2diff = (v2.x - floor(v2.x)) - 0.5;
    precise float y2diff = (v2.y - floor(v2.y)) - 0.5;
    precise float x_offset = 0.0;
    precise float y_offset = 0.0;
    precise float x_offset_end = 0.0;
    precise float y_offset_end = 0.0;
    precise vec2 a = v1;
    precise vec2 b = v2;
    int x[4];
    int y[4];

    lp.x_major = abs(dx) >= abs(dy);
    if (lp.x_major) {
        precise float dydx = div_rn(idelta.y, idelta.x);
        if (y2diff == -0.5 && dy < 0.0) {
            y2diff = 0.5;
        }
        bool draw_start;
        precise float sum1 = abs(x1diff) + abs(y1diff);
        if (sum1 < 0.5) {
            draw_start = true;
        } else if (sign_ge0(x1diff) == sign_ge0(-dx)) {
            draw_start = false;
        } else if (sign_ge0(-y1diff) != sign_ge0(dy)) {
            draw_start = true;
        } else {
            precise float t = x1diff * dydx;
            precise float yi = fracf(v1.y) + t;
            draw_start = yi < 1.0 && yi > 0.0;
        }
        bool draw_end;
        precise float sum2 = abs(x2diff) + abs(y2diff);
        if (sum2 < 0.5) {
            draw_end = false;
        } else if (sign_ge0(x2diff) != sign_ge0(-dx)) {
            draw_end = false;
        } else if (sign_ge0(-y2diff) == sign_ge0(dy)) {
            draw_end = true;
        } else {
            precise float t = x2diff * dydx;
            precise float yi = fracf(v2.y) + t;
            draw_end = yi < 1.0 && yi > 0.0;
        }
        bool will_draw_start = sign_ge0(-x1diff) != sign_ge0(dx);
        bool will_draw_end = sign_ge0(x2diff) == sign_ge0(-dx) || x2diff == 0.0;
        if (dx < 0.0) {
            a = v2;
            b = v1;
            if (will_draw_start != draw_start) {
                x_offset_end = -x1diff - 0.5;
                y_offset_end = x_offset_end * dydx;
            }
            if (will_draw_end != draw_end) {
                x_offset = -x2diff - 0.5;
                y_offset = x_offset * dydx;
            }
        } else {
            if (will_draw_start != draw_start) {
                x_offset = -x1diff + 0.5;
                y_offset = x_offset * dydx;
            }
            if (will_draw_end != draw_end) {
                x_offset_end = -x2diff + 0.5;
                y_offset_end = x_offset_end * dydx;
            }
        }
    } else {
        precise float dxdy = div_rn(idelta.x, idelta.y);
        if (x2diff == -0.5 && dx < 0.0) {
            x2diff = 0.5;
        }
        bool draw_start;
        precise float sum1 = abs(x1diff) + abs(y1diff);
        if (sum1 < 0.5) {
            draw_start = true;
        } else if (sign_ge0(-y1diff) == sign_ge0(dy)) {
            draw_start = false;
        } else if (sign_ge0(x1diff) != sign_ge0(-dx)) {
            draw_start = true;
        } else {
            precise float t = y1diff * dxdy;
            precise float xi = fracf(v1.x) + t;
            draw_start = xi < 1.0 && xi > 0.0;
        }
        bool draw_end;
        precise float sum2 = abs(x2diff) + abs(y2diff);
        if (sum2 < 0.5) {
            draw_end = false;
        } else if (sign_ge0(-y2diff) != sign_ge0(dy)) {
            draw_end = false;
        } else if (sign_ge0(x2diff) == sign_ge0(-dx)) {
            draw_end = true;
        } else {
            precise float t = y2diff * dxdy;
            precise float xi = fracf(v2.x) + t;
            draw_end = xi < 1.0 && xi >= 0.0;
        }
        bool will_draw_start = sign_ge0(y1diff) == sign_ge0(dy);
        bool will_draw_end = sign_ge0(-y2diff) == sign_ge0(dy) || y2diff == 0.0;
        if (dy > 0.0) {
            a = v2;
            b = v1;
            if (will_draw_start != draw_start) {
                y_offset_end = -y1diff + 0.5;
                x_offset_end = y_offset_end * dxdy;
            }
            if (will_draw_end != draw_end) {
                y_offset = -y2diff + 0.5;
                x_offset = y_offset * dxdy;
            }
        } else {
            if (will_draw_start != draw_start) {
                y_offset = -y1diff - 0.5;
                x_offset = y_offset * dxdy;
            }
            if (will_draw_end != draw_end) {
                y_offset_end = -y2diff - 0.5;
                x_offset_end = y_offset_end * dxdy;
            }
        }
    }

    // The shifted end points in fixed point; the band is one pixel thick
    // along the minor axis.
    precise float sxa = (a.x + x_offset) - pixel_offset;
    precise float sxb = (b.x + x_offset_end) - pixel_offset;
    precise float sya = (a.y + y_offset) - pixel_offset;
    precise float syb = (b.y + y_offset_end) - pixel_offset;
    int xa = subpixel_snap(sxa);
    int xb = subpixel_snap(sxb);
    int ya = subpixel_snap(sya);
    int yb = subpixel_snap(syb);
    if (lp.x_major) {
        x = int[4](xa, xb, xb, xa);
        y = int[4](ya - half_width, yb - half_width, yb + half_width, ya + half_width);
    } else {
        x = int[4](xa - half_width, xb - half_width, xb + half_width, xa + half_width);
        y = int[4](ya, yb, yb, ya);
    }

    for (int i = 0; i < 4; i++) {
        int j = (i + 1) & 3;
        int64_t dcdx = int64_t(y[i]) - int64_t(y[j]);
        int64_t dcdy = int64_t(x[i]) - int64_t(x[j]);
        int64_t c = dcdx * int64_t(x[i]) - dcdy * int64_t(y[i]);
        // Top-left rule: left edges and flat top edges are inclusive.
        if (dcdx < 0l || (dcdx == 0l && dcdy > 0l)) {
            c += 1l;
        }
        lp.c[i] = c;
        lp.dcdx[i] = dcdx;
        lp.dcdy[i] = dcdy;
    }
    return true;
}

// floor(a / b) for b > 0, dividing non-negative numbers only.
int64_t floor_div64(int64_t a, int64_t b) {
    return a >= 0l ? a / b : -((-a + b - 1l) / b);
}

// Smallest t with c + 256 k t > 0 (k > 0); largest such t (k < 0).
int64_t first_above(int64_t c, int64_t k) {
    return floor_div64(-c, k * int64_t(FIXED_ONE)) + 1l;
}
int64_t last_above(int64_t c, int64_t k) {
    return floor_div64(c - 1l, -k * int64_t(FIXED_ONE));
}

// Where lavapipe's Bresenham walk starts: the pixels inside its
// parallelogram, one major-axis step at a time from `from`, the side planes
// 0 and 2 (parallel, one pixel apart) as the decision variables; see
// walk_planes in line.rs. False when it draws nothing.
bool lavapipe_walk(ivec2 from, ivec2 to, out int major, out int t, out int u, out int step,
                   out int plots, out int64_t e0, out int64_t e2, out int64_t dmaj0,
                   out int64_t dmaj2, out int64_t dmin0, out int64_t dmin2) {
    LinePlanes lp;
    if (!lavapipe_line_planes(from, to, lp)) {
        return false;
    }
    // Edge function of plane i at (major t, minor u):
    // c[i] + kmaj[i] * 256 t + kmin[i] * 256 u.
    int64_t kmaj[4];
    int64_t kmin[4];
    for (int i = 0; i < 4; i++) {
        int64_t kx = -lp.dcdx[i];
        int64_t ky = lp.dcdy[i];
        kmaj[i] = lp.x_major ? kx : ky;
        kmin[i] = lp.x_major ? ky : kx;
    }
    // Major range from the end planes 1 and 3.
    int64_t lo = -0x7fffffffffffffffl;
    int64_t hi = 0x7fffffffffffffffl;
    for (int i = 1; i < 4; i += 2) {
        if (kmaj[i] > 0l) {
            lo = max(lo, first_above(lp.c[i], kmaj[i]));
        } else if (kmaj[i] < 0l) {
            hi = min(hi, last_above(lp.c[i], kmaj[i]));
        } else if (lp.c[i] <= 0l) {
            return false;
        }
    }
    if (lo > hi) {
        return false;
    }
    const int64_t f = int64_t(FIXED_ONE);
    int64_t start = int64_t(lp.x_major ? from.x : from.y);
    bool up = abs(start - lo) <= abs(start - hi);
    int64_t t0 = up ? lo : hi;
    e0 = lp.c[0] + kmaj[0] * f * t0;
    e2 = lp.c[2] + kmaj[2] * f * t0;
    // Exact division once, at the first step.
    int64_t u0 = first_above(e0, kmin[0]);
    e0 += kmin[0] * f * u0;
    e2 += kmin[2] * f * u0;
    step = up ? 1 : -1;
    dmaj0 = kmaj[0] * f * int64_t(step);
    dmaj2 = kmaj[2] * f * int64_t(step);
    dmin0 = kmin[0] * f;
    dmin2 = kmin[2] * f;
    major = lp.x_major ? 0 : 1;
    t = int(t0);
    u = int(u0);
    plots = int(hi - lo) + 1;
    return true;
}
