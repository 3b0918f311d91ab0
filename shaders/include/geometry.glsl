// The GPU geometry stage: `geom::stage::run` (src/geom/stage.rs) for one
// input mesh triangle per invocation, operation for operation, so that in
// f64 every output bit equals the CPU stage's. Every arithmetic result is
// `precise` (no contraction into fused multiply-adds, no reassociation),
// and each expression keeps the operand order glam and Rust use:
//   DMat4 * DVec4 / DMat3 * DVec3: ((c0 * x + c1 * y) + c2 * z) + c3 * w,
//   transform_point3:              ((c0 * x + c1 * y) + c2 * z) + c3,
//   dot: (x * x' + y * y') + z * z';  length: sqrt(dot);  v / s per lane,
//   cross: (y z' - y' z, z x' - z' x, x y' - x' y).
// The including shader defines GEOMETRY_EMIT (0: count and classify, 1:
// write the triangles), GEOMETRY_CLIPPER (0: a triangle that crosses a
// clip plane returns NEEDS_CLIPPER, to be counted by the clip pass; 1:
// it is clipped) and, for the accuracy knob, GEOMETRY_F32 (every real in
// f32 instead of f64; its results differ from the CPU stage).
#include "geometry_io.glsl"


// An object's matrix (columns) and normal matrix, loaded once.
struct ObjectMatrices {
    real4 m[4];
    real3 n[3];
};

ObjectMatrices object_matrices(uint object) {
    uint base = object * uint(GEOMETRY_OBJECT_VEC4S);
    ObjectMatrices o;
    o.m[0] = object_reals[base];
    o.m[1] = object_reals[base + 1u];
    o.m[2] = object_reals[base + 2u];
    o.m[3] = object_reals[base + 3u];
    o.n[0] = object_reals[base + 4u].xyz;
    o.n[1] = object_reals[base + 5u].xyz;
    o.n[2] = object_reals[base + 6u].xyz;
    return o;
}

// glam's DMat4::transform_point3.
real3 transform_point(ObjectMatrices o, real3 p) {
    precise real4 res = o.m[0] * p.x;
    res = o.m[1] * p.y + res;
    res = o.m[2] * p.z + res;
    res = o.m[3] + res;
    return res.xyz;
}

// glam's DMat3 * DVec3 (the normal matrix).
real3 transform_normal(ObjectMatrices o, real3 n) {
    precise real3 res = o.n[0] * n.x;
    res = res + o.n[1] * n.y;
    res = res + o.n[2] * n.z;
    return res;
}

// glam's DMat4 * DVec4 with w = 1 (clip_from_relative, from params).
real4 to_clip(real4 clip[4], real3 p) {
    precise real4 res = clip[0] * p.x;
    res = res + clip[1] * p.y;
    res = res + clip[2] * p.z;
    res = res + clip[3] * real(1.0);
    return res;
}

real dot3(real3 a, real3 b) {
    precise real x = a.x * b.x;
    precise real y = a.y * b.y;
    precise real z = a.z * b.z;
    precise real s = x + y;
    s = s + z;
    return s;
}

real3 cross3(real3 a, real3 b) {
    precise real x = a.y * b.z - b.y * a.z;
    precise real y = a.z * b.x - b.z * a.x;
    precise real z = a.x * b.y - b.x * a.y;
    return real3(x, y, z);
}

real length3(real3 v) {
    precise real l = sqrt(dot3(v, v));
    return l;
}

bool finite(real v) {
    return !isnan(v) && !isinf(v);
}

bool finite4(real4 v) {
    return finite(v.x) && finite(v.y) && finite(v.z) && finite(v.w);
}

// geom::clip's plane distances: w+x, w-x, w+y, w-y, z, w-z, w-W_MIN.
real plane_distance(real4 p, uint plane) {
    precise real d;
    switch (plane) {
    case 0u: d = p.w + p.x; break;
    case 1u: d = p.w - p.x; break;
    case 2u: d = p.w + p.y; break;
    case 3u: d = p.w - p.y; break;
    case 4u: d = p.z; break;
    case 5u: d = p.w - p.z; break;
    default: d = p.w - params[6].x; break;
    }
    return d;
}

// Puts p exactly on the plane (geom::clip's snap).
real4 onto_plane(real4 p, uint plane) {
    switch (plane) {
    case 0u: p.x = -p.w; break;
    case 1u: p.x = p.w; break;
    case 2u: p.y = -p.w; break;
    case 3u: p.y = p.w; break;
    case 4u: p.z = real(0.0); break;
    case 5u: p.z = p.w; break;
    default: p.w = params[6].x; break;
    }
    return p;
}

// scene::snap: round(256 v) half to even, then Rust's saturating `as i32`.
int snap_fixed(real v) {
    precise real scaled = v * real(FIXED_ONE);
    precise real r = roundEven(scaled);
    if (isnan(r)) {
        return 0;
    }
    if (r >= real(2147483647.0)) {
        return 2147483647;
    }
    if (r <= real(-2147483648.0)) {
        return -2147483647 - 1;
    }
    return int(r);
}

// The clipped polygon: clip position, world position, shading normal.
real4 poly_clip[CLIP_MAX_VERTICES];
real3 poly_world[CLIP_MAX_VERTICES];
real3 poly_normal[CLIP_MAX_VERTICES];
real4 next_clip[CLIP_MAX_VERTICES];
real3 next_world[CLIP_MAX_VERTICES];
real3 next_normal[CLIP_MAX_VERTICES];
real dist[CLIP_MAX_VERTICES];

// A convex polygon gains at most one vertex per plane; one that rounding
// made non-convex could gain more than the arrays hold: reported, never
// written past.
uint clip_overflow() {
    atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_CLIP));
    return 0u;
}

// geom::clip::clip_polygon on the `n` vertices in poly_*: the new count
// (0 when nothing remains).
uint clip_polygon(uint n) {
    for (uint k = 0u; k < n; k++) {
        if (!finite4(poly_clip[k])) {
            return 0u;
        }
    }
    for (uint plane = 0u; plane < 7u; plane++) {
        bool all_in = true;
        for (uint k = 0u; k < n; k++) {
            dist[k] = plane_distance(poly_clip[k], plane);
            all_in = all_in && dist[k] >= real(0.0);
        }
        if (all_in) {
            continue;
        }
        uint m = 0u;
        for (uint i = 0u; i < n; i++) {
            uint j = (i + n - 1u) % n; // edge j -> i
            real ds = dist[j];
            real de = dist[i];
            bool s_in = ds >= real(0.0);
            bool e_in = de >= real(0.0);
            if (s_in != e_in) {
                // From the inside end, whichever way the edge runs.
                uint a = s_in ? j : i;
                uint b = s_in ? i : j;
                real da = s_in ? ds : de;
                real db = s_in ? de : ds;
                if (da > real(0.0)) {
                    if (m == uint(CLIP_MAX_VERTICES)) {
                        return clip_overflow();
                    }
                    precise real den = da - db;
                    precise real t = da / den;
                    precise real4 c = poly_clip[a] + (poly_clip[b] - poly_clip[a]) * t;
                    precise real3 w = poly_world[a] + (poly_world[b] - poly_world[a]) * t;
                    precise real3 nn = poly_normal[a] + (poly_normal[b] - poly_normal[a]) * t;
                    next_clip[m] = onto_plane(c, plane);
                    next_world[m] = w;
                    next_normal[m] = nn;
                    m++;
                }
            }
            if (e_in) {
                if (m == uint(CLIP_MAX_VERTICES)) {
                    return clip_overflow();
                }
                next_clip[m] = poly_clip[i];
                next_world[m] = poly_world[i];
                next_normal[m] = poly_normal[i];
                m++;
            }
        }
        n = m;
        for (uint k = 0u; k < n; k++) {
            poly_clip[k] = next_clip[k];
            poly_world[k] = next_world[k];
            poly_normal[k] = next_normal[k];
        }
        if (n == 0u) {
            return 0u;
        }
    }
    // Merge consecutive equal positions (Vec::dedup_by keeps the first).
    uint m = 0u;
    for (uint k = 0u; k < n; k++) {
        if (m > 0u && poly_clip[m - 1u] == poly_clip[k]) {
            continue;
        }
        poly_clip[m] = poly_clip[k];
        poly_world[m] = poly_world[k];
        poly_normal[m] = poly_normal[k];
        m++;
    }
    while (m > 1u && poly_clip[0] == poly_clip[m - 1u]) {
        m--;
    }
    if (m < 3u) {
        return 0u;
    }
    for (uint k = 0u; k < m; k++) {
        if (!finite4(poly_clip[k])) {
            return 0u;
        }
    }
    return m;
}

// A clipped vertex on the screen: unsnapped framebuffer position (for
// screen culling), snapped position, depth and 1/w.
struct Screen {
    real2 fb;
    ivec2 snapped;
    float depth;
    float inv_w;
};

// stage::to_screen (with viewport_map).
Screen to_screen(real4 c) {
    precise real inv_w = real(1.0) / c.w;
    precise real nx = c.x * inv_w;
    precise real ny = c.y * inv_w;
    real4 vp = params[5];
    real vx = vp.x, vy = vp.y, vw = vp.z, vh = vp.w;
    precise real fx = vx + ((nx + real(1.0)) * real(0.5)) * vw;
    precise real fy = vy + ((real(1.0) - ny) * real(0.5)) * vh;
    precise real z = c.z * inv_w;
    // f64::clamp(0, 1): NaN passes through.
    if (z < real(0.0)) {
        z = real(0.0);
    }
    if (z > real(1.0)) {
        z = real(1.0);
    }
    Screen s;
    s.fb = real2(fx, fy);
    s.snapped = ivec2(snap_fixed(fx), snap_fixed(fy));
    s.depth = float(z);
    s.inv_w = float(inv_w);
    return s;
}

// cull::signed_area2 < 0 on the unsnapped positions.
bool front_on_screen(Screen a, Screen b, Screen c) {
    precise real2 d1 = b.fb - a.fb;
    precise real2 d2 = c.fb - a.fb;
    precise real area = d1.x * d2.y - d1.y * d2.x;
    return area < real(0.0);
}

// Twice the fixed-point area, exactly (DepthPlane::lavapipe's test).
int64_t fixed_area(Screen a, Screen b, Screen c) {
    i64vec2 f0 = i64vec2(a.snapped);
    i64vec2 f1 = i64vec2(b.snapped);
    i64vec2 f2 = i64vec2(c.snapped);
    return (f0.x - f1.x) * (f2.y - f0.y) - (f2.x - f0.x) * (f0.y - f1.y);
}

#if GEOMETRY_EMIT
// DepthPlane::lavapipe in separately rounded f32 operations: writes the
// plane (dzdx, dzdy, a0, 0) and its terms (dzdx_terms, dzdy_terms).
void depth_plane(Screen a, Screen b, Screen c, int64_t area, out vec4 plane, out vec2 terms) {
    // Area < 0: vertices 1 and 2 swap, as llvmpipe orders them.
    Screen s1 = area > 0l ? b : c;
    Screen s2 = area > 0l ? c : b;
    float one = float(FIXED_ONE);
    precise float x0 = float(a.snapped.x) / one;
    precise float y0 = float(a.snapped.y) / one;
    precise float x1 = float(s1.snapped.x) / one;
    precise float y1 = float(s1.snapped.y) / one;
    precise float x2 = float(s2.snapped.x) / one;
    precise float y2 = float(s2.snapped.y) / one;
    float z0 = a.depth, z1 = s1.depth, z2 = s2.depth;
    precise float e = (x0 - x1) * (y2 - y0);
    precise float f = (y0 - y1) * (x2 - x0);
    precise float ooa = 1.0 / (e - f);
    precise float dx20o = (x2 - x0) * ooa;
    precise float dy20o = (y2 - y0) * ooa;
    precise float dx01o = (x0 - x1) * ooa;
    precise float dy01o = (y0 - y1) * ooa;
    precise float dz01 = z0 - z1;
    precise float dz20 = z2 - z0;
    precise float t1 = dz01 * dy20o;
    precise float t2 = dz20 * dy01o;
    precise float t3 = dz20 * dx01o;
    precise float t4 = dz01 * dx20o;
    precise float dzdx = t1 - t2;
    precise float dzdy = t3 - t4;
    precise float half_px = 0.5;
    precise float ax = dzdx * (x0 - half_px);
    precise float ay = dzdy * (y0 - half_px);
    precise float a0 = z0 - (ax + ay);
    precise float tx = abs(t1) + abs(t2);
    precise float ty = abs(t3) + abs(t4);
    plane = vec4(dzdx, dzdy, a0, 0.0);
    terms = vec2(tx, ty);
}

MeshVertex out_vertex(Screen s, real3 world, real3 normal, vec3 face, uint material) {
    MeshVertex v;
    v.pos = vec4(float(s.snapped.x), float(s.snapped.y), s.depth, s.inv_w);
    v.world = vec4(vec3(world), uintBitsToFloat(material));
    v.normal = vec4(vec3(normal), 0.0);
    v.face = vec4(face, 0.0);
    return v;
}
#endif

// This invocation's GeometryStats counts (the counting passes sum them).
uint stats[7] = uint[7](0u, 0u, 0u, 0u, 0u, 0u, 0u);

void count_stat(uint stat) {
    stats[stat] += 1u;
}

// One fan triangle: 1 when it survives screen culling and snapping (and,
// with GEOMETRY_EMIT, is written to slot `at` if that is within capacity).
uint fan_triangle(Screen a, Screen b, Screen c, real3 wa, real3 wb, real3 wc,
                  real3 na, real3 nb, real3 nc, vec3 face, uint material, uint at) {
    if (pc.culling == CULL_SCREEN && !front_on_screen(a, b, c)) {
        count_stat(STAT_CULLED);
        return 0u;
    }
    int64_t area = fixed_area(a, b, c);
    if (area == 0l) {
        count_stat(STAT_VANISHED);
        return 0u;
    }
#if GEOMETRY_EMIT
    if (at < pc.capacity) {
        vec4 plane;
        vec2 terms;
        depth_plane(a, b, c, area, plane, terms);
        vertices[3u * at] = out_vertex(a, wa, na, face, material);
        vertices[3u * at + 1u] = out_vertex(b, wb, nb, face, material);
        vertices[3u * at + 2u] = out_vertex(c, wc, nc, face, material);
        planes[at] = plane;
        plane_terms[at] = terms;
    }
#endif
    return 1u;
}

Screen fan_screen[CLIP_MAX_VERTICES];

// What run_triangle returns, without GEOMETRY_CLIPPER, for a triangle
// that crosses a clip plane (a count is at most CLIP_MAX_VERTICES - 2).
#define NEEDS_CLIPPER 15u

// Runs the stage on triangle `tri`: the number of triangles it outputs.
// With GEOMETRY_EMIT they are written from slot `slot` on; the stats
// are counted into `stats`.
uint run_triangle(uint tri, uint slot) {
    uvec4 t0 = triangles[2u * tri];
    uvec4 t1 = triangles[2u * tri + 1u];
    uint object = t1.w;
    uvec4 o0 = objects[2u * object];
    uvec4 o1 = objects[2u * object + 1u];
    bool mirrored = o1.z != 0u;
    // stage::world_triangle: a mirrored object's winding turns round.
    uint pi1 = mirrored ? t0.z : t0.y;
    uint pi2 = mirrored ? t0.y : t0.z;
    uint ni1 = mirrored ? t1.y : t1.x;
    uint ni2 = mirrored ? t1.x : t1.y;
    ObjectMatrices om = object_matrices(object);
    real3 p0 = transform_point(om, positions[o0.x + t0.x].xyz);
    real3 p1 = transform_point(om, positions[o0.x + pi1].xyz);
    real3 p2 = transform_point(om, positions[o0.x + pi2].xyz);
    precise real3 e1 = p1 - p0;
    precise real3 e2 = p2 - p0;
    real3 cr = cross3(e1, e2);
    real len = length3(cr);
    if (isnan(len) || len <= real(0.0) || isinf(len)) {
        count_stat(STAT_DEGENERATE);
        return 0u;
    }
    precise real3 face = cr / len;
    if (pc.culling == CULL_CAMERA) {
        // cull::faces_viewer: N.V > 0 with V = eye - a or the direction.
        real3 viewer = params[4].xyz;
        precise real3 v = viewer - p0;
        if (pc.viewer_kind == VIEWER_DIRECTION) {
            v = viewer;
        }
        if (!(dot3(cr, v) > real(0.0))) {
            count_stat(STAT_CULLED);
            return 0u;
        }
    }
    real3 w0 = p0, w1 = p1, w2 = p2;
    real3 n0 = real3(0.0), n1 = real3(0.0), n2 = real3(0.0);
#if GEOMETRY_EMIT
    if (pc.shading == SHADING_FLAT) {
        precise real3 s = p0 + p1;
        s = s + p2;
        precise real3 centre = s / real(3.0);
        w0 = centre;
        w1 = centre;
        w2 = centre;
        n0 = face;
        n1 = face;
        n2 = face;
    } else {
        uint ni[3] = uint[3](t0.w, ni1, ni2);
        real3 n[3];
        for (uint k = 0u; k < 3u; k++) {
            real3 raw = real3(0.0);
            if (ni[k] < o0.z) {
                raw = transform_normal(om, normals[o0.y + ni[k]].xyz);
            }
            real l = length3(raw);
            precise real3 unit = raw / l;
            n[k] = (l > real(0.0) && !isinf(l)) ? unit : face;
        }
        n0 = n[0];
        n1 = n[1];
        n2 = n[2];
    }
#endif
    real4 clip[4];
    for (uint c = 0u; c < 4u; c++) {
        clip[c] = params[c];
    }
    real4 c0 = to_clip(clip, p0), c1 = to_clip(clip, p1), c2 = to_clip(clip, p2);
    uint material = o1.y;
    if (t1.z < o1.x) {
        material = materials[o0.w + t1.z];
    }
    vec3 f32face = vec3(face);
    // What clip_polygon will do: nothing for non-finite input; nothing
    // either when the first plane it cuts by has every vertex outside;
    // otherwise, when no plane cuts, only merge equal positions.
    if (!finite4(c0) || !finite4(c1) || !finite4(c2)) {
        count_stat(STAT_OUTSIDE);
        return 0u;
    }
    bool cut = false;
    bool all_out = false;
    for (uint plane = 0u; plane < 7u; plane++) {
        real d0 = plane_distance(c0, plane);
        real d1 = plane_distance(c1, plane);
        real d2 = plane_distance(c2, plane);
        bool all_in = d0 >= real(0.0) && d1 >= real(0.0) && d2 >= real(0.0);
        if (!cut && !all_in) {
            cut = true;
            all_out = d0 < real(0.0) && d1 < real(0.0) && d2 < real(0.0);
        }
    }
    if (cut && all_out) {
        count_stat(STAT_OUTSIDE);
        return 0u;
    }
    if (!cut) {
        // Nothing to clip: clip_polygon only merges equal positions, which
        // leaves fewer than three.
        if (c0 == c1 || c1 == c2 || c0 == c2) {
            count_stat(STAT_OUTSIDE);
            return 0u;
        }
        return fan_triangle(to_screen(c0), to_screen(c1), to_screen(c2), w0, w1, w2,
                            n0, n1, n2, f32face, material, slot);
    }
#if !GEOMETRY_CLIPPER
    // Left to the clip pass: lavapipe runs every branch of a shader for
    // every SIMD vector, so the rare clipper has a pass of its own.
    return NEEDS_CLIPPER;
#endif
    poly_clip[0] = c0;
    poly_clip[1] = c1;
    poly_clip[2] = c2;
    poly_world[0] = w0;
    poly_world[1] = w1;
    poly_world[2] = w2;
    poly_normal[0] = n0;
    poly_normal[1] = n1;
    poly_normal[2] = n2;
    uint n = clip_polygon(3u);
    if (n < 3u) {
        count_stat(STAT_OUTSIDE);
        return 0u;
    }
    if (n != 3u || poly_clip[0] != c0 || poly_clip[1] != c1 || poly_clip[2] != c2) {
        count_stat(STAT_CLIPPED);
    }
    for (uint k = 0u; k < n; k++) {
        fan_screen[k] = to_screen(poly_clip[k]);
    }
    uint out_count = 0u;
    for (uint k = 1u; k + 1u < n; k++) {
        out_count += fan_triangle(fan_screen[0], fan_screen[k], fan_screen[k + 1u],
                                  poly_world[0], poly_world[k], poly_world[k + 1u],
                                  poly_normal[0], poly_normal[k], poly_normal[k + 1u],
                                  f32face, material, slot + out_count);
    }
    return out_count;
}
