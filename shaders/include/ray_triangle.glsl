// A ray in f64 and the watertight ray-triangle test of Woop, Benthin & Wald
// (a port of src/ray/triangle.rs, operation for operation, with `precise`
// so nothing is fused that the host computes apart). Shared by the ray
// caster (ray_scene.glsl) and the partition traversals (partition_*.comp);
// needs no buffers.

struct DRay {
    dvec3 origin;
    dvec3 dir;
};

// A zero edge function becomes a tiny signed value by the edge's direction
// (ray::triangle::tie).
double edge_tie(double e, double xi, double yi, double xj, double yj) {
    if (e != 0.0LF) {
        return e;
    }
    double dx = xj - xi;
    double dy = yj - yi;
    bool owns = dy > 0.0LF || (dy == 0.0LF && dx < 0.0LF);
    return owns ? 2.2250738585072014e-308LF : -2.2250738585072014e-308LF;
}

// Woop, Benthin & Wald's watertight test (ray::triangle::Sheared::hit):
// t in (t_min, t_max) and the barycentric weights.
bool triangle_hit(DRay r, dvec3 v[3], double t_min, double t_max, out double t, out dvec3 w) {
    dvec3 a = abs(r.dir);
    int kz = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kz + 2) % 3;
    if (r.dir[kz] < 0.0LF) {
        int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    double sx = r.dir[kx] / r.dir[kz];
    double sy = r.dir[ky] / r.dir[kz];
    double sz = 1.0LF / r.dir[kz];
    precise double x[3];
    precise double y[3];
    precise double z[3];
    for (int i = 0; i < 3; ++i) {
        precise dvec3 rel = v[i] - r.origin;
        x[i] = rel[kx] - sx * rel[kz];
        y[i] = rel[ky] - sy * rel[kz];
        z[i] = sz * rel[kz];
    }
    precise double u = x[1] * y[2] - y[1] * x[2];
    precise double w1 = x[2] * y[0] - y[2] * x[0];
    precise double w2 = x[0] * y[1] - y[0] * x[1];
    // Zero area as the ray sees it (in the triangle's plane, or degenerate):
    // no tie rule may make that a hit.
    if (u + w1 + w2 == 0.0LF) {
        return false;
    }
    if (u == 0.0LF || w1 == 0.0LF || w2 == 0.0LF) {
        u = edge_tie(u, x[1], y[1], x[2], y[2]);
        w1 = edge_tie(w1, x[2], y[2], x[0], y[0]);
        w2 = edge_tie(w2, x[0], y[0], x[1], y[1]);
    }
    if ((u < 0.0LF || w1 < 0.0LF || w2 < 0.0LF) && (u > 0.0LF || w1 > 0.0LF || w2 > 0.0LF)) {
        return false;
    }
    precise double det = u + w1 + w2;
    if (det == 0.0LF) {
        return false;
    }
    precise double t_scaled = u * z[0] + w1 * z[1] + w2 * z[2];
    t = t_scaled / det;
    if (!(t > t_min && t < t_max)) {
        return false;
    }
    w = dvec3(u / det, w1 / det, w2 / det);
    return true;
}

// The next double above a positive finite t (f64::next_up).
double next_up(double t) {
    uvec2 b = unpackDouble2x32(t);
    b.x += 1u;
    if (b.x == 0u) {
        b.y += 1u;
    }
    return packDouble2x32(b);
}
