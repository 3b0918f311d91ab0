// Exact solids for the ray caster, in f64: the primitives' spans, the
// torus's quartic by isolated roots, and CSG trees by Roth's classification
// of interval lists. A port of src/ray/{poly,shape,csg}.rs, operation for
// operation, so the host f64 oracle and this shader agree to rounding.
// `precise` keeps the compiler from fusing what the host computes as
// separate operations.
//
// Needs: RAY_* constants, ray_scene.glsl's buffers and ray_triangle.glsl's
// DRay.

const double RAY_INF = 1.0e300LF;
const double DBL_EPS = 2.220446049250313e-16LF;

// glam's DVec3::dot, in its order and unfused.
double dot3(dvec3 a, dvec3 b) {
    precise double d = a.x * b.x + a.y * b.y + a.z * b.z;
    return d;
}

// glam's normalize: v times the reciprocal of its length.
dvec3 glam_normalize(dvec3 v) {
    precise double rcp = 1.0LF / sqrt(dot3(v, v));
    precise dvec3 u = v * rcp;
    return u;
}

// Whether glam's try_normalize succeeds (the reciprocal is finite, > 0).
bool glam_normalizable(dvec3 v) {
    precise double rcp = 1.0LF / sqrt(dot3(v, v));
    return rcp > 0.0LF && !isinf(rcp);
}

struct Span {
    double t0;
    double t1;
    dvec3 n0;
    dvec3 n1;
};

dvec3 ray_at(DRay r, double t) {
    precise dvec3 p = r.origin + r.dir * t;
    return p;
}

// ---- polynomial roots (ray::poly) ----

double poly_eval(double c[5], int deg, double t) {
    precise double acc = 0.0LF;
    for (int i = deg; i >= 0; --i) {
        acc = acc * t + c[i];
    }
    return acc;
}

double poly_error(double c[5], int deg, double t) {
    double at = abs(t);
    precise double e = 0.0LF;
    precise double p = 0.0LF;
    for (int i = deg; i >= 0; --i) {
        p = p * at + abs(c[i]);
        e = e * at + p;
    }
    return 4.0LF * DBL_EPS * e;
}

double poly_bisect(double c[5], int deg, double a, double b, double fa) {
    bool negative_at_a = fa < 0.0LF;
    for (int k = 0; k < 200; ++k) {
        double m = 0.5LF * (a + b);
        if (m <= a || m >= b) {
            break;
        }
        double fm = poly_eval(c, deg, m);
        if (fm == 0.0LF) {
            return m;
        }
        if ((fm < 0.0LF) == negative_at_a) {
            a = m;
        } else {
            b = m;
        }
    }
    return 0.5LF * (a + b);
}

// The real roots in [lo, hi] of the degree-`deg` polynomial c (deg >= 2),
// given the sorted roots `crit` of its derivative in [lo, hi].
int poly_roots_level(double c[5], int deg, double lo, double hi, double crit[4], int ncrit,
                     out double roots[4]) {
    double points[6];
    double values[6];
    bool zero[6];
    int n = ncrit + 2;
    points[0] = lo;
    for (int i = 0; i < ncrit; ++i) {
        points[i + 1] = crit[i];
    }
    points[n - 1] = hi;
    for (int i = 0; i < n; ++i) {
        values[i] = poly_eval(c, deg, points[i]);
    }
    for (int i = 0; i < n; ++i) {
        zero[i] = values[i] == 0.0LF
            || (i > 0 && i < n - 1 && abs(values[i]) <= poly_error(c, deg, points[i]));
    }
    int count = 0;
    for (int i = 0; i < n; ++i) {
        if (zero[i] && (count == 0 || roots[count - 1] != points[i]) && count < 4) {
            roots[count++] = points[i];
        }
        if (i < n - 1 && !zero[i] && !zero[i + 1] && (values[i] < 0.0LF) != (values[i + 1] < 0.0LF)) {
            double r = poly_bisect(c, deg, points[i], points[i + 1], values[i]);
            if ((count == 0 || roots[count - 1] != r) && count < 4) {
                roots[count++] = r;
            }
        }
    }
    return count;
}

// The real roots in [lo, hi] of the monic quartic c, ascending.
int quartic_roots(double c[5], double lo, double hi, out double roots[4]) {
    double d3[5] = double[5](6.0LF * c[3], 24.0LF * c[4], 0.0LF, 0.0LF, 0.0LF);
    double d2[5] = double[5](2.0LF * c[2], 6.0LF * c[3], 12.0LF * c[4], 0.0LF, 0.0LF);
    double d1[5] = double[5](c[1], 2.0LF * c[2], 3.0LF * c[3], 4.0LF * c[4], 0.0LF);
    double crit[4];
    double next[4];
    int n = 0;
    double t = -d3[0] / d3[1];
    if (t >= lo && t <= hi) {
        crit[0] = t;
        n = 1;
    }
    n = poly_roots_level(d2, 2, lo, hi, crit, n, next);
    n = poly_roots_level(d1, 3, lo, hi, next, n, crit);
    return poly_roots_level(c, 4, lo, hi, crit, n, roots);
}

// ---- primitives (ray::shape), in canonical space ----

// glam's normalize_or_zero (v times the reciprocal of its length, zero
// where that is not finite and positive), unfused, in f64.
dvec3 unit_or_zero(dvec3 v) {
    precise double rcp = 1.0LF / sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    precise dvec3 u = v * rcp;
    return rcp > 0.0LF && !isinf(rcp) ? u : dvec3(0.0LF);
}

// The outward normal of a quadric leaf at canonical point p.
dvec3 quadric_normal(dvec3 p, uint kind) {
    if (kind == RAY_LEAF_SPHERE) {
        return unit_or_zero(p);
    }
    if (kind == RAY_LEAF_CYLINDER) {
        return unit_or_zero(dvec3(p.x, 0.0LF, p.z));
    }
    precise double k = 0.5LF * (0.5LF * (1.0LF - p.y));
    return unit_or_zero(dvec3(p.x, k, p.z));
}

// Spans where a t^2 + b t + c <= 0; `kind` picks the gradient.
int quadric_spans(double a, double b, double c, DRay r, uint kind, out Span s[2]) {
    if (a == 0.0LF) {
        if (b == 0.0LF) {
            if (c <= 0.0LF) {
                s[0] = Span(-RAY_INF, RAY_INF, dvec3(0.0LF), dvec3(0.0LF));
                return 1;
            }
            return 0;
        }
        double t = -c / b;
        dvec3 n = quadric_normal(ray_at(r, t), kind);
        s[0] = b > 0.0LF ? Span(-RAY_INF, t, dvec3(0.0LF), n) : Span(t, RAY_INF, n, dvec3(0.0LF));
        return 1;
    }
    precise double disc = b * b - 4.0LF * a * c;
    if (disc <= 0.0LF) {
        if (a < 0.0LF) {
            s[0] = Span(-RAY_INF, RAY_INF, dvec3(0.0LF), dvec3(0.0LF));
            return 1;
        }
        return 0;
    }
    double sg = b >= 0.0LF ? 1.0LF : -1.0LF;
    precise double q = -0.5LF * (b + sg * sqrt(disc));
    double t0 = q / a;
    double t1 = c / q;
    if (t0 > t1) {
        double tmp = t0;
        t0 = t1;
        t1 = tmp;
    }
    dvec3 m0 = quadric_normal(ray_at(r, t0), kind);
    dvec3 m1 = quadric_normal(ray_at(r, t1), kind);
    if (a > 0.0LF) {
        s[0] = Span(t0, t1, m0, m1);
        return 1;
    }
    s[0] = Span(-RAY_INF, t0, dvec3(0.0LF), m0);
    s[1] = Span(t1, RAY_INF, m1, dvec3(0.0LF));
    return 2;
}

// The slab lo <= p[axis] <= hi; false when parallel and outside.
bool slab(DRay r, int axis, double lo, double hi, out Span s) {
    double o = r.origin[axis];
    double d = r.dir[axis];
    dvec3 n = dvec3(0.0LF);
    n[axis] = 1.0LF;
    if (d == 0.0LF) {
        s = Span(-RAY_INF, RAY_INF, dvec3(0.0LF), dvec3(0.0LF));
        return o >= lo && o <= hi;
    }
    double ta = (lo - o) / d;
    double tb = (hi - o) / d;
    s = ta < tb ? Span(ta, tb, -n, n) : Span(tb, ta, n, -n);
    return true;
}

// The common part of two spans, if it has positive length; ties keep
// `a`'s boundary.
bool span_intersect(Span a, Span b, out Span o) {
    o.t0 = a.t0 >= b.t0 ? a.t0 : b.t0;
    o.n0 = a.t0 >= b.t0 ? a.n0 : b.n0;
    o.t1 = a.t1 <= b.t1 ? a.t1 : b.t1;
    o.n1 = a.t1 <= b.t1 ? a.n1 : b.n1;
    return o.t0 < o.t1;
}

// The torus (|p|^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + z^2) <= 0, reparametrised
// from the point nearest its centre with a unit direction (see
// ray::shape::torus_spans for why).
double torus_f(dvec3 p, double big2, double r2) {
    precise double s = dot(p, p) + big2 - r2;
    return s * s - 4.0LF * big2 * (p.x * p.x + p.z * p.z);
}

dvec3 torus_normal(dvec3 p, double big2, double r2) {
    precise double s = dot3(p, p) + big2 - r2;
    precise dvec3 g = dvec3(4.0LF * p.x * (s - 2.0LF * big2), 4.0LF * p.y * s,
                            4.0LF * p.z * (s - 2.0LF * big2));
    return unit_or_zero(g);
}

int torus_spans(DRay r, double major, double minor, out Span s[2]) {
    double len = length(r.dir);
    if (len == 0.0LF) {
        return 0;
    }
    dvec3 d = r.dir / len;
    double shift = -dot(r.origin, d);
    dvec3 o = r.origin + d * shift;
    double bound = major + minor;
    precise double reach2 = bound * bound - dot(o, o);
    if (reach2 <= 0.0LF) {
        return 0;
    }
    double reach = sqrt(reach2) * (1.0LF + 1.0e-9LF) + 1.0e-12LF;
    double r2 = minor * minor;
    double big2 = major * major;
    precise double k = dot(o, o) + big2 - r2;
    double od = dot(o, d);
    precise double dx2 = d.x * d.x + d.z * d.z;
    precise double dxz = o.x * d.x + o.z * d.z;
    precise double oxz = o.x * o.x + o.z * o.z;
    precise double c0 = k * k - 4.0LF * big2 * oxz;
    precise double c1 = 4.0LF * od * k - 8.0LF * big2 * dxz;
    precise double c2 = 2.0LF * k + 4.0LF * od * od - 4.0LF * big2 * dx2;
    double c[5] = double[5](c0, c1, c2, 4.0LF * od, 1.0LF);
    double roots[4];
    int n = quartic_roots(c, -reach, reach, roots);
    int count = 0;
    bool open = false;
    double s0 = 0.0LF;
    for (int i = 0; i < n; ++i) {
        double sv = roots[i];
        double next = i + 1 < n ? roots[i + 1] : reach;
        bool inside_after = torus_f(o + d * (0.5LF * (sv + next)), big2, r2) < 0.0LF;
        if (!open && inside_after) {
            open = true;
            s0 = sv;
        } else if (open && !inside_after) {
            if (count < 2) {
                s[count++] = Span((s0 + shift) / len, (sv + shift) / len,
                                  torus_normal(o + d * s0, big2, r2),
                                  torus_normal(o + d * sv, big2, r2));
            }
            open = false;
        }
    }
    return count;
}

// ---- CSG (ray::csg) ----

Span stack_spans[RAY_STACK][RAY_SPANS];
int stack_count[RAY_STACK];

// Pushes the spans of leaf `leaf` (canonical ray `r`) onto slot `top`.
void leaf_spans(uint kind, dvec2 params, DRay r, int top) {
    Span s[2];
    int n = 0;
    dvec3 o = r.origin;
    dvec3 d = r.dir;
    if (kind == RAY_LEAF_SPHERE) {
        n = quadric_spans(dot(d, d), 2.0LF * dot(o, d), dot(o, o) - 1.0LF, r, kind, s);
    } else if (kind == RAY_LEAF_BOX) {
        Span acc = Span(-RAY_INF, RAY_INF, dvec3(0.0LF), dvec3(0.0LF));
        n = 1;
        for (int axis = 0; axis < 3 && n == 1; ++axis) {
            Span sl;
            Span x;
            if (!slab(r, axis, -1.0LF, 1.0LF, sl) || !span_intersect(acc, sl, x)) {
                n = 0;
            } else {
                acc = x;
            }
        }
        s[0] = acc;
    } else if (kind == RAY_LEAF_CYLINDER || kind == RAY_LEAF_CONE) {
        Span side[2];
        int m;
        if (kind == RAY_LEAF_CYLINDER) {
            m = quadric_spans(d.x * d.x + d.z * d.z, 2.0LF * (o.x * d.x + o.z * d.z),
                              o.x * o.x + o.z * o.z - 1.0LF, r, kind, side);
        } else {
            double ko = 0.5LF * (1.0LF - o.y);
            double kd = -0.5LF * d.y;
            m = quadric_spans(d.x * d.x + d.z * d.z - kd * kd,
                              2.0LF * (o.x * d.x + o.z * d.z - ko * kd),
                              o.x * o.x + o.z * o.z - ko * ko, r, kind, side);
        }
        Span by;
        if (slab(r, 1, -1.0LF, 1.0LF, by)) {
            for (int i = 0; i < m; ++i) {
                Span x;
                if (span_intersect(side[i], by, x)) {
                    s[n++] = x;
                }
            }
        }
    } else if (kind == RAY_LEAF_HALF_SPACE) {
        if (d.y == 0.0LF) {
            if (o.y <= 0.0LF) {
                s[0] = Span(-RAY_INF, RAY_INF, dvec3(0.0LF), dvec3(0.0LF));
                n = 1;
            }
        } else {
            double t = -o.y / d.y;
            s[0] = d.y > 0.0LF ? Span(-RAY_INF, t, dvec3(0.0LF), dvec3(0.0LF, 1.0LF, 0.0LF))
                               : Span(t, RAY_INF, dvec3(0.0LF, 1.0LF, 0.0LF), dvec3(0.0LF));
            n = 1;
        }
    } else {
        n = torus_spans(r, params.x, params.y, s);
    }
    for (int i = 0; i < n; ++i) {
        stack_spans[top][i] = s[i];
    }
    stack_count[top] = n;
}

bool op_holds(uint op, bool a, bool b) {
    return op == RAY_OP_UNION ? (a || b) : op == RAY_OP_INTERSECTION ? (a && b) : (a && !b);
}

// Roth's merge of slots `a` (left) and `a + 1` (right) into slot `a`.
// Boundaries at equal t are applied together, the left operand's first; the
// surface reported is the first of them whose own change, against the
// other operand's state after the group, gives the result after it (the
// host's rule); a subtracted solid's normals are turned round.
double boundary_t(int slot, int idx) {
    Span sp = stack_spans[slot][idx >> 1];
    return (idx & 1) == 0 ? sp.t0 : sp.t1;
}

void combine(uint op, int a) {
    Span out_spans[RAY_SPANS];
    int out_n = 0;
    int b = a + 1;
    int end_a = 2 * stack_count[a];
    int end_b = 2 * stack_count[b];
    int ia = 0;
    int ib = 0;
    bool in_a = false;
    bool in_b = false;
    bool open = false;
    double open_t = 0.0LF;
    dvec3 open_n = dvec3(0.0LF);
    while (ia < end_a || ib < end_b) {
        double ta = ia < end_a ? boundary_t(a, ia) : 1.0e301LF;
        double tb = ib < end_b ? boundary_t(b, ib) : 1.0e301LF;
        double t = min(ta, tb);
        bool before = op_holds(op, in_a, in_b);
        // The group at t: at most an exit and an entry per operand.
        bool g_left[4];
        bool g_entering[4];
        dvec3 g_normal[4];
        int g = 0;
        while (ia < end_a && boundary_t(a, ia) == t) {
            Span sp = stack_spans[a][ia >> 1];
            g_left[g] = true;
            g_entering[g] = (ia & 1) == 0;
            g_normal[g] = g_entering[g] ? sp.n0 : sp.n1;
            in_a = g_entering[g];
            g++;
            ia++;
        }
        while (ib < end_b && boundary_t(b, ib) == t) {
            Span sp = stack_spans[b][ib >> 1];
            g_left[g] = false;
            g_entering[g] = (ib & 1) == 0;
            g_normal[g] = g_entering[g] ? sp.n0 : sp.n1;
            in_b = g_entering[g];
            g++;
            ib++;
        }
        bool after = op_holds(op, in_a, in_b);
        if (before != after) {
            int pick = 0;
            for (int k = 0; k < g; ++k) {
                bool ca = g_left[k] ? g_entering[k] : in_a;
                bool cb = g_left[k] ? in_b : g_entering[k];
                if (op_holds(op, ca, cb) == after) {
                    pick = k;
                    break;
                }
            }
            dvec3 n = g_normal[pick];
            if (op == RAY_OP_DIFFERENCE && !g_left[pick]) {
                n = -n;
            }
            if (after) {
                open = true;
                open_t = t;
                open_n = n;
            } else if (open) {
                open = false;
                if (open_t < t && out_n < RAY_SPANS) {
                    out_spans[out_n++] = Span(open_t, t, open_n, n);
                }
            }
        }
    }
    for (int i = 0; i < out_n; ++i) {
        stack_spans[a][i] = out_spans[i];
    }
    stack_count[a] = out_n;
}

// A leaf's normal n mapped to camera-relative space and made unit
// (ray::csg's map: the normal matrix times n, glam's column order).
dvec3 to_parent_normal(RayLeaf leaf, dvec3 n) {
    precise dvec3 m = leaf.normal0.xyz * n.x + leaf.normal1.xyz * n.y + leaf.normal2.xyz * n.z;
    return unit_or_zero(m);
}

// ---- closed mesh leaves (ray::mesh_leaf) ----

// Pushes onto slot `top` the spans of the mesh leaf whose `count`
// triangles start at `first` (placed camera-relative, so `r` is not
// transformed): every watertight crossing, sorted by t (stably, in mesh
// order), swept as a winding count with crossings at equal t applied
// together; a crossing against the face normal enters. Pack bounds the
// crossings by RAY_MESH_CROSSINGS and the spans by RAY_SPANS.
void mesh_leaf_spans(uint first, uint count, DRay r, int top) {
    double ct[RAY_MESH_CROSSINGS];
    bool ce[RAY_MESH_CROSSINGS];
    dvec3 cn[RAY_MESH_CROSSINGS];
    int nc = 0;
    for (uint k = 0u; k < count; ++k) {
        RayTriangle tri = triangles[first + k];
        dvec3 v[3] = dvec3[3](tri.v0.xyz, tri.v1.xyz, tri.v2.xyz);
        double t;
        dvec3 w;
        if (!triangle_hit(r, v, -RAY_INF, RAY_INF, t, w) || nc == RAY_MESH_CROSSINGS) {
            continue;
        }
        // The host's face normal and its sign against the direction.
        precise dvec3 cr = cross(v[1] - v[0], v[2] - v[0]);
        precise dvec3 face = cr / sqrt(cr.x * cr.x + cr.y * cr.y + cr.z * cr.z);
        precise double facing = face.x * r.dir.x + face.y * r.dir.y + face.z * r.dir.z;
        // The host's interpolated normal (glam's try_normalize), else the face.
        precise dvec3 n = tri.n0.xyz * w.x + tri.n1.xyz * w.y + tri.n2.xyz * w.z;
        precise double rcp = 1.0LF / sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
        n = (rcp > 0.0LF && rcp < RAY_INF) ? n * rcp : dvec3(face);
        int at = nc;
        while (at > 0 && ct[at - 1] > t) {
            ct[at] = ct[at - 1];
            ce[at] = ce[at - 1];
            cn[at] = cn[at - 1];
            at--;
        }
        ct[at] = t;
        ce[at] = facing < 0.0LF;
        cn[at] = n;
        nc++;
    }
    int n_out = 0;
    int winding = 0;
    bool open = false;
    double open_t = 0.0LF;
    dvec3 open_n = dvec3(0.0LF);
    int k = 0;
    while (k < nc) {
        double t = ct[k];
        int end = k;
        int net = 0;
        int enter = -1;
        int leave = -1;
        while (end < nc && ct[end] == t) {
            net += ce[end] ? 1 : -1;
            if (ce[end] && enter < 0) {
                enter = end;
            }
            if (!ce[end] && leave < 0) {
                leave = end;
            }
            end++;
        }
        bool before = winding > 0;
        winding = max(winding + net, 0);
        bool after = winding > 0;
        if (!before && after) {
            open = true;
            open_t = t;
            open_n = cn[enter >= 0 ? enter : k];
        } else if (before && !after && open) {
            open = false;
            if (n_out < RAY_SPANS) {
                stack_spans[top][n_out++] = Span(open_t, t, open_n, cn[leave >= 0 ? leave : k]);
            }
        }
        k = end;
    }
    stack_count[top] = n_out;
}

// The first crossing strictly after t_min of solid `solid` along the
// camera-relative ray `r` (entering a span, or leaving one the ray starts
// in), with its outward unit normal.
bool solid_first_hit(uvec4 solid, DRay r, double t_min, out double t, out dvec3 n) {
    int top = 0;
    for (uint k = 0u; k < solid.y; ++k) {
        uvec4 node = program[solid.x + k];
        if (node.x >= RAY_OP_UNION) {
            combine(node.x, top - 2);
            top -= 1;
            continue;
        }
        if (node.x == RAY_LEAF_MESH) {
            mesh_leaf_spans(node.y, node.z, r, top);
            top += 1;
            continue;
        }
        RayLeaf leaf = leaves[node.y];
        // glam's transform_point3 / transform_vector3 order, unfused.
        precise dvec3 lo = leaf.inv0.xyz * r.origin.x + leaf.inv1.xyz * r.origin.y
            + leaf.inv2.xyz * r.origin.z + leaf.inv3.xyz;
        precise dvec3 ld = leaf.inv0.xyz * r.dir.x + leaf.inv1.xyz * r.dir.y
            + leaf.inv2.xyz * r.dir.z;
        leaf_spans(node.x, leaf.params.xy, DRay(lo, ld), top);
        for (int i = 0; i < stack_count[top]; ++i) {
            stack_spans[top][i].n0 = to_parent_normal(leaf, stack_spans[top][i].n0);
            stack_spans[top][i].n1 = to_parent_normal(leaf, stack_spans[top][i].n1);
        }
        top += 1;
    }
    for (int i = 0; i < stack_count[0]; ++i) {
        Span sp = stack_spans[0][i];
        if (sp.t0 > t_min) {
            t = sp.t0;
            n = sp.n0;
            return true;
        }
        if (sp.t1 > t_min && sp.t1 < RAY_INF) {
            t = sp.t1;
            n = sp.n1;
            return true;
        }
    }
    return false;
}
