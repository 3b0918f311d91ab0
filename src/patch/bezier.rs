//! Bicubic Bézier patches: evaluation, partial derivatives, normals that
//! stay defined at degenerate corners, and de Casteljau subdivision.
//!
//! A patch is Q(u, v) = Σ_r Σ_c B_r(u) B_c(v) P[r][c] with the cubic
//! Bernstein polynomials B; `u` runs along the rows index `r`, `v` along the
//! columns index `c` (the `.bpt` order). Its four edges are cubic Bézier
//! curves whose control points are the patch's border control points, so
//! two patches that share border control points share the edge exactly.
//!
//! Orientation: the front (outward) side is the side of Qv × Qu, the
//! convention of the `.bpt` teapot (its control points run clockwise seen
//! from outside when `u` is taken first).

use glam::DVec3;

/// A bicubic Bézier patch: `p[r][c]`, `u` along `r`, `v` along `c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    pub p: [[DVec3; 4]; 4],
}

/// The cubic Bernstein polynomials at `t`.
pub fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t]
}

/// Their derivatives at `t`.
pub fn bernstein_d(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        -3.0 * s * s,
        3.0 * s * s - 6.0 * t * s,
        6.0 * t * s - 3.0 * t * t,
        3.0 * t * t,
    ]
}

/// Their second derivatives at `t`.
pub fn bernstein_dd(t: f64) -> [f64; 4] {
    [6.0 * (1.0 - t), 18.0 * t - 12.0, 6.0 - 18.0 * t, 6.0 * t]
}

/// A cubic Bézier curve at `t`. At t = 0 and t = 1 it returns the end
/// control points exactly (the other weights are exact zeros), so patch
/// corners computed from any edge agree bit for bit. A curve collapsed to
/// one point returns that point (the weights' rounded sum is not exactly 1,
/// and a collapsed border must stay a single vertex).
pub fn curve(c: &[DVec3; 4], t: f64) -> DVec3 {
    if c[1] == c[0] && c[2] == c[0] && c[3] == c[0] {
        return c[0];
    }
    let b = bernstein(t);
    c[0] * b[0] + c[1] * b[1] + c[2] * b[2] + c[3] * b[3]
}

/// Splits a cubic at t = 1/2 (midpoint de Casteljau: every operation is
/// symmetric, so splitting the reversed curve gives the reversed halves).
pub fn split_curve(c: &[DVec3; 4]) -> ([DVec3; 4], [DVec3; 4]) {
    let m = |a: DVec3, b: DVec3| (a + b) * 0.5;
    let (a, b, cc) = (m(c[0], c[1]), m(c[1], c[2]), m(c[2], c[3]));
    let (d, e) = (m(a, b), m(b, cc));
    let f = m(d, e);
    ([c[0], a, d, f], [f, e, cc, c[3]])
}

/// Largest distance of a cubic's inner control points from its chord (a
/// bound on the curve's distance from the chord, by the convex hull).
pub fn curve_flatness(c: &[DVec3; 4]) -> f64 {
    let chord = c[3] - c[0];
    let len2 = chord.length_squared();
    let dist = |p: DVec3| {
        let d = p - c[0];
        if len2 == 0.0 {
            d.length()
        } else {
            let t = (d.dot(chord) / len2).clamp(0.0, 1.0);
            (d - chord * t).length()
        }
    };
    dist(c[1]).max(dist(c[2]))
}

impl Patch {
    /// From 16 points in `.bpt` order (k-th point is `p[k / 4][k % 4]`).
    pub fn from_points(points: &[DVec3]) -> Patch {
        let mut p = [[DVec3::ZERO; 4]; 4];
        for (k, q) in points.iter().take(16).enumerate() {
            p[k / 4][k % 4] = *q;
        }
        Patch { p }
    }

    fn combine(&self, bu: [f64; 4], bv: [f64; 4]) -> DVec3 {
        let mut s = DVec3::ZERO;
        for (r, row) in self.p.iter().enumerate() {
            let mut t = DVec3::ZERO;
            for (c, q) in row.iter().enumerate() {
                t += *q * bv[c];
            }
            s += t * bu[r];
        }
        s
    }

    /// Q(u, v).
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein(u), bernstein(v))
    }

    /// ∂Q/∂u.
    pub fn du(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein_d(u), bernstein(v))
    }

    /// ∂Q/∂v.
    pub fn dv(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein(u), bernstein_d(v))
    }

    /// Largest distance between control points: the patch's scale.
    pub fn extent(&self) -> f64 {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for q in self.p.iter().flatten() {
            lo = lo.min(*q);
            hi = hi.max(*q);
        }
        (hi - lo).length()
    }

    /// The unit outward normal Qv × Qu at (u, v).
    ///
    /// Where that cross product vanishes (a border collapsed to a point, as
    /// at the teapot's lid top and bottom centre, or parallel derivatives)
    /// the normal is its limit from inside the patch: the first non-zero
    /// term of the cross product's Taylor series along the direction toward
    /// the patch centre, then the cross product at points ever closer to the
    /// centre, then the corners' plane. It is never zero or NaN for a
    /// patch with finite control points.
    pub fn normal(&self, u: f64, v: f64) -> DVec3 {
        let scale = self.extent();
        if scale == 0.0 || !scale.is_finite() {
            return DVec3::Z;
        }
        // Cross products of derivatives scale with extent²; below this they
        // are rounding noise.
        let tiny = scale * scale * 1e-12;
        let (qu, qv) = (self.du(u, v), self.dv(u, v));
        let n = qv.cross(qu);
        if n.length() > tiny {
            return n.normalize();
        }
        // Toward the centre: the limit direction of N along (a, b).
        let (a, b) = (0.5 - u, 0.5 - v);
        let quu = self.combine(bernstein_dd(u), bernstein(v));
        let qvv = self.combine(bernstein(u), bernstein_dd(v));
        let quv = self.combine(bernstein_d(u), bernstein_d(v));
        let qu1 = quu * a + quv * b; // d(Qu) along (a, b)
        let qv1 = quv * a + qvv * b; // d(Qv) along (a, b)
        let n1 = qv.cross(qu1) + qv1.cross(qu);
        if n1.length() > tiny {
            return n1.normalize();
        }
        let n2 = qv1.cross(qu1);
        if n2.length() > tiny {
            return n2.normalize();
        }
        for k in 1..=12 {
            let t = 0.5f64.powi(40 - 3 * k);
            let (uu, vv) = (u + a * t, v + b * t);
            let n = self.dv(uu, vv).cross(self.du(uu, vv));
            if n.length() > tiny {
                return n.normalize();
            }
        }
        let p = &self.p;
        (p[0][3] - p[3][0])
            .cross(p[3][3] - p[0][0])
            .try_normalize()
            .unwrap_or(DVec3::Z)
    }

    /// Splits at u = 1/2 into the halves u ∈ [0, 1/2] and [1/2, 1].
    pub fn split_u(&self) -> (Patch, Patch) {
        let (mut a, mut b) = (*self, *self);
        for c in 0..4 {
            let col = [self.p[0][c], self.p[1][c], self.p[2][c], self.p[3][c]];
            let (l, r) = split_curve(&col);
            for k in 0..4 {
                a.p[k][c] = l[k];
                b.p[k][c] = r[k];
            }
        }
        (a, b)
    }

    /// Splits at v = 1/2 into the halves v ∈ [0, 1/2] and [1/2, 1].
    pub fn split_v(&self) -> (Patch, Patch) {
        let (mut a, mut b) = (*self, *self);
        for r in 0..4 {
            let (l, rr) = split_curve(&self.p[r]);
            a.p[r] = l;
            b.p[r] = rr;
        }
        (a, b)
    }

    /// Distance of the control points from the plane of the corners (the
    /// plane through their centroid, normal to the cross product of the
    /// diagonals; for a patch whose corners coincide, from the centroid).
    pub fn planarity(&self) -> f64 {
        let p = &self.p;
        let corners = [p[0][0], p[0][3], p[3][0], p[3][3]];
        let centre = (corners[0] + corners[1] + corners[2] + corners[3]) * 0.25;
        let n = (p[3][3] - p[0][0]).cross(p[0][3] - p[3][0]);
        let dist: Box<dyn Fn(DVec3) -> f64> = match n.try_normalize() {
            Some(n) => Box::new(move |q: DVec3| (q - centre).dot(n).abs()),
            None => Box::new(move |q: DVec3| (q - centre).length()),
        };
        p.iter().flatten().map(|q| dist(*q)).fold(0.0, f64::max)
    }

    /// The four border curves, counter-clockwise in (u, v): v = 0 (along u),
    /// u = 1 (along v), v = 1 (along u), u = 0 (along v); each in increasing
    /// parameter order.
    pub fn edges(&self) -> [[DVec3; 4]; 4] {
        let p = &self.p;
        [
            [p[0][0], p[1][0], p[2][0], p[3][0]],
            p[3],
            [p[0][3], p[1][3], p[2][3], p[3][3]],
            p[0],
        ]
    }

    /// How far the patch may be from the flat polygon it is drawn as: a
    /// bound on the chordal error that the subdivision test uses.
    ///
    /// With L the bilinear patch of the four corners (whose Bézier points
    /// are L(r/3, c/3)), e = max |P[r][c] − L(r/3, c/3)| bounds |Q − L|
    /// everywhere (the Bernstein weights sum to one), and the twist d = P00
    /// − P30 − P03 + P33 bounds L's distance from any triangulation of the
    /// corners by |d| / 4. A polygon fanned through surface points on the
    /// border adds at most e again, so 2e + |d| / 4 bounds the distance from
    /// Q(u, v) to the drawn triangle at the same parameters. It contains the
    /// planarity condition (the control points near the corners' plane) and
    /// also catches what planarity misses: a flat sub-patch whose borders or
    /// parameterisation bulge within its plane.
    pub fn flatness(&self) -> f64 {
        let p = &self.p;
        let (a, b, c, d) = (p[0][0], p[3][0], p[0][3], p[3][3]);
        let mut e = 0.0f64;
        for (r, row) in p.iter().enumerate() {
            let u = r as f64 / 3.0;
            for (k, q) in row.iter().enumerate() {
                let v = k as f64 / 3.0;
                let l = a * ((1.0 - u) * (1.0 - v))
                    + b * (u * (1.0 - v))
                    + c * ((1.0 - u) * v)
                    + d * (u * v);
                e = e.max((*q - l).length());
            }
        }
        2.0 * e + (a - b - c + d).length() / 4.0
    }

    /// Every control point is finite.
    pub fn is_finite(&self) -> bool {
        self.p.iter().flatten().all(|q| q.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wavy() -> Patch {
        let mut p = [[DVec3::ZERO; 4]; 4];
        for (r, row) in p.iter_mut().enumerate() {
            for (c, q) in row.iter_mut().enumerate() {
                let (x, y) = (r as f64, c as f64);
                *q = DVec3::new(x, y, ((r * 7 + c * 3) % 5) as f64 * 0.3);
            }
        }
        Patch { p }
    }

    #[test]
    fn corners_are_the_corner_control_points() {
        let q = wavy();
        assert_eq!(q.eval(0.0, 0.0), q.p[0][0]);
        assert_eq!(q.eval(1.0, 0.0), q.p[3][0]);
        assert_eq!(q.eval(0.0, 1.0), q.p[0][3]);
        assert_eq!(q.eval(1.0, 1.0), q.p[3][3]);
    }

    #[test]
    fn halves_evaluate_as_the_whole() {
        let q = wavy();
        let (a, b) = q.split_u();
        let (c, d) = q.split_v();
        for &(u, v) in &[(0.1, 0.7), (0.4, 0.2), (0.9, 0.95)] {
            assert!((a.eval(u, v) - q.eval(u / 2.0, v)).length() < 1e-12);
            assert!((b.eval(u, v) - q.eval(0.5 + u / 2.0, v)).length() < 1e-12);
            assert!((c.eval(u, v) - q.eval(u, v / 2.0)).length() < 1e-12);
            assert!((d.eval(u, v) - q.eval(u, 0.5 + v / 2.0)).length() < 1e-12);
        }
    }

    #[test]
    fn derivatives_match_differences() {
        let q = wavy();
        let h = 1e-6;
        let (u, v) = (0.3, 0.6);
        let du = (q.eval(u + h, v) - q.eval(u - h, v)) / (2.0 * h);
        let dv = (q.eval(u, v + h) - q.eval(u, v - h)) / (2.0 * h);
        assert!((du - q.du(u, v)).length() < 1e-6);
        assert!((dv - q.dv(u, v)).length() < 1e-6);
    }

    #[test]
    fn split_of_a_reversed_curve_is_the_reversed_split() {
        let c = [
            DVec3::new(0.1, 0.3, 0.7),
            DVec3::new(1.3, -0.2, 0.01),
            DVec3::new(2.9, 1.7, -0.4),
            DVec3::new(3.3, 0.6, 0.2),
        ];
        let r = [c[3], c[2], c[1], c[0]];
        let (a, b) = split_curve(&c);
        let (ra, rb) = split_curve(&r);
        assert_eq!([b[3], b[2], b[1], b[0]], ra);
        assert_eq!([a[3], a[2], a[1], a[0]], rb);
    }

    /// A dome whose u = 0 border collapses to its apex (like the teapot lid).
    fn dome() -> Patch {
        let mut p = [[DVec3::ZERO; 4]; 4];
        for (r, row) in p.iter_mut().enumerate() {
            let radius = r as f64 / 3.0;
            for (c, q) in row.iter_mut().enumerate() {
                let a = c as f64 / 3.0 * std::f64::consts::FRAC_PI_2;
                // Flat rows at the apex make it smooth (not a cone point).
                let z = [1.0, 1.0, 0.6, 0.0][r];
                *q = DVec3::new(radius * a.cos(), radius * a.sin(), z);
            }
        }
        Patch { p }
    }

    #[test]
    fn collapsed_border_gets_the_limit_normal() {
        let q = dome();
        for &v in &[0.0, 0.3, 1.0] {
            let n = q.normal(0.0, v);
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-12, "{n}");
            // The dome's apex normal is +z or -z (orientation), nothing else.
            assert!(n.z.abs() > 1.0 - 1e-9, "at v = {v}: {n}");
            // And it is the limit of the normals nearby.
            let near = q.normal(1e-4, v);
            assert!(n.dot(near) > 0.999, "{n} vs {near}");
        }
    }
}
