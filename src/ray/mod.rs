//! Ray casting in f64 on the host: exact primitives, CSG trees and the
//! first-hit queries an oracle needs.
//!
//! This is the CPU side of the ray-casting work: [`shape`] intersects the
//! primitives (the torus through the robust root finder of [`poly`]),
//! [`csg`] combines their spans by Roth's interval classification. It is
//! written to be the oracle for a GPU ray caster, so it favours exactness
//! and clear tie rules over speed.

pub mod cast;
pub mod csg;
pub mod mesh_leaf;
pub mod optics;
pub mod partition;
pub mod poly;
pub mod render;
pub mod shape;
pub mod trace;
pub mod triangle;
pub mod voxel;
pub mod world;

use glam::DVec3;

/// The eight corners of the box `[lo, hi]`.
pub fn box_corners(lo: DVec3, hi: DVec3) -> impl Iterator<Item = DVec3> {
    (0..8).map(move |k| {
        DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// A ray `origin + t dir`; `dir` need not be unit length (transforms keep
/// `t` unchanged).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

impl Ray {
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }
}

/// An interval of the ray inside a solid, with the outward unit normals
/// where it enters (`n0`) and leaves (`n1`); zero where the span is
/// unbounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    pub t0: f64,
    pub n0: DVec3,
    pub t1: f64,
    pub n1: DVec3,
}

impl Span {
    pub fn new(t0: f64, n0: DVec3, t1: f64, n1: DVec3) -> Span {
        Span { t0, n0, t1, n1 }
    }

    /// The whole line.
    pub fn everything() -> Span {
        Span::new(f64::NEG_INFINITY, DVec3::ZERO, f64::INFINITY, DVec3::ZERO)
    }

    /// The common part, if it has positive length.
    pub fn intersect(&self, other: &Span) -> Option<Span> {
        let (t0, n0) = if self.t0 >= other.t0 {
            (self.t0, self.n0)
        } else {
            (other.t0, other.n0)
        };
        let (t1, n1) = if self.t1 <= other.t1 {
            (self.t1, self.n1)
        } else {
            (other.t1, other.n1)
        };
        (t0 < t1).then(|| Span::new(t0, n0, t1, n1))
    }
}

/// The first surface crossing strictly after `t_min`: entering a span, or
/// leaving one the ray starts inside. Its parameter and outward normal.
pub fn first_crossing(spans: &[Span], t_min: f64) -> Option<(f64, DVec3)> {
    for s in spans {
        if s.t0 > t_min {
            return Some((s.t0, s.n0));
        }
        if s.t1 > t_min && s.t1.is_finite() {
            return Some((s.t1, s.n1));
        }
    }
    None
}
