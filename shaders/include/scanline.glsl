// Scanline polygon fill with edge coherence, shared by the 2D polygon pass
// (raster_polygons.comp) and the 3D triangle pass (raster_mesh.comp). The
// including shader declares the push constants before this include and
// defines, after it,
//     void fill(uint row, int x0, int x1, uint id);
// which receives every span [x0, x1) of target row `row`, unclipped; it
// must cut the span to the item's columns g_col0 .. g_col0 + FILL_CHUNK and
// to the target. An includer that defines SCAN_ROW_END also defines
//     void row_end(uint row, uint id);
// called once per row after its spans. One invocation runs one work item: a band of rows and a
// column chunk of one polygon. Edges are set up at the band's first scanline with
// exact int64 division, then stepped scanline to scanline with an integer
// quotient and remainder, as src/raster/cpu/polygon.rs does; nothing is
// rounded, so per-band set-up gives exactly the CPU's crossings.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

// Most points a polygon may have here; the 3D pass needs only 3.
#ifndef SCAN_MAX_POINTS
#define SCAN_MAX_POINTS MAX_POLYGON_POINTS
#endif

// x: polygon index; rows y..z (already clipped to the target); columns
// w..w + FILL_CHUNK. Items are sized on the host so that no invocation runs
// more loop iterations than lavapipe allows (see LOOP_BUDGET in
// src/constants.rs).
#include "polygon_inputs.glsl"

// Defined by the including shader.
void fill(uint row, int x0, int x1, uint id);
#ifdef SCAN_ROW_END
void row_end(uint row, uint id);
#endif

// First column of the current item's chunk.
int g_col0;

const int64_t ONE = int64_t(FIXED_ONE);
const int64_t HALF = int64_t(FIXED_ONE / 2);

// The band's edges. Coordinates lie within COORD_MARGIN of the target, so
// an edge spans up to 2^15 pixels and den = FIXED_ONE * dy up to 2^31: the
// stepped remainder state is int64; rows and pixel columns fit in int.
int e_row[SCAN_MAX_POINTS];     // first scanline the state is valid for
int e_end[SCAN_MAX_POINTS];     // one past the last scanline
int e_x[SCAN_MAX_POINTS];       // first pixel at/right of the crossing
int64_t e_num[SCAN_MAX_POINTS]; // remainder, 0..den
int e_q[SCAN_MAX_POINTS];       // per scanline: x += q, num += r
int64_t e_r[SCAN_MAX_POINTS];
int64_t e_den[SCAN_MAX_POINTS];
int e_w[SCAN_MAX_POINTS];       // +1 down, -1 up

int c_x[SCAN_MAX_POINTS];
int c_w[SCAN_MAX_POINTS];

// floor(a / b) for b > 0, dividing non-negative numbers only.
int64_t floor_div64(int64_t a, int64_t b) {
    return a >= 0l ? a / b : -((-a + b - 1l) / b);
}

// The first scanline whose centre is at or below fixed-point y.
int64_t first_row(int64_t y) {
    return floor_div64(y - HALF + ONE - 1l, ONE);
}

void scan_item(uint item) {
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
    uint n = min(poly.point_count, uint(SCAN_MAX_POINTS));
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
#ifdef SCAN_ROW_END
        row_end(uint(row), poly.id);
#endif
    }
}
