// A 2D polygon as the compute strategies store it (the Rust twin is
// GpuPolygon in src/raster/compute.rs), and the fill rule at one pixel
// centre. The per-pixel test is the brute-force form of the scanline fill
// (scanline.glsl, src/raster/cpu/polygon.rs): an edge counts at a centre
// whose y lies in its half-open [top, bottom) and that lies at or right of
// its crossing, which is the top-left rule; so the binned strategy's fine
// pass and the scanline fill cover exactly the same pixels.
#ifndef POLYGON_GLSL
#define POLYGON_GLSL
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

struct GpuPolygon {
    uint first_point;
    uint point_count;
    uint rule;
    uint id;
};

// Winding of edge a -> b (fixed point) at the fixed-point centre c: +1 for
// an edge going down, -1 going up, 0 where it does not count. Coordinates
// lie within COORD_MARGIN of the target, so differences fit in int and
// their products in int64.
int edge_winding(ivec2 a, ivec2 b, ivec2 c) {
    bool down = a.y < b.y;
    ivec2 t = down ? a : b;
    ivec2 u = down ? b : a;
    if (a.y == b.y || c.y < t.y || c.y >= u.y) {
        return 0;
    }
    int64_t f = int64_t(c.x - t.x) * int64_t(u.y - t.y) - int64_t(c.y - t.y) * int64_t(u.x - t.x);
    return f >= 0l ? (down ? 1 : -1) : 0;
}

bool inside_by_rule(int winding, uint rule) {
    return rule == RULE_EVEN_ODD ? (winding & 1) != 0 : winding != 0;
}
#endif
