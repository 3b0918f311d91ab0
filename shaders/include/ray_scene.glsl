// The ray caster's scene buffers (Rust twins in src/raster/rays.rs) and the
// primary ray of a pixel, shared by ray_cast.comp and ray_shade.comp (the
// watertight triangle test is in ray_triangle.glsl). RAY_BINDING is the
// first binding.

struct RayTriangle {
    dvec4 v0;
    dvec4 v1;
    dvec4 v2;
    // Unit vertex normals and the unit face normal, in f64 as the host's
    // (ray::world::Placed), so secondary rays leave in the host's
    // directions bit for bit.
    dvec4 n0;
    dvec4 n1;
    dvec4 n2;
    dvec4 face;
};

// A primitive leaf: canonical space from camera-relative space (the
// columns of the inverse of its placement), its parameters (torus: major,
// minor) and the normal matrix back (columns).
struct RayLeaf {
    dvec4 inv0;
    dvec4 inv1;
    dvec4 inv2;
    dvec4 inv3;
    dvec4 params;
    dvec4 normal0;
    dvec4 normal1;
    dvec4 normal2;
};

// Pixel state between passes: the nearest hit's t and item, and its unit
// geometric normal in f64 (what shadow rays leave the surface along).
struct RayState {
    double t;
    uint item;
    uint pad;
    double face[3];
};

layout(std430, set = 0, binding = RAY_BINDING) readonly buffer RayParams {
    dmat4 clip_to_relative; // inverse of clip_from_relative
    dvec4 viewport;         // x, y, width, height
};
// x: RAY_ITEM_*, y: index in triangles, solids or boxes, z: object, w:
// material (a box: how many items after it it bounds).
layout(std430, set = 0, binding = RAY_BINDING + 1) readonly buffer RayItems {
    uvec4 items[];
};
layout(std430, set = 0, binding = RAY_BINDING + 2) readonly buffer RayTriangles {
    RayTriangle triangles[];
};
// x: first program node, y: node count.
layout(std430, set = 0, binding = RAY_BINDING + 3) readonly buffer RaySolids {
    uvec4 solids[];
};
// Post-order: x: RAY_LEAF_* (y: leaf index) or RAY_OP_*.
layout(std430, set = 0, binding = RAY_BINDING + 4) readonly buffer RayProgram {
    uvec4 program[];
};
layout(std430, set = 0, binding = RAY_BINDING + 5) readonly buffer RayLeaves {
    RayLeaf leaves[];
};
// Boxes: lo, hi (already padded on the host).
layout(std430, set = 0, binding = RAY_BINDING + 6) readonly buffer RayBoxes {
    dvec4 boxes[];
};

layout(push_constant) uniform RayPush {
    uint width;
    uint height;
    uint slice_row0;
    uint slice_rows;
    uint item_first;
    uint item_count;
    uint background; // RGBA8
    uint first;      // 1 on the first cast dispatch of a slice
#ifdef RAY_TRACE
    uint wave;       // secondary rays: the wave (0: the primary rays)
    uint legs;       // pending legs a pixel may hold
    uint depth;      // the scene's bounces
    uint pad_trace;
#endif
} pc;

#include "ray_triangle.glsl"
#include "ray_solids.glsl"

// The ray through framebuffer point (x, y): the inverse of the
// rasterizers' mapping, t in [0, 1] spanning the view volume (ray::cast).
DRay primary_ray(double x, double y) {
    // The host's operations in the host's order (glam's column sums), all
    // `precise`, so every ray equals `ray::cast::primary` bit for bit.
    precise double ndc_x = (x - viewport.x) / viewport.z * 2.0LF - 1.0LF;
    precise double ndc_y = 1.0LF - (y - viewport.y) / viewport.w * 2.0LF;
    precise dvec4 near = clip_to_relative[0] * ndc_x;
    near = clip_to_relative[1] * ndc_y + near;
    near = clip_to_relative[2] * 1.0LF + near;
    near = clip_to_relative[3] * 1.0LF + near;
    precise dvec4 far = clip_to_relative[0] * ndc_x;
    far = clip_to_relative[1] * ndc_y + far;
    far = clip_to_relative[2] * 0.0LF + far;
    far = clip_to_relative[3] * 1.0LF + far;
    precise dvec3 o = near.xyz / near.w;
    precise dvec3 f = far.xyz / far.w;
    return DRay(o, f - o);
}

dvec3[3] triangle_vertices(RayTriangle tri) {
    return dvec3[3](tri.v0.xyz, tri.v1.xyz, tri.v2.xyz);
}

// A triangle hit's unit shading normal and unit face normal, as
// ray::world's Hit: the vertex normals blended by the weights (glam's
// order, unfused), made unit, or the face normal where that fails.
void triangle_normals(RayTriangle tri, dvec3 w, out dvec3 normal, out dvec3 face) {
    precise dvec3 n = tri.n0.xyz * w.x + tri.n1.xyz * w.y + tri.n2.xyz * w.z;
    face = tri.face.xyz;
    normal = glam_normalizable(n) ? glam_normalize(n) : face;
}

// The unit shading and face normals of the hit in state `s` (item `it`) of
// ray `r` cast from t_min, found again from its item alone by the cast's
// own test, in f64 as the host's Hit.
void hit_normals(DRay r, RayState s, uvec4 it, double t_min, out dvec3 normal, out dvec3 face) {
    double t;
    if (it.x == RAY_ITEM_TRIANGLE) {
        RayTriangle tri = triangles[it.y];
        dvec3 w;
        // The same test, so the same t and weights (no upper limit).
        triangle_hit(r, triangle_vertices(tri), t_min, RAY_INF, t, w);
        triangle_normals(tri, w, normal, face);
    } else {
        solid_first_hit(solids[it.y], r, t_min, t, normal);
        face = normal;
    }
}

// Whether the ray meets box `b` at some t in [0, limit] (slabs; a ray
// parallel to a slab meets it only from inside).
bool box_hit(DRay r, uint b, double limit) {
    dvec3 lo = boxes[2u * b].xyz;
    dvec3 hi = boxes[2u * b + 1u].xyz;
    double t0 = 0.0LF;
    double t1 = limit;
    for (int a = 0; a < 3; ++a) {
        double o = r.origin[a];
        double d = r.dir[a];
        if (d == 0.0LF) {
            if (o < lo[a] || o > hi[a]) {
                return false;
            }
            continue;
        }
        double ta = (lo[a] - o) / d;
        double tb = (hi[a] - o) / d;
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return t0 <= t1;
}

// A secondary ray's origin off surface point p (ray::optics::offset_origin):
// moved along the normal n by a scale-relative epsilon onto dir's side.
dvec3 offset_origin(dvec3 p, dvec3 n, dvec3 dir) {
    dvec3 a = abs(p);
    double scale = max(max(max(a.x, a.y), a.z), 1.0LF);
    precise double eps = 1e-9LF * scale;
    precise dvec3 up = p + n * eps;
    precise dvec3 down = p - n * eps;
    return dot3(dir, n) >= 0.0LF ? up : down;
}

// The first hit's bound: just past the back plane (t = 1) before any hit,
// then up to and including the best t, so ray_beats settles a tie.
double ray_limit(RayState s) {
    return s.item == 0xffffffffu ? 1.0000000000000002LF : next_up(s.t);
}

// Whether `item`, hit at t within ray_limit(s), beats the state's hit:
// nearer, or as near and earlier in scene order (object, then triangle in
// mesh order), the host's rule whatever order the hierarchy walks in.
bool ray_beats(double t, uint item, RayState s) {
    if (s.item == 0xffffffffu || t < s.t) {
        return true;
    }
    if (t > s.t) {
        return false;
    }
    uvec4 a = items[item];
    uvec4 b = items[s.item];
    return a.z != b.z ? a.z < b.z : a.y < b.y;
}
