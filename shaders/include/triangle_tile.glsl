// Per-triangle rasterization: one invocation tests every pixel centre of
// one tile of a triangle's bounding box against the triangle's three edge
// functions, in exact int64 arithmetic on the snapped vertices, and hands
// each covered pixel to the includer's
//     void plot(int x, int y, int index, uint id);
// (index: the pixel's place in the id/visibility buffer slice). Coverage is
// the top-left rule at pixel centres, exactly the scanline fill's
// (scanline.glsl): a centre on a left or top edge is inside, on a right or
// bottom edge outside, and a zero-area triangle covers nothing.
//
// Work item: x = polygon index, y = x0 | x1 << 16, z = y0 | y1 << 16: the
// tile's pixel columns [x0, x1) and rows [y0, y1), already cut to the
// target and the clip rectangle on the host, which sizes tiles so that the
// two loops stay within lavapipe's loop limit (see
// src/raster/per_triangle.rs, `tile_iterations`).
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "polygon_inputs.glsl"

void plot(int x, int y, int index, uint id);

// Edge a -> b of a triangle oriented so that its inside is where every
// edge function is positive: e(p) = (b - a) x (p - a). A centre exactly on
// the edge is inside for left edges (going up, y down) and top edges
// (horizontal, going right): bias 0; otherwise bias 1 (e >= bias).
int64_t edge_at(ivec2 a, ivec2 b, int64_t px, int64_t py) {
    return int64_t(b.x - a.x) * (py - int64_t(a.y)) - int64_t(b.y - a.y) * (px - int64_t(a.x));
}

int64_t edge_bias(ivec2 a, ivec2 b) {
    int dy = b.y - a.y;
    return (dy < 0 || (dy == 0 && b.x > a.x)) ? 0l : 1l;
}

void tile_item(uint item) {
    if (item >= pc.count) {
        return;
    }
    uvec4 it = items[item];
    GpuPolygon poly = polys[it.x];
    int x0 = int(it.y & 0xffffu);
    int x1 = int(it.y >> 16);
    int y0 = max(int(it.z & 0xffffu), int(pc.slice_row0));
    int y1 = min(int(it.z >> 16), int(pc.slice_row0 + pc.slice_rows));
    if (y0 >= y1 || x0 >= x1) {
        return;
    }
    ivec2 a = points[poly.first_point];
    ivec2 b = points[poly.first_point + 1u];
    ivec2 c = points[poly.first_point + 2u];
    int64_t area = edge_at(a, b, int64_t(c.x), int64_t(c.y));
    if (area == 0l) {
        return;
    }
    if (area < 0l) {
        ivec2 t = b;
        b = c;
        c = t;
    }
    // The edge functions at the centre of pixel (x0, y0), and their steps
    // one pixel right and one pixel down.
    int64_t px = int64_t(x0) * int64_t(FIXED_ONE) + int64_t(FIXED_ONE / 2);
    int64_t py = int64_t(y0) * int64_t(FIXED_ONE) + int64_t(FIXED_ONE / 2);
    int64_t r0 = edge_at(a, b, px, py) - edge_bias(a, b);
    int64_t r1 = edge_at(b, c, px, py) - edge_bias(b, c);
    int64_t r2 = edge_at(c, a, px, py) - edge_bias(c, a);
    int64_t dx0 = -int64_t(b.y - a.y) * int64_t(FIXED_ONE);
    int64_t dx1 = -int64_t(c.y - b.y) * int64_t(FIXED_ONE);
    int64_t dx2 = -int64_t(a.y - c.y) * int64_t(FIXED_ONE);
    int64_t dy0 = int64_t(b.x - a.x) * int64_t(FIXED_ONE);
    int64_t dy1 = int64_t(c.x - b.x) * int64_t(FIXED_ONE);
    int64_t dy2 = int64_t(a.x - c.x) * int64_t(FIXED_ONE);
    int base = (y0 - int(pc.slice_row0)) * int(pc.width);
    for (int y = y0; y < y1; y++) {
        int64_t e0 = r0;
        int64_t e1 = r1;
        int64_t e2 = r2;
        for (int x = x0; x < x1; x++) {
            if (e0 >= 0l && e1 >= 0l && e2 >= 0l) {
                plot(x, y, base + x, poly.id);
            }
            e0 += dx0;
            e1 += dx1;
            e2 += dx2;
        }
        r0 += dy0;
        r1 += dy1;
        r2 += dy2;
        base += int(pc.width);
    }
}
