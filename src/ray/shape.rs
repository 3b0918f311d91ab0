//! Exact primitives for ray casting, in f64, each a closed solid in its
//! own canonical space (the object's transform places it).
//!
//! A ray meets a solid in spans: the parameter intervals it spends inside,
//! each with the outward normal where it enters and leaves. Spans are what
//! CSG combines (Roth 1982), so every primitive answers with spans, not a
//! first hit. Tangent rays, which touch without entering, give no span.

use glam::DVec3;

use super::poly::roots_in;
use super::{Ray, Span};

/// A primitive in canonical form.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Primitive {
    /// The unit sphere at the origin (an ellipsoid under a scale).
    Sphere,
    /// The cube [-1, 1]^3.
    Box,
    /// Radius 1 about the y axis, y in [-1, 1], capped.
    Cylinder,
    /// Apex at y = 1, base radius 1 at y = -1, capped.
    Cone,
    /// The half-space y <= 0 (its plane is y = 0).
    HalfSpace,
    /// About the y axis: `major` from the axis to the tube's centre,
    /// `minor` the tube's radius (`minor < major`).
    Torus { major: f64, minor: f64 },
}

impl Primitive {
    /// The canonical solid's bounding box (infinite for the half-space).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Primitive::Sphere | Primitive::Box | Primitive::Cylinder | Primitive::Cone => {
                (DVec3::splat(-1.0), DVec3::splat(1.0))
            }
            Primitive::HalfSpace => (
                DVec3::NEG_INFINITY,
                DVec3::new(f64::INFINITY, 0.0, f64::INFINITY),
            ),
            Primitive::Torus { major, minor } => {
                let r = major + minor;
                (DVec3::new(-r, -minor, -r), DVec3::new(r, minor, r))
            }
        }
    }

    /// Whether canonical point `p` lies in the closed solid.
    pub fn contains(&self, p: DVec3) -> bool {
        match *self {
            Primitive::Sphere => p.length_squared() <= 1.0,
            Primitive::Box => p.abs().max_element() <= 1.0,
            Primitive::Cylinder => p.x * p.x + p.z * p.z <= 1.0 && p.y.abs() <= 1.0,
            Primitive::Cone => {
                let k = 0.5 * (1.0 - p.y);
                p.y.abs() <= 1.0 && p.x * p.x + p.z * p.z <= k * k
            }
            Primitive::HalfSpace => p.y <= 0.0,
            Primitive::Torus { major, minor } => {
                let q = (p.x * p.x + p.z * p.z).sqrt() - major;
                q * q + p.y * p.y <= minor * minor
            }
        }
    }

    /// The spans of `ray` (canonical space) inside the solid, in order.
    pub fn spans(&self, ray: &Ray) -> Vec<Span> {
        match *self {
            Primitive::Sphere => {
                let (o, d) = (ray.origin, ray.dir);
                quadric_spans(d.dot(d), 2.0 * o.dot(d), o.dot(o) - 1.0, ray, |p| p)
            }
            Primitive::Box => {
                let mut span = Span::everything();
                for axis in 0..3 {
                    let n = DVec3::AXES[axis];
                    span = match slab(ray, axis, -1.0, 1.0, n) {
                        Some(s) => match span.intersect(&s) {
                            Some(x) => x,
                            None => return Vec::new(),
                        },
                        None => return Vec::new(),
                    };
                }
                vec![span]
            }
            Primitive::Cylinder => {
                let (o, d) = (ray.origin, ray.dir);
                let side = quadric_spans(
                    d.x * d.x + d.z * d.z,
                    2.0 * (o.x * d.x + o.z * d.z),
                    o.x * o.x + o.z * o.z - 1.0,
                    ray,
                    |p| DVec3::new(p.x, 0.0, p.z),
                );
                clip_spans(side, slab(ray, 1, -1.0, 1.0, DVec3::Y))
            }
            Primitive::Cone => {
                // x^2 + z^2 <= ((1 - y) / 2)^2, below the apex, above the base.
                let (o, d) = (ray.origin, ray.dir);
                let (ko, kd) = (0.5 * (1.0 - o.y), -0.5 * d.y);
                let inside = quadric_spans(
                    d.x * d.x + d.z * d.z - kd * kd,
                    2.0 * (o.x * d.x + o.z * d.z - ko * kd),
                    o.x * o.x + o.z * o.z - ko * ko,
                    ray,
                    |p| DVec3::new(p.x, 0.5 * (0.5 * (1.0 - p.y)), p.z),
                );
                clip_spans(inside, slab(ray, 1, -1.0, 1.0, DVec3::Y))
            }
            Primitive::HalfSpace => half_space(ray).into_iter().collect(),
            Primitive::Torus { major, minor } => torus_spans(ray, major, minor),
        }
    }
}

/// The spans where `a t^2 + b t + c <= 0`; `grad` gives the outward normal
/// direction at a point.
fn quadric_spans(a: f64, b: f64, c: f64, ray: &Ray, grad: impl Fn(DVec3) -> DVec3) -> Vec<Span> {
    let at = |t: f64| grad(ray.at(t)).normalize_or_zero();
    let whole = || vec![Span::everything()];
    if a == 0.0 {
        if b == 0.0 {
            return if c <= 0.0 { whole() } else { Vec::new() };
        }
        let t = -c / b;
        return vec![if b > 0.0 {
            Span::new(f64::NEG_INFINITY, DVec3::ZERO, t, at(t))
        } else {
            Span::new(t, at(t), f64::INFINITY, DVec3::ZERO)
        }];
    }
    let disc = b * b - 4.0 * a * c;
    if disc <= 0.0 {
        // No crossing (or a tangent touch): all inside or all outside.
        return if a < 0.0 { whole() } else { Vec::new() };
    }
    // The stable pair of roots.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (mut t0, mut t1) = (q / a, c / q);
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if a > 0.0 {
        vec![Span::new(t0, at(t0), t1, at(t1))]
    } else {
        vec![
            Span::new(f64::NEG_INFINITY, DVec3::ZERO, t0, at(t0)),
            Span::new(t1, at(t1), f64::INFINITY, DVec3::ZERO),
        ]
    }
}

/// The span inside `lo <= p[axis] <= hi`; `n` the axis's unit normal.
/// None when the ray runs parallel to the slab, outside it.
fn slab(ray: &Ray, axis: usize, lo: f64, hi: f64, n: DVec3) -> Option<Span> {
    let (o, d) = (ray.origin[axis], ray.dir[axis]);
    if d == 0.0 {
        return (lo..=hi).contains(&o).then(Span::everything);
    }
    let (ta, tb) = ((lo - o) / d, (hi - o) / d);
    Some(if ta < tb {
        Span::new(ta, -n, tb, n)
    } else {
        Span::new(tb, n, ta, -n)
    })
}

fn clip_spans(spans: Vec<Span>, by: Option<Span>) -> Vec<Span> {
    let Some(by) = by else {
        return Vec::new();
    };
    spans.iter().filter_map(|s| s.intersect(&by)).collect()
}

fn half_space(ray: &Ray) -> Option<Span> {
    let (o, d) = (ray.origin.y, ray.dir.y);
    if d == 0.0 {
        return (o <= 0.0).then(Span::everything);
    }
    let t = -o / d;
    Some(if d > 0.0 {
        Span::new(f64::NEG_INFINITY, DVec3::ZERO, t, DVec3::Y)
    } else {
        Span::new(t, DVec3::Y, f64::INFINITY, DVec3::ZERO)
    })
}

/// The torus: `(|p|^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + z^2) <= 0`.
///
/// The ray is first reparametrised from the point nearest the torus's
/// centre, with a unit direction, so the quartic's coefficients stay of the
/// torus's own size however far away the ray starts; roots are searched
/// only inside the bounding sphere of radius R + r; and each interval
/// between consecutive roots is classified by the sign at its midpoint, so
/// a tangent (double) root never opens or closes a span by itself.
fn torus_spans(ray: &Ray, major: f64, minor: f64) -> Vec<Span> {
    let len = ray.dir.length();
    if len == 0.0 {
        return Vec::new();
    }
    let d = ray.dir / len;
    let shift = -ray.origin.dot(d);
    let o = ray.origin + d * shift;
    let bound = major + minor;
    let reach2 = bound * bound - o.dot(o);
    if reach2 <= 0.0 {
        return Vec::new();
    }
    let reach = reach2.sqrt() * (1.0 + 1e-9) + 1e-12;
    let (r2, big2) = (minor * minor, major * major);
    let f = |p: DVec3| {
        let s = p.dot(p) + big2 - r2;
        s * s - 4.0 * big2 * (p.x * p.x + p.z * p.z)
    };
    // |o + s d|^2 = s^2 + 2 (o.d) s + |o|^2, and o.d = 0 by construction.
    let k = o.dot(o) + big2 - r2;
    let od = o.dot(d);
    // g(s) = (s^2 + 2 od s + k)^2 - 4 R^2 ((ox + s dx)^2 + (oz + s dz)^2)
    let (dx2, dxz, oxz) = (
        d.x * d.x + d.z * d.z,
        o.x * d.x + o.z * d.z,
        o.x * o.x + o.z * o.z,
    );
    let c = [
        k * k - 4.0 * big2 * oxz,
        4.0 * od * k - 8.0 * big2 * dxz,
        2.0 * k + 4.0 * od * od - 4.0 * big2 * dx2,
        4.0 * od,
        1.0,
    ];
    let roots = roots_in(&c, -reach, reach);
    let grad = |p: DVec3| {
        let s = p.dot(p) + big2 - r2;
        DVec3::new(
            4.0 * p.x * (s - 2.0 * big2),
            4.0 * p.y * s,
            4.0 * p.z * (s - 2.0 * big2),
        )
        .normalize_or_zero()
    };
    let to_t = |s: f64| (s + shift) / len;
    let point = |s: f64| o + d * s;
    let mut spans = Vec::new();
    let mut entry: Option<f64> = None;
    for (i, &s) in roots.iter().enumerate() {
        let next = roots.get(i + 1).copied().unwrap_or(reach);
        let inside_after = f(point(0.5 * (s + next))) < 0.0;
        match (entry, inside_after) {
            (None, true) => entry = Some(s),
            (Some(s0), false) => {
                spans.push(Span::new(
                    to_t(s0),
                    grad(point(s0)),
                    to_t(s),
                    grad(point(s)),
                ));
                entry = None;
            }
            _ => {}
        }
    }
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
        Ray {
            origin: DVec3::from_array(o),
            dir: DVec3::from_array(d),
        }
    }

    #[test]
    fn a_sphere_box_and_cylinder_on_axis() {
        let r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        for p in [Primitive::Sphere, Primitive::Box, Primitive::HalfSpace] {
            let s = p.spans(&ray([0.3, 0.5, -5.0], [0.0, 0.0, 1.0]));
            assert!(!s.is_empty() || p == Primitive::HalfSpace, "{p:?}");
        }
        let s = Primitive::Sphere.spans(&r);
        assert_eq!((s[0].t0, s[0].t1), (4.0, 6.0));
        assert_eq!(s[0].n0, DVec3::NEG_Z);
        let b = Primitive::Box.spans(&r);
        assert_eq!((b[0].t0, b[0].t1), (4.0, 6.0));
        let c = Primitive::Cylinder.spans(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]));
        assert_eq!((c[0].t0, c[0].t1), (4.0, 6.0));
        assert_eq!(c[0].n0, DVec3::Y);
        let k = Primitive::Cone.spans(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]));
        assert!(
            (k[0].t0 - 4.0).abs() < 1e-12 && (k[0].t1 - 6.0).abs() < 1e-12,
            "{k:?}"
        );
    }

    #[test]
    fn a_torus_in_its_own_plane_is_two_circles() {
        // In the plane y = 0 the torus is the ring R - r <= |p| <= R + r.
        let (big, small) = (2.0, 0.5);
        let t = Primitive::Torus {
            major: big,
            minor: small,
        };
        for h in [0.0, 0.7, 1.49, 1.5, 1.51, 2.3, 2.4999999, 2.5, 2.6] {
            let spans = t.spans(&ray([-10.0, 0.0, h], [1.0, 0.0, 0.0]));
            let (outer, inner) = (big + small, big - small);
            let expect: Vec<(f64, f64)> = if h >= outer {
                vec![]
            } else if h >= inner {
                let w = (outer * outer - h * h).sqrt();
                vec![(10.0 - w, 10.0 + w)]
            } else {
                let (w, v) = (
                    (outer * outer - h * h).sqrt(),
                    (inner * inner - h * h).sqrt(),
                );
                vec![(10.0 - w, 10.0 - v), (10.0 + v, 10.0 + w)]
            };
            let got: Vec<(f64, f64)> = spans.iter().map(|s| (s.t0, s.t1)).collect();
            assert_eq!(got.len(), expect.len(), "h = {h}: {got:?} vs {expect:?}");
            for (g, e) in got.iter().zip(&expect) {
                // 2e-7: a root where the ring is nearly tangent is only
                // determined to about sqrt(eps) of the radius.
                assert!(
                    (g.0 - e.0).abs() < 2e-7 && (g.1 - e.1).abs() < 2e-7,
                    "h = {h}: {got:?} vs {expect:?}"
                );
            }
        }
    }

    /// Rays tangent to the torus, and offset from tangency by tiny
    /// amounts, must agree with the sign of the implicit function sampled
    /// densely along them: no span where f > 0 (a speckle), none missing
    /// where f < 0 (a hole), except within 1e-6 of a surface.
    #[test]
    fn grazing_rays_agree_with_the_implicit_function() {
        use rand::{Rng, SeedableRng};
        let (big, small) = (1.0, 0.35);
        let torus = Primitive::Torus {
            major: big,
            minor: small,
        };
        let f = |p: DVec3| {
            let s = p.dot(p) + big * big - small * small;
            s * s - 4.0 * big * big * (p.x * p.x + p.z * p.z)
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let mut checked = 0;
        for _ in 0..400 {
            let (u, v) = (
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.0..std::f64::consts::TAU),
            );
            let centre = DVec3::new(big * u.cos(), 0.0, big * u.sin());
            let n = DVec3::new(v.cos() * u.cos(), v.sin(), v.cos() * u.sin());
            let p = centre + n * small;
            let tangent = n.any_orthonormal_vector().rotate_towards(
                n.cross(n.any_orthonormal_vector()),
                rng.random_range(0.0..3.0),
            );
            for offset in [0.0, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3] {
                let start = p + n * offset - tangent * 3.0;
                let r = ray(start.to_array(), (tangent * 1.7).to_array());
                let spans = torus.spans(&r);
                for k in 0..=4000 {
                    let t = 6.0 / 1.7 * f64::from(k) / 4000.0;
                    let q = r.at(t);
                    let by_spans = spans.iter().any(|s| s.t0 <= t && t <= s.t1);
                    let value = f(q);
                    // Near the surface either answer is right.
                    let grad = 4.0 * big * big * q.length() + 1.0;
                    if value.abs() < 1e-6 * grad {
                        continue;
                    }
                    assert_eq!(
                        by_spans,
                        value < 0.0,
                        "offset {offset}, t {t}: f = {value:e}, spans {spans:?}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 1_000_000);
    }
}
