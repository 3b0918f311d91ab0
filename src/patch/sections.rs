//! Moving sections: a cubic section curve carried along a cubic path,
//! optionally scaled and twisted as it moves, as a net of Bézier patches.
//!
//! The section is a cubic Bézier curve in its own frame (x, y across the
//! path, z along it); the path is a cubic Bézier curve. At each of `spans +
//! 1` stations t_j = j / spans the section is placed in a rotation-minimising
//! frame of the path (double reflection, Wang et al. 2008, started from a
//! normal perpendicular to the first tangent), scaled by the linearly
//! interpolated scale and turned by the interpolated twist. Since that
//! placement is affine, each placed section is again a cubic with the
//! placed control points. Between stations each control point follows a
//! Catmull-Rom cubic (one-sided at the ends), whose Bézier points are the
//! rows of one patch per span: consecutive patches share their border row
//! exactly and join C1 along the path, so the net tessellates without
//! cracks. Rows run along the path (u = t), columns along the section
//! (v = s), so a section running counter-clockwise about the path's
//! direction faces outward. Exact in s; in t the surface interpolates the stations and
//! approximates the frame's motion between them.
//!
//! The sweep meshes of [`crate::scene::mesh::sweep`] follow a polyline path
//! with mitred rings and a circular section; this builder needs smooth
//! frames on a curve instead, so the two share no code beyond the idea.

use glam::{DQuat, DVec3};

use super::bezier::{bernstein, bernstein_d, Patch};
use super::PatchError;

/// Most spans along the path.
pub const MAX_SPANS: u32 = 4096;

/// A section moved along a path.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// The section's Bézier control points (x, y across the path, z along).
    pub curve: [DVec3; 4],
    /// The path's Bézier control points.
    pub path: [DVec3; 4],
    /// Scale of the section at the path's start and end.
    pub scale: [f64; 2],
    /// Turn of the section about the path, in degrees, at start and end.
    pub twist: [f64; 2],
    /// Patches along the path.
    pub spans: u32,
}

fn path_at(c: &[DVec3; 4], t: f64) -> (DVec3, DVec3) {
    let (b, d) = (bernstein(t), bernstein_d(t));
    let p = c[0] * b[0] + c[1] * b[1] + c[2] * b[2] + c[3] * b[3];
    let v = c[0] * d[0] + c[1] * d[1] + c[2] * d[2] + c[3] * d[3];
    (p, v)
}

impl Section {
    /// The patch net, one patch per span.
    pub fn patches(&self) -> Result<Vec<Patch>, PatchError> {
        let bad = |m: String| Err(PatchError::Invalid(m));
        if !(1..=MAX_SPANS).contains(&self.spans) {
            return bad(format!(
                "spans must be in 1..={MAX_SPANS}, got {}",
                self.spans
            ));
        }
        let finite = self.curve.iter().chain(&self.path).all(|q| q.is_finite())
            && self.scale.iter().chain(&self.twist).all(|x| x.is_finite());
        if !finite {
            return bad("every control point, scale and twist must be finite".into());
        }
        let n = self.spans as usize;
        // Fine steps for the frame, so the rotation-minimising frame is
        // followed closely between stations.
        let fine = 16 * n;
        let (p0, t0) = path_at(&self.path, 0.0);
        let Some(mut tangent) = t0.try_normalize() else {
            return bad("the path's first tangent is zero (first two control points equal)".into());
        };
        let mut normal = tangent.any_orthonormal_vector();
        let mut point = p0;
        let mut stations = Vec::with_capacity(n + 1);
        for k in 0..=fine {
            let t = k as f64 / fine as f64;
            if k > 0 {
                let (p, v) = path_at(&self.path, t);
                let Some(tn) = v.try_normalize() else {
                    return bad(format!("the path's tangent vanishes at t = {t}"));
                };
                // Double reflection.
                let v1 = p - point;
                let c1 = v1.length_squared();
                if c1 > 0.0 {
                    let rl = normal - v1 * (2.0 / c1 * v1.dot(normal));
                    let tl = tangent - v1 * (2.0 / c1 * v1.dot(tangent));
                    let v2 = tn - tl;
                    let c2 = v2.length_squared();
                    normal = if c2 > 0.0 {
                        rl - v2 * (2.0 / c2 * v2.dot(rl))
                    } else {
                        rl
                    };
                }
                normal = (normal - tn * normal.dot(tn)).normalize();
                tangent = tn;
                point = p;
            }
            if k % 16 == 0 {
                let s = t;
                let scale = self.scale[0] + (self.scale[1] - self.scale[0]) * s;
                let twist = (self.twist[0] + (self.twist[1] - self.twist[0]) * s).to_radians();
                let turn = DQuat::from_axis_angle(tangent, twist);
                let (x, y) = (turn * normal, turn * tangent.cross(normal));
                stations.push(
                    self.curve
                        .map(|q| point + (x * q.x + y * q.y) * scale + tangent * q.z),
                );
            }
        }
        let mut out = Vec::with_capacity(n);
        for j in 0..n {
            let prev = if j == 0 { 0 } else { j - 1 };
            let next = (j + 2).min(n);
            let (a, b) = (&stations[j], &stations[j + 1]);
            let (da, db) = ((j + 1 - prev) as f64, (next - j) as f64);
            let mut p = [[DVec3::ZERO; 4]; 4];
            for c in 0..4 {
                // Catmull-Rom tangents, per station step, as Bézier points.
                let ta = (stations[j + 1][c] - stations[prev][c]) / da;
                let tb = (stations[next][c] - stations[j][c]) / db;
                p[0][c] = a[c];
                p[1][c] = a[c] + ta / 3.0;
                p[2][c] = b[c] - tb / 3.0;
                p[3][c] = b[c];
            }
            out.push(Patch { p });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight() -> Section {
        Section {
            curve: [
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(1.0, 0.5, 0.0),
                DVec3::new(0.5, 1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            path: [
                DVec3::ZERO,
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(0.0, 0.0, 2.0),
                DVec3::new(0.0, 0.0, 3.0),
            ],
            scale: [1.0, 1.0],
            twist: [0.0, 0.0],
            spans: 3,
        }
    }

    #[test]
    fn a_straight_path_translates_the_section() {
        let ps = straight().patches().unwrap();
        assert_eq!(ps.len(), 3);
        for (j, p) in ps.iter().enumerate() {
            // Each border row is the section, moved to its station.
            for c in 0..4 {
                let d0 = p.p[0][c] - DVec3::new(0.0, 0.0, j as f64);
                let d3 = p.p[3][c] - DVec3::new(0.0, 0.0, j as f64 + 1.0);
                assert!((d0.length() - ps[0].p[0][c].length()).abs() < 1e-12);
                assert!((d0 - d3).length() < 1e-12);
            }
        }
        for w in ps.windows(2) {
            assert_eq!(w[0].p[3], w[1].p[0], "spans share their border bit for bit");
        }
    }

    #[test]
    fn scale_and_twist_reach_the_end() {
        let mut s = straight();
        s.scale = [1.0, 2.0];
        s.twist = [0.0, 90.0];
        let ps = s.patches().unwrap();
        let end = ps.last().unwrap().p[3];
        let start = ps[0].p[0];
        for c in 0..4 {
            let (a, b) = (start[c], end[c] - DVec3::new(0.0, 0.0, 3.0));
            assert!((b.length() - 2.0 * a.length()).abs() < 1e-9);
            assert!(a.dot(b).abs() < 1e-9, "a quarter turn: {a} vs {b}");
        }
    }

    #[test]
    fn bad_arguments_are_refused() {
        let mut s = straight();
        s.spans = 0;
        assert!(s.patches().is_err());
        let mut s = straight();
        s.path[1] = s.path[0];
        s.path[2] = s.path[0];
        s.path[3] = s.path[0];
        assert!(s.patches().is_err());
        let mut s = straight();
        s.scale[0] = f64::NAN;
        assert!(s.patches().is_err());
    }
}
