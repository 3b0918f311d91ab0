// Compute-path polygons: one invocation per (polygon, band of scanlines,
// chunk of columns). Each sets up the polygon's edges at the band's first scanline
// with exact int64 division, then steps them scanline to scanline with an
// integer quotient and remainder (edge coherence), as src/raster/cpu/
// polygon.rs does; since nothing is rounded, per-band set-up gives exactly
// the CPU's crossings while bands run in parallel. Overlaps resolve by
// atomicMax on 1-based scene-order ids (colours come from resolve.comp).
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

struct GpuPolygon {
    uint first_point;
    uint point_count;
    uint rule;
    uint id;
};

layout(std430, set = 0, binding = 0) readonly buffer Polygons {
    GpuPolygon polys[];
};
// Vertices in fixed point (1/FIXED_ONE pixel), y down.
layout(std430, set = 0, binding = 1) readonly buffer Points {
    ivec2 points[];
};
// x: polygon index; rows y..z (already clipped to the target); columns
// w..w + FILL_CHUNK. Items are sized on the host so that no invocation runs
// more loop iterations than lavapipe allows (see LOOP_BUDGET in
// src/constants.rs).
layout(std430, set = 0, binding = 2) readonly buffer Items {
    uvec4 items[];
};
layout(std430, set = 0, binding = 3) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"

const int64_t ONE = int64_t(FIXED_ONE);
const int64_t HALF = int64_t(FIXED_ONE / 2);

// The band's edges. Coordinates lie within COORD_MARGIN of the target, so
// an edge spans up to 2^15 pixels and den = FIXED_ONE * dy up to 2^31: the
// stepped remainder state is int64; rows and pixel columns fit in int.
int e_row[MAX_POLYGON_POINTS];     // first scanline the state is valid for
int e_end[MAX_POLYGON_POINTS];     // one past the last scanline
int e_x[MAX_POLYGON_POINTS];       // first pixel at/right of the crossing
int64_t e_num[MAX_POLYGON_POINTS]; // remainder, 0..den
int e_q[MAX_POLYGON_POINTS];       // per scanline: x += q, num += r
int64_t e_r[MAX_POLYGON_POINTS];
int64_t e_den[MAX_POLYGON_POINTS];
int e_w[MAX_POLYGON_POINTS];       // +1 down, -1 up

int c_x[MAX_POLYGON_POINTS];
int c_w[MAX_POLYGON_POINTS];

// floor(a / b) for b > 0, dividing non-negative numbers only.
int64_t floor_div64(int64_t a, int64_t b) {
    return a >= 0l ? a / b : -((-a + b - 1l) / b);
}

// The first scanline whose centre is at or below fixed-point y.
int64_t first_row(int64_t y) {
    return floor_div64(y - HALF + ONE - 1l, ONE);
}

int g_col0;

void fill(uint row, int x0, int x1, uint id) {
    int srow = int(row) - int(pc.slice_row0);
    if (srow < 0 || srow >= int(pc.slice_rows)) {
        return;
    }
    int a = max(x0, max(g_col0, 0));
    int b = min(x1, min(g_col0 + FILL_CHUNK, int(pc.width)));
    for (int x = a; x < b; x++) {
        atomicMax(ids[srow * int(pc.width) + x], id);
    }
}

void main() {
    uint item = gl_GlobalInvocationID.x;
    if (item >= pc.count) {
        return;
    }
    GpuPolygon poly = polys[items[item].x];
    int row0 = int(items[item].y);
    int row1 = min(int(items[item].z), int(pc.height));
    g_col0 = int(items[item].w);
    // bands outside this slice of the id buffer have nothing to do
    row0 = max(row0, int(pc.slice_row0));
    row1 = min(row1, int(pc.slice_row0 + pc.slice_rows));
    if (row0 >= row1) {
        return;
    }
    uint n = min(poly.point_count, uint(MAX_POLYGON_POINTS));
    if (n < 3u) {
        return;
    }

    // Set up every edge crossing a scanline of the band (see Edge::new).
    int edges = 0;
    for (uint i = 0u; i < n; i++) {
        ivec2 p0 = points[poly.first_point + i];
        ivec2 p1 = points[poly.first_point + (i + 1u) % n];
        if (p0.y == p1.y) {
            continue;
        }
        bool down = p0.y < p1.y;
        ivec2 top = down ? p0 : p1;
        ivec2 bottom = down ? p1 : p0;
        int64_t xt = int64_t(top.x);
        int64_t yt = int64_t(top.y);
        int64_t dx = int64_t(bottom.x) - xt;
        int64_t dy = int64_t(bottom.y) - yt;
        int64_t row = max(int64_t(row0), first_row(yt));
        int64_t end = first_row(int64_t(bottom.y));
        if (row >= end || row >= int64_t(row1)) {
            continue;
        }
        int64_t den = ONE * dy;
        int64_t yc = ONE * row + HALF;
        int64_t num = (xt - HALF) * dy + (yc - yt) * dx + den - 1l;
        int64_t x = floor_div64(num, den);
        int64_t step = ONE * dx;
        int64_t q = floor_div64(step, den);
        e_row[edges] = int(row);
        e_end[edges] = int(min(end, int64_t(row1)));
        e_x[edges] = int(x);
        e_num[edges] = num - x * den;
        e_q[edges] = int(q);
        e_r[edges] = step - q * den;
        e_den[edges] = den;
        e_w[edges] = down ? 1 : -1;
        edges++;
    }

    for (int row = row0; row < row1; row++) {
        // Crossings of the active edges, insertion-sorted by x.
        int count = 0;
        for (int e = 0; e < edges; e++) {
            if (row < e_row[e] || row >= e_end[e]) {
                continue;
            }
            int x = e_x[e];
            int w = e_w[e];
            int k = count++;
            while (k > 0 && c_x[k - 1] > x) {
                c_x[k] = c_x[k - 1];
                c_w[k] = c_w[k - 1];
                k--;
            }
            c_x[k] = x;
            c_w[k] = w;
            // Step to the next scanline.
            e_row[e] = row + 1;
            e_x[e] += e_q[e];
            e_num[e] += e_r[e];
            if (e_num[e] >= e_den[e]) {
                e_x[e] += 1;
                e_num[e] -= e_den[e];
            }
        }
        // Spans where the winding sum is inside by the polygon's rule.
        int sum = 0;
        int start = 0;
        for (int k = 0; k < count; k++) {
            bool was = poly.rule == RULE_EVEN_ODD ? (sum & 1) != 0 : sum != 0;
            sum += c_w[k];
            bool now = poly.rule == RULE_EVEN_ODD ? (sum & 1) != 0 : sum != 0;
            if (!was && now) {
                start = c_x[k];
            } else if (was && !now) {
                fill(uint(row), start, c_x[k], poly.id);
            }
        }
    }
}
