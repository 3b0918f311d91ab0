//! CSG leaves that are closed triangle meshes.
//!
//! A mesh bounds a solid only if it is closed and consistently wound, so
//! that is checked once, at load ([`MeshLeaf::new`]), on positions welded
//! by exact value (meshes with split normals repeat positions). A ray's
//! spans are then its crossings of the triangles (the watertight test of
//! [`super::triangle`], which counts a ray through a shared edge or vertex
//! once), sorted by `t` and swept as a winding count: a crossing against a
//! face's normal enters, one along it leaves, and crossings at the same
//! `t` are applied together, so a ray touching a silhouette edge (one
//! entering and one leaving crossing there) opens no interval. The inside
//! test counts crossings along a fixed, non-axial ray the same way.
//!
//! The triangles are placed by the same function as plain meshes'
//! ([`super::world::place_mesh`]): a mesh leaf and the same mesh drawn as
//! an object see bit-identical vertices, normals and hits.

use std::collections::HashMap;

use glam::{DMat4, DVec3};

use super::triangle::Sheared;
use super::world::{place_mesh, Placed};
use super::{Ray, Span};
use crate::scene::mesh::Mesh;

/// A closed, consistently wound, outward mesh as a solid.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshLeaf {
    /// The mesh as loaded, in the leaf's own space (what z-buffer CSG
    /// draws and the GPU ray caster packs).
    pub mesh: Mesh,
    /// Its non-degenerate triangles, placed (by the identity, or by
    /// [`MeshLeaf::placed`]).
    pub triangles: Vec<Placed>,
    /// The triangles' bounding box.
    pub lo: DVec3,
    pub hi: DVec3,
}

/// Why a mesh does not bound a solid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OpenMesh {
    #[error("the mesh has no triangle with area")]
    Empty,
    #[error("the mesh is open: the edge {0} - {1} belongs to one triangle only")]
    Boundary(DVec3, DVec3),
    #[error(
        "the mesh is not a closed, consistently wound surface: the edge {0} - {1} runs the same way in two triangles (a flipped triangle, or more than two triangles on one edge)"
    )]
    Winding(DVec3, DVec3),
    #[error("the mesh is wound inside out (its volume is negative)")]
    InsideOut,
    #[error("the mesh encloses no volume (its faces cancel, as a sheet's two sides do)")]
    NoVolume,
}

/// The fixed direction of the inside test's ray: off every axis and
/// diagonal, so a ray from a sample point does not run in the plane of an
/// axis-aligned face.
const INSIDE_RAY: DVec3 = DVec3::new(
    0.812_403_840_463_596,
    0.443_749_140_112_2,
    0.378_261_803_298_7,
);

impl MeshLeaf {
    /// Checks that `mesh` is closed (every edge of positions welded by
    /// exact value shared by exactly two triangles, running opposite ways)
    /// and wound outward.
    pub fn new(mesh: Mesh) -> Result<MeshLeaf, OpenMesh> {
        let key = |p: DVec3| (p + DVec3::ZERO).to_array().map(f64::to_bits);
        let mut weld: HashMap<[u64; 3], u32> = HashMap::new();
        let ids: Vec<u32> = mesh
            .positions
            .iter()
            .map(|&p| {
                let n = weld.len() as u32;
                *weld.entry(key(p)).or_insert(n)
            })
            .collect();
        let mut at: Vec<DVec3> = vec![DVec3::ZERO; weld.len()];
        for (i, &id) in ids.iter().enumerate() {
            at[id as usize] = mesh.positions[i];
        }
        // Directed edges, each counted; a triangle that repeats a welded
        // position has no area and only edges that cancel: skipped.
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &mesh.triangles {
            let [a, b, c] = t.positions.map(|i| ids[i as usize]);
            if a == b || b == c || c == a {
                continue;
            }
            for e in [(a, b), (b, c), (c, a)] {
                *edges.entry(e).or_insert(0) += 1;
            }
        }
        // Report the first offending edge by mesh order, so the message
        // does not depend on hashing.
        let mut worst: Option<((u32, u32), OpenMesh)> = None;
        for (&(a, b), &n) in &edges {
            let problem = if n > 1 {
                Some(OpenMesh::Winding(at[a as usize], at[b as usize]))
            } else if edges.get(&(b, a)).copied().unwrap_or(0) != 1 {
                Some(OpenMesh::Boundary(at[a as usize], at[b as usize]))
            } else {
                None
            };
            if let Some(p) = problem {
                if worst.as_ref().is_none_or(|(e, _)| (a, b) < *e) {
                    worst = Some(((a, b), p));
                }
            }
        }
        if let Some((_, p)) = worst {
            return Err(p);
        }
        let triangles: Vec<Placed> = place_mesh(DMat4::IDENTITY, &mesh).collect();
        if triangles.is_empty() {
            return Err(OpenMesh::Empty);
        }
        let volume = mesh.signed_volume();
        if volume == 0.0 {
            return Err(OpenMesh::NoVolume);
        }
        if volume < 0.0 || volume.is_nan() {
            return Err(OpenMesh::InsideOut);
        }
        Ok(MeshLeaf::from_triangles(mesh, triangles))
    }

    fn from_triangles(mesh: Mesh, triangles: Vec<Placed>) -> MeshLeaf {
        let (lo, hi) = triangles
            .iter()
            .flat_map(|t| t.v)
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p), hi.max(p))
            });
        MeshLeaf {
            mesh,
            triangles,
            lo,
            hi,
        }
    }

    /// The leaf with its triangles placed by `m` (as a plain mesh object
    /// under the same matrix would be).
    pub fn placed(&self, m: DMat4) -> MeshLeaf {
        let triangles = place_mesh(m, &self.mesh).collect();
        MeshLeaf::from_triangles(self.mesh.clone(), triangles)
    }

    /// The spans of `ray` inside the solid, in order, with the shading
    /// normal (interpolated, as a plain mesh's hit) and the face normal at
    /// each end: `(span, face0, face1)`.
    pub fn spans(&self, ray: &Ray) -> Vec<(Span, DVec3, DVec3)> {
        let s = Sheared::new(ray);
        let mut crossings: Vec<(f64, bool, DVec3, DVec3)> = Vec::new();
        for p in &self.triangles {
            let Some((t, w)) = s.hit(p.v, f64::NEG_INFINITY, f64::INFINITY) else {
                continue;
            };
            let n = p.n[0] * w[0] + p.n[1] * w[1] + p.n[2] * w[2];
            let entering = p.face.dot(ray.dir) < 0.0;
            crossings.push((t, entering, n.try_normalize().unwrap_or(p.face), p.face));
        }
        // Stable: mesh order among crossings at the same t.
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut out = Vec::new();
        let mut winding = 0i64;
        let mut open: Option<(f64, DVec3, DVec3)> = None;
        let mut k = 0;
        while k < crossings.len() {
            let t = crossings[k].0;
            let end = k + crossings[k..].iter().take_while(|c| c.0 == t).count();
            let group = &crossings[k..end];
            let net: i64 = group.iter().map(|c| if c.1 { 1 } else { -1 }).sum();
            let before = winding > 0;
            // Never below outside: a stray leaving crossing (a ray in a
            // face's plane) cannot make the outside "more outside".
            winding = (winding + net).max(0);
            let after = winding > 0;
            if !before && after {
                let c = group.iter().find(|c| c.1).unwrap_or(&group[0]);
                open = Some((t, c.2, c.3));
            } else if before && !after {
                let c = group.iter().find(|c| !c.1).unwrap_or(&group[0]);
                if let Some((t0, n0, f0)) = open.take() {
                    out.push((Span::new(t0, n0, t, c.2), f0, c.3));
                }
            }
            k = end;
        }
        // A span still open (only a ray in a face's plane leaves one) is
        // dropped rather than run to infinity.
        out
    }

    /// Whether `p` lies in the solid: the winding count of the crossings
    /// along a fixed ray from `p`.
    pub fn contains(&self, p: DVec3) -> bool {
        if p.cmplt(self.lo).any() || p.cmpgt(self.hi).any() {
            return false;
        }
        let ray = Ray {
            origin: p,
            dir: INSIDE_RAY,
        };
        let s = Sheared::new(&ray);
        let mut leaving = 0i64;
        for t in &self.triangles {
            if s.hit(t.v, 0.0, f64::INFINITY).is_some() {
                leaving += if t.face.dot(INSIDE_RAY) > 0.0 { 1 } else { -1 };
            }
        }
        leaving > 0
    }

    /// The most spans a ray can have: half the triangles a line can cross,
    /// 1 for a convex mesh (every triangle's plane has the whole mesh
    /// behind it, to a rounding tolerance).
    pub fn max_spans(&self) -> usize {
        // Quadratic: past a few thousand triangles the mesh counts as
        // non-convex without looking.
        let small = self.triangles.len() <= 4096;
        let convex = small
            && self.triangles.iter().all(|t| {
                let d0 = t.face.dot(t.v[0]);
                // A tolerance of the mesh's own size: flat faces split in two
                // triangles are coplanar up to rounding.
                let eps = 1e-9 * (self.hi - self.lo).max_element().max(1e-300);
                self.triangles
                    .iter()
                    .flat_map(|u| u.v)
                    .all(|v| t.face.dot(v) - d0 <= eps)
            });
        if convex {
            1
        } else {
            self.triangles.len() / 2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh;

    fn cube() -> MeshLeaf {
        MeshLeaf::new(mesh::cuboid(DVec3::splat(2.0)).unwrap()).unwrap()
    }

    #[test]
    fn generated_closed_meshes_are_accepted() {
        for m in [
            mesh::cuboid(DVec3::new(1.0, 2.0, 3.0)).unwrap(),
            mesh::sphere(1.0, 12, 6).unwrap(),
            mesh::torus(1.0, 0.3, 12, 8).unwrap(),
        ] {
            MeshLeaf::new(m).unwrap();
        }
    }

    #[test]
    fn open_flipped_and_inside_out_meshes_are_refused() {
        let mut open = mesh::cuboid(DVec3::ONE).unwrap();
        open.triangles.pop();
        assert!(matches!(MeshLeaf::new(open), Err(OpenMesh::Boundary(..))));
        let mut flipped = mesh::cuboid(DVec3::ONE).unwrap();
        flipped.triangles[0].positions.swap(1, 2);
        assert!(matches!(
            MeshLeaf::new(flipped),
            Err(OpenMesh::Winding(..) | OpenMesh::Boundary(..))
        ));
        let mut inverted = mesh::cuboid(DVec3::ONE).unwrap();
        for t in &mut inverted.triangles {
            t.positions.swap(1, 2);
        }
        assert_eq!(MeshLeaf::new(inverted), Err(OpenMesh::InsideOut));
        assert_eq!(MeshLeaf::new(Mesh::default()), Err(OpenMesh::Empty));
        // A sheet: one triangle and its back face close every edge.
        let mut sheet = mesh::cuboid(DVec3::ONE).unwrap();
        let front = sheet.triangles[0];
        let mut back = front;
        back.positions.swap(1, 2);
        back.normals.swap(1, 2);
        sheet.triangles = vec![front, back];
        assert_eq!(MeshLeaf::new(sheet), Err(OpenMesh::NoVolume));
    }

    /// Rays through the cube's corners, along its edges and across its
    /// faces' diagonals (where the watertight test's tie rule decides)
    /// give exactly the box's interval, or nothing where they only touch.
    #[test]
    fn rays_through_corners_and_edges_open_no_spurious_interval() {
        let c = cube();
        let box_spans = |r: &Ray| crate::ray::shape::Primitive::Box.spans(r);
        let mut points = Vec::new();
        for x in [-1.0, 0.0, 1.0] {
            for y in [-1.0, 0.0, 1.0] {
                for z in [-1.0, 0.0, 1.0] {
                    points.push(DVec3::new(x, y, z));
                }
            }
        }
        let origins = [
            DVec3::new(0.3, 0.2, -5.0),
            DVec3::new(-4.0, 3.0, 2.5),
            DVec3::new(5.0, 5.0, 5.0),
            DVec3::new(0.0, 0.0, -7.0),
            DVec3::new(1.0, 1.0, -6.0),
            DVec3::new(-3.0, 1.0, -1.0),
        ];
        let mut checked = 0;
        for &o in &origins {
            for &target in &points {
                let ray = Ray {
                    origin: o,
                    dir: target - o,
                };
                let got = c.spans(&ray);
                assert!(got.len() <= 1, "{o} -> {target}: {got:?}");
                for (s, _, _) in &got {
                    assert!(s.t0 < s.t1 && s.t0.is_finite() && s.t1.is_finite());
                }
                let exact = box_spans(&ray);
                match (got.first(), exact.first()) {
                    (Some((g, ..)), Some(e)) => {
                        assert!(
                            (g.t0 - e.t0).abs() < 1e-12 && (g.t1 - e.t1).abs() < 1e-12,
                            "{o} -> {target}: {g:?} vs {e:?}"
                        );
                        checked += 1;
                    }
                    // Only a ray that touches the box (its span has no
                    // interior, or it runs along a face) may differ.
                    (Some((g, ..)), None) => {
                        let mid = ray.at(0.5 * (g.t0 + g.t1));
                        assert!(
                            mid.abs().max_element() >= 1.0 - 1e-12,
                            "{o} -> {target}: {g:?} through the inside"
                        );
                    }
                    (None, Some(e)) => {
                        let mid = ray.at(0.5 * (e.t0 + e.t1));
                        assert!(
                            mid.abs().max_element() >= 1.0 - 1e-12,
                            "{o} -> {target}: missed {e:?}"
                        );
                    }
                    (None, None) => {}
                }
            }
        }
        assert!(checked > 100, "{checked}");
        // Along the cube's edges and in its faces' planes: never an
        // unbounded or inside-out span.
        for (o, d) in [
            (DVec3::new(1.0, 1.0, -5.0), DVec3::Z),
            (DVec3::new(-1.0, 1.0, -5.0), DVec3::Z),
            (DVec3::new(0.2, 1.0, -5.0), DVec3::Z),
            (DVec3::new(-5.0, -1.0, -1.0), DVec3::X),
            (DVec3::new(-5.0, -5.0, 1.0), DVec3::new(1.0, 1.0, 0.0)),
        ] {
            for (s, ..) in c.spans(&Ray { origin: o, dir: d }) {
                assert!(s.t0.is_finite() && s.t1.is_finite() && s.t0 < s.t1);
            }
        }
    }

    #[test]
    fn the_inside_test_agrees_with_the_spans_and_the_sphere() {
        let ball = MeshLeaf::new(mesh::sphere(1.0, 24, 12).unwrap()).unwrap();
        let mut inside = 0;
        for i in 0..20 {
            for j in 0..20 {
                for k in 0..20 {
                    let p =
                        (DVec3::new(i as f64, j as f64, k as f64) + 0.5) / 10.0 - DVec3::splat(1.0);
                    let r = p.length();
                    let got = ball.contains(p);
                    // The tessellation lies within 1 - cos(pi / 12) of the sphere.
                    if r < 0.96 {
                        assert!(got, "{p}");
                    } else if r > 1.0 {
                        assert!(!got, "{p}");
                    }
                    inside += usize::from(got);
                }
            }
        }
        assert!(inside > 3000);
        let c = cube();
        assert!(c.contains(DVec3::new(0.99, -0.99, 0.5)));
        assert!(!c.contains(DVec3::new(1.01, 0.0, 0.0)));
        assert_eq!(c.max_spans(), 1);
        let torus = MeshLeaf::new(mesh::torus(1.0, 0.3, 12, 8).unwrap()).unwrap();
        assert!(torus.max_spans() > 1);
        assert!(!torus.contains(DVec3::ZERO));
        assert!(torus.contains(DVec3::new(1.0, 0.0, 0.0)));
    }
}
