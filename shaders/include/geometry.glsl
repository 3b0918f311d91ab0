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
// write the triangles) and, for the accuracy knob, GEOMETRY_F32 (every
// real in f32 instead of f64; its results differ from the CPU stage).
#include "geometry_io.glsl"

real3 load3(uint which, uint index) {
    uint i = 3u * index;
    if (which == 0u) {
        return real3(positions[i], positions[i + 1u], positions[i + 2u]);
    }
    return real3(normals[i], normals[i + 1u], normals[i + 2u]);
}

real4 column(uint base, uint c) {
    uint i = base + 4u * c;
    return real4(object_reals[i], object_reals[i + 1u], object_reals[i + 2u], object_reals[i + 3u]);
}

// glam's DMat4::transform_point3.
real3 transform_point(uint base, real3 p) {
    precise real4 res = column(base, 0u) * p.x;
    res = column(base, 1u) * p.y + res;
    res = column(base, 2u) * p.z + res;
    res = column(base, 3u) + res;
    return res.xyz;
}

// glam's DMat3 * DVec3 (the normal matrix, after the 16 matrix reals).
real3 transform_normal(uint base, real3 n) {
    uint i = base + 16u;
    real3 c0 = real3(object_reals[i], object_reals[i + 1u], object_reals[i + 2u]);
    real3 c1 = real3(object_reals[i + 3u], object_reals[i + 4u], object_reals[i + 5u]);
    real3 c2 = real3(object_reals[i + 6u], object_reals[i + 7u], object_reals[i + 8u]);
    precise real3 res = c0 * n.x;
    res = res + c1 * n.y;
    res = res + c2 * n.z;
    return res;
}

// glam's DMat4 * DVec4 with w = 1 (clip_from_relative, from params).
real4 to_clip(real3 p) {
    real4 c0 = real4(params[0], params[1], params[2], params[3]);
    real4 c1 = real4(params[4], params[5], params[6], params[7]);
    real4 c2 = real4(params[8], params[9], params[10], params[11]);
    real4 c3 = real4(params[12], params[13], params[14], params[15]);
    precise real4 res = c0 * p.x;
    res = res + c1 * p.y;
    res = res + c2 * p.z;
    res = res + c3 * real(1.0);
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
    default: d = p.w - params[24]; break;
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
    default: p.w = params[24]; break;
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

// Screen position of each clipped vertex: unsnapped (for screen culling)
// and snapped, its depth and 1/w.
real2 screen_fb[CLIP_MAX_VERTICES];
ivec2 screen_fixed[CLIP_MAX_VERTICES];
float screen_depth[CLIP_MAX_VERTICES];
float screen_inv_w[CLIP_MAX_VERTICES];

// stage::to_screen (with viewport_map).
void to_screen(uint k) {
    real4 c = poly_clip[k];
    precise real inv_w = real(1.0) / c.w;
    precise real nx = c.x * inv_w;
    precise real ny = c.y * inv_w;
    real vx = params[20], vy = params[21], vw = params[22], vh = params[23];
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
    screen_fb[k] = real2(fx, fy);
    screen_fixed[k] = ivec2(snap_fixed(fx), snap_fixed(fy));
    screen_depth[k] = float(z);
    screen_inv_w[k] = float(inv_w);
}

// cull::signed_area2 < 0 on the unsnapped positions.
bool front_on_screen(uint a, uint b, uint c) {
    precise real2 d1 = screen_fb[b] - screen_fb[a];
    precise real2 d2 = screen_fb[c] - screen_fb[a];
    precise real area = d1.x * d2.y - d1.y * d2.x;
    return area < real(0.0);
}

// DepthPlane::lavapipe's zero-area test, in integers.
bool has_area(uint a, uint b, uint c) {
    i64vec2 f0 = i64vec2(screen_fixed[a]);
    i64vec2 f1 = i64vec2(screen_fixed[b]);
    i64vec2 f2 = i64vec2(screen_fixed[c]);
    int64_t area = (f0.x - f1.x) * (f2.y - f0.y) - (f2.x - f0.x) * (f0.y - f1.y);
    return area != 0l;
}

#if GEOMETRY_EMIT
// DepthPlane::lavapipe in separately rounded f32 operations: writes the
// plane (dzdx, dzdy, a0, 0) and its terms (dzdx_terms, dzdy_terms).
void depth_plane(uint a, uint b, uint c, out vec4 plane, out vec2 terms) {
    i64vec2 f0 = i64vec2(screen_fixed[a]);
    i64vec2 f1 = i64vec2(screen_fixed[b]);
    i64vec2 f2 = i64vec2(screen_fixed[c]);
    int64_t area = (f0.x - f1.x) * (f2.y - f0.y) - (f2.x - f0.x) * (f0.y - f1.y);
    // Area < 0: vertices 1 and 2 swap, as llvmpipe orders them.
    uint k1 = area > 0l ? b : c;
    uint k2 = area > 0l ? c : b;
    float one = float(FIXED_ONE);
    precise float x0 = float(screen_fixed[a].x) / one;
    precise float y0 = float(screen_fixed[a].y) / one;
    precise float x1 = float(screen_fixed[k1].x) / one;
    precise float y1 = float(screen_fixed[k1].y) / one;
    precise float x2 = float(screen_fixed[k2].x) / one;
    precise float y2 = float(screen_fixed[k2].y) / one;
    float z0 = screen_depth[a], z1 = screen_depth[k1], z2 = screen_depth[k2];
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
    precise float pc_ = 0.5;
    precise float ax = dzdx * (x0 - pc_);
    precise float ay = dzdy * (y0 - pc_);
    precise float a0 = z0 - (ax + ay);
    precise float tx = abs(t1) + abs(t2);
    precise float ty = abs(t3) + abs(t4);
    plane = vec4(dzdx, dzdy, a0, 0.0);
    terms = vec2(tx, ty);
}

MeshVertex out_vertex(uint k, vec3 face, uint material) {
    MeshVertex v;
    v.pos = vec4(float(screen_fixed[k].x), float(screen_fixed[k].y), screen_depth[k], screen_inv_w[k]);
    v.world = vec4(vec3(poly_world[k]), uintBitsToFloat(material));
    v.normal = vec4(vec3(poly_normal[k]), 0.0);
    v.face = vec4(face, 0.0);
    return v;
}
#endif

shared uint group_stats[8];
shared uint group_counts[WORKGROUP_SIZE];

// Runs the stage on triangle `tri`: the number of triangles it outputs.
// With GEOMETRY_EMIT they are written from slot `slot` on; otherwise the
// stats are counted into group_stats.
uint run_triangle(uint tri, uint slot) {
    InTriangle t = triangles[tri];
    Object o = objects[t.object];
    uint base = t.object * uint(GEOMETRY_OBJECT_REALS);
    bool mirrored = o.mirrored != 0u;
    // stage::world_triangle: a mirrored object's winding turns round.
    uint pi1 = mirrored ? t.p2 : t.p1;
    uint pi2 = mirrored ? t.p1 : t.p2;
    uint ni1 = mirrored ? t.n2 : t.n1;
    uint ni2 = mirrored ? t.n1 : t.n2;
    real3 p0 = transform_point(base, load3(0u, o.position_base + t.p0));
    real3 p1 = transform_point(base, load3(0u, o.position_base + pi1));
    real3 p2 = transform_point(base, load3(0u, o.position_base + pi2));
    precise real3 e1 = p1 - p0;
    precise real3 e2 = p2 - p0;
    real3 cr = cross3(e1, e2);
    real len = length3(cr);
    if (isnan(len) || len <= real(0.0) || isinf(len)) {
#if !GEOMETRY_EMIT
        atomicAdd(group_stats[STAT_DEGENERATE], 1u);
#endif
        return 0u;
    }
    precise real3 face = cr / len;
    if (pc.culling == CULL_CAMERA) {
        // cull::faces_viewer: N.V > 0 with V = eye - a or the direction.
        real3 viewer = real3(params[16], params[17], params[18]);
        precise real3 v = viewer - p0;
        if (pc.viewer_kind == VIEWER_DIRECTION) {
            v = viewer;
        }
        if (!(dot3(cr, v) > real(0.0))) {
#if !GEOMETRY_EMIT
            atomicAdd(group_stats[STAT_CULLED], 1u);
#endif
            return 0u;
        }
    }
    poly_world[0] = p0;
    poly_world[1] = p1;
    poly_world[2] = p2;
#if GEOMETRY_EMIT
    if (pc.shading == SHADING_FLAT) {
        precise real3 s = p0 + p1;
        s = s + p2;
        precise real3 centre = s / real(3.0);
        for (uint k = 0u; k < 3u; k++) {
            poly_world[k] = centre;
            poly_normal[k] = face;
        }
    } else {
        uint ni[3] = uint[3](t.n0, ni1, ni2);
        for (uint k = 0u; k < 3u; k++) {
            real3 raw = real3(0.0);
            if (ni[k] < o.normal_count) {
                raw = transform_normal(base, load3(1u, o.normal_base + ni[k]));
            }
            real l = length3(raw);
            precise real3 unit = raw / l;
            poly_normal[k] = (l > real(0.0) && !isinf(l)) ? unit : face;
        }
    }
#else
    for (uint k = 0u; k < 3u; k++) {
        poly_normal[k] = real3(0.0);
    }
#endif
    poly_clip[0] = to_clip(p0);
    poly_clip[1] = to_clip(p1);
    poly_clip[2] = to_clip(p2);
    real4 in0 = poly_clip[0], in1 = poly_clip[1], in2 = poly_clip[2];
    uint n = clip_polygon(3u);
    if (n < 3u) {
#if !GEOMETRY_EMIT
        atomicAdd(group_stats[STAT_OUTSIDE], 1u);
#endif
        return 0u;
    }
#if !GEOMETRY_EMIT
    if (n != 3u || poly_clip[0] != in0 || poly_clip[1] != in1 || poly_clip[2] != in2) {
        atomicAdd(group_stats[STAT_CLIPPED], 1u);
    }
#endif
    uint material = o.material;
    if (t.material < o.material_count) {
        material = materials[o.material_base + t.material];
    }
    for (uint k = 0u; k < n; k++) {
        to_screen(k);
    }
    uint out_count = 0u;
    for (uint k = 1u; k + 1u < n; k++) {
        if (pc.culling == CULL_SCREEN && !front_on_screen(0u, k, k + 1u)) {
#if !GEOMETRY_EMIT
            atomicAdd(group_stats[STAT_CULLED], 1u);
#endif
            continue;
        }
        if (!has_area(0u, k, k + 1u)) {
#if !GEOMETRY_EMIT
            atomicAdd(group_stats[STAT_VANISHED], 1u);
#endif
            continue;
        }
#if GEOMETRY_EMIT
        uint at = slot + out_count;
        if (at < pc.capacity) {
            vec4 plane;
            vec2 terms;
            depth_plane(0u, k, k + 1u, plane, terms);
            vec3 f32face = vec3(face);
            vertices[3u * at] = out_vertex(0u, f32face, material);
            vertices[3u * at + 1u] = out_vertex(k, f32face, material);
            vertices[3u * at + 2u] = out_vertex(k + 1u, f32face, material);
            planes[at] = plane;
            plane_terms[at] = terms;
        }
#endif
        out_count++;
    }
    return out_count;
}
