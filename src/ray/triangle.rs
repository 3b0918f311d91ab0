//! Watertight ray-triangle intersection (Woop, Benthin & Wald 2013), f64.
//!
//! The ray is sheared so it runs along +z from the origin; each triangle's
//! vertices are transformed the same way, and the three 2D edge functions
//! are evaluated on the same transformed vertices by every triangle that
//! shares an edge. An edge shared by two triangles therefore gives both
//! the same value with opposite sign, so a ray through an edge or a vertex
//! is never missed by both neighbours. Where an edge function is exactly 0
//! a tie rule decides (the edge is owned by the triangle whose edge runs
//! one way), so such a ray is also never counted by both.

use glam::DVec3;

use super::Ray;

/// The ray's shear, computed once per ray.
#[derive(Clone, Copy, Debug)]
pub struct Sheared {
    origin: DVec3,
    /// Axis permutation: kz is the dominant axis of the direction.
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
}

impl Sheared {
    pub fn new(ray: &Ray) -> Sheared {
        let d = ray.dir;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // Keep the winding: swap when the dominant component is negative.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Sheared {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
        }
    }

    /// The hit of the triangle `v` (any winding): its parameter and
    /// barycentric weights, when `t_min < t < t_max`.
    pub fn hit(&self, v: [DVec3; 3], t_min: f64, t_max: f64) -> Option<(f64, [f64; 3])> {
        let rel = v.map(|p| p - self.origin);
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let x = rel.map(|p| p[kx] - self.sx * p[kz]);
        let y = rel.map(|p| p[ky] - self.sy * p[kz]);
        let edge = |i: usize, j: usize| x[i] * y[j] - y[i] * x[j];
        let mut u = edge(1, 2);
        let mut w1 = edge(2, 0);
        let mut w2 = edge(0, 1);
        // Zero area as the ray sees it: the ray runs in the triangle's
        // plane (or the triangle is degenerate). The tie rule below must
        // not turn that into a hit.
        if u + w1 + w2 == 0.0 {
            return None;
        }
        // Exactly on an edge: both triangles sharing it compute the same
        // sheared vertices, so both see exactly 0; the edge's direction
        // decides which one owns the ray.
        if u == 0.0 || w1 == 0.0 || w2 == 0.0 {
            u = tie(u, x[1], y[1], x[2], y[2]);
            w1 = tie(w1, x[2], y[2], x[0], y[0]);
            w2 = tie(w2, x[0], y[0], x[1], y[1]);
        }
        if (u < 0.0 || w1 < 0.0 || w2 < 0.0) && (u > 0.0 || w1 > 0.0 || w2 > 0.0) {
            return None;
        }
        let det = u + w1 + w2;
        if det == 0.0 {
            return None;
        }
        let z = rel.map(|p| self.sz * p[kz]);
        let t_scaled = u * z[0] + w1 * z[1] + w2 * z[2];
        let t = t_scaled / det;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some((t, [u / det, w1 / det, w2 / det]))
    }
}

/// A zero edge function becomes a tiny signed value by a fixed rule on the
/// edge's direction (a top-left rule in the sheared plane), so exactly one
/// of the two triangles sharing the edge owns a ray through it.
fn tie(e: f64, xi: f64, yi: f64, xj: f64, yj: f64) -> f64 {
    if e != 0.0 {
        return e;
    }
    let (dx, dy) = (xj - xi, yj - yi);
    let owns = dy > 0.0 || (dy == 0.0 && dx < 0.0);
    if owns {
        f64::MIN_POSITIVE
    } else {
        -f64::MIN_POSITIVE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed octahedron: every ray through it (also through its edges
    /// and vertices) crosses its surface exactly twice.
    #[test]
    fn rays_through_edges_and_vertices_of_a_closed_mesh_cross_it_twice() {
        let p = [
            DVec3::X,
            DVec3::NEG_X,
            DVec3::Y,
            DVec3::NEG_Y,
            DVec3::Z,
            DVec3::NEG_Z,
        ];
        let faces = [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let normal = |f: &[usize; 3]| (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]);
        // Points on edges, with the two faces that share the edge; the
        // centre (through the vertices +-z on some rays) with none.
        let mut targets: Vec<(DVec3, Option<(usize, usize)>)> = vec![(DVec3::ZERO, None)];
        for (i, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let j = faces
                    .iter()
                    .position(|g| (0..3).any(|m| g[m] == b && g[(m + 1) % 3] == a))
                    .unwrap();
                for s in [0.5, 0.25, 1.0 / 3.0] {
                    targets.push((p[a] + (p[b] - p[a]) * s, Some((i, j))));
                }
            }
        }
        for &(target, shared) in &targets {
            for origin in [
                DVec3::new(0.0, 0.0, -5.0),
                DVec3::new(3.0, 0.0, 0.0),
                DVec3::new(0.0, 4.0, 0.0),
                DVec3::new(2.0, 3.0, -4.0),
            ] {
                // Aimed at the boundary point itself.
                let ray = Ray {
                    origin,
                    dir: target - origin,
                };
                let s = Sheared::new(&ray);
                let hits = faces
                    .iter()
                    .filter(|f| s.hit([p[f[0]], p[f[1]], p[f[2]]], -1e300, 1e300).is_some())
                    .count();
                // Through a silhouette edge (or along a face seen edge-on)
                // the ray only grazes: 0 or 2.
                let silhouette = shared.is_some_and(|(i, j)| {
                    let (a, b) = (
                        normal(&faces[i]).dot(ray.dir),
                        normal(&faces[j]).dot(ray.dir),
                    );
                    a.abs() < 1e-12 || b.abs() < 1e-12 || (a > 0.0) != (b > 0.0)
                });
                if silhouette {
                    assert!(
                        hits == 0 || hits == 2,
                        "{hits} grazing {target} from {origin}"
                    );
                } else {
                    assert_eq!(hits, 2, "towards {target} from {origin}");
                }
            }
        }
    }

    /// A point, a segment and a triangle seen edge-on have no area along
    /// the ray: no ray hits them, whatever the tie rule says on zero edges.
    #[test]
    fn zero_area_along_the_ray_is_never_hit() {
        let a = DVec3::new(0.5, 0.5, 0.0);
        let b = DVec3::new(-1.0, -1.0, 0.0);
        let flat = [
            DVec3::new(-1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        for origin in [
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(0.3, -0.2, 4.0),
            DVec3::new(-2.0, 0.0, 0.5),
        ] {
            for target in [a, b, (a + b) * 0.5, DVec3::ZERO, DVec3::new(0.2, 0.0, 0.1)] {
                let ray = Ray {
                    origin,
                    dir: target - origin,
                };
                let s = Sheared::new(&ray);
                assert_eq!(
                    s.hit([a, a, a], -1e300, 1e300),
                    None,
                    "a point, {origin} -> {target}"
                );
                assert_eq!(
                    s.hit([a, b, b], -1e300, 1e300),
                    None,
                    "a segment, {origin} -> {target}"
                );
                assert_eq!(
                    s.hit([b, a, a], -1e300, 1e300),
                    None,
                    "a segment, {origin} -> {target}"
                );
                if origin.y == 0.0 && target.y == 0.0 {
                    // In the flat triangle's plane.
                    assert_eq!(
                        s.hit(flat, -1e300, 1e300),
                        None,
                        "edge-on, {origin} -> {target}"
                    );
                }
            }
        }
    }
}
