// Circles three ways, repeating src/raster/cpu/circle.rs operation for
// operation; the host did every floating-point step (cpu::circle::setup),
// so only integer arithmetic runs here. The includer defines
// `void circle_pixel(int x, int y)`, called with target pixels, unclipped.
//
// Needs GL_EXT_shader_explicit_arithmetic_types_int64 and trazo_constants.glsl.

struct GpuCircle {
    int64_t dda_x;   // DDA start, CIRCLE_DDA_BITS fractional bits, offset
    int64_t dda_y;   //   from the centre
    ivec2 center;
    int radius;
    uint algorithm;  // CIRCLE_*
    uint id;
    uint arcs;       // pieces of the arc, <= 4; 0: the whole circle
    uint dda_shift;  // step 2^-dda_shift
    uint dda_steps;
    ivec2 dirs[5];   // arc piece boundaries, 2^14 times unit vectors
};

void circle_pixel(int x, int y);

GpuCircle g_circle;

int cross2(ivec2 a, ivec2 b) {
    return a.x * b.y - a.y * b.x;
}

bool in_piece(uint i, ivec2 p) {
    ivec2 d0 = g_circle.dirs[i];
    ivec2 d1 = g_circle.dirs[i + 1u];
    return cross2(d0, p) >= 0 && cross2(p, d1) >= 0 && d0.x * p.x + d0.y * p.y >= 0;
}

// Written out rather than looped: every loop pass counts against lavapipe's
// per-invocation limit, and this runs once per plotted pixel.
bool in_arc(ivec2 p) {
    uint n = g_circle.arcs;
    if (n == 0u) {
        return true;
    }
    bool inside = in_piece(0u, p);
    if (n > 1u) {
        inside = inside || in_piece(1u, p);
    }
    if (n > 2u) {
        inside = inside || in_piece(2u, p);
    }
    if (n > 3u) {
        inside = inside || in_piece(3u, p);
    }
    return inside;
}

void circle_plot(int dx, int dy) {
    if (in_arc(ivec2(dx, dy))) {
        circle_pixel(g_circle.center.x + dx, g_circle.center.y + dy);
    }
}

// round(sqrt(n)) half up, exactly: a float estimate corrected in integers
// (n < 2^24 here, so the estimate is off by at most one).
int round_sqrt(int n) {
    int k = int(sqrt(float(n)));
    if (k * k > n) {
        k -= 1;
    }
    if (k * k > n) {
        k -= 1;
    }
    if ((k + 1) * (k + 1) <= n) {
        k += 1;
    }
    if ((k + 1) * (k + 1) <= n) {
        k += 1;
    }
    return n > k * k + k ? k + 1 : k;
}

void draw_circle() {
    int r = g_circle.radius;
    uint algorithm = g_circle.algorithm;
    if (algorithm == CIRCLE_EXPLICIT) {
        for (int x = -r; x <= r; x++) {
            int y = round_sqrt(r * r - x * x);
            circle_plot(x, y);
            if (y != 0) {
                circle_plot(x, -y);
            }
        }
    } else if (algorithm == CIRCLE_MIDPOINT) {
        int x = 0;
        int y = r;
        int d = 1 - r;
        while (x <= y) {
            circle_plot(x, y);
            circle_plot(y, x);
            circle_plot(-x, y);
            circle_plot(-y, x);
            circle_plot(x, -y);
            circle_plot(y, -x);
            circle_plot(-x, -y);
            circle_plot(-y, -x);
            if (d < 0) {
                d += 2 * x + 3;
            } else {
                d += 2 * (x - y) + 5;
                y -= 1;
            }
            x += 1;
        }
    } else {
        int64_t round_half = 1l << (CIRCLE_DDA_BITS - 1);
        int64_t x = g_circle.dda_x;
        int64_t y = g_circle.dda_y;
        int64_t n = int64_t(g_circle.dda_shift);
        for (uint k = 0u; k <= g_circle.dda_steps; k++) {
            circle_pixel(g_circle.center.x + int((x + round_half) >> CIRCLE_DDA_BITS),
                         g_circle.center.y + int((y + round_half) >> CIRCLE_DDA_BITS));
            int64_t nx = x - (y >> n);
            y = y + (x >> n);
            x = nx;
        }
    }
}
