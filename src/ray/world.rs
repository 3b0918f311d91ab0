//! A scene as the ray casters see it: every object's triangles and exact
//! solids, camera-relative, and the first hit along a ray.
//!
//! Objects with an exact form (`shape` in the scene file) are intersected
//! as their CSG tree; every other object as its triangles with the
//! watertight test. One tie rule for everything: the smallest parameter,
//! then the earlier object, then the earlier triangle.

use glam::{DMat4, DVec3};

use super::csg::Csg;
use super::partition::{KdTree, Split, Triangles, Work};
use super::triangle::Sheared;
use super::Ray;
use crate::scene::mesh::Mesh;
use crate::scene::space::{Object, Scene3D};

/// The first surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    /// Camera-relative position.
    pub point: DVec3,
    /// Unit shading normal (interpolated for meshes, exact for solids).
    pub normal: DVec3,
    /// Unit geometric normal.
    pub face: DVec3,
    /// Scene material.
    pub material: u32,
    pub object: u32,
}

/// A mesh triangle placed camera-relative, as every ray caster sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    pub v: [DVec3; 3],
    /// Unit vertex normals (zero where the mesh's is zero).
    pub n: [DVec3; 3],
    /// Unit geometric normal, by the winding.
    pub face: DVec3,
    /// Scene material.
    pub material: u32,
}

/// `object`'s triangles placed camera-relative, in mesh order, without the
/// degenerate ones (zero or non-finite area once placed), which the
/// geometry stage drops too: the watertight test would otherwise see a
/// point or a segment as a triangle that every ray through its line hits.
pub fn placed_triangles<'a>(
    scene: &Scene3D,
    object: &'a Object,
) -> impl Iterator<Item = Placed> + 'a {
    let m = scene.camera.relative_from(&object.transform);
    place_mesh(m, &object.mesh).map(move |mut p| {
        p.material = object.material_of(p.material);
        p
    })
}

/// `mesh`'s triangles placed by `m` as [`placed_triangles`] places an
/// object's (degenerate ones dropped), with the mesh's own material
/// indices: one placement for plain meshes and CSG mesh leaves, so both
/// see bit-identical vertices.
pub fn place_mesh(m: DMat4, mesh: &Mesh) -> impl Iterator<Item = Placed> + '_ {
    let normal = glam::DMat3::from_mat4(m.inverse()).transpose();
    mesh.triangles.iter().filter_map(move |t| {
        let v = t
            .positions
            .map(|i| m.transform_point3(mesh.positions[i as usize]));
        let cross = (v[1] - v[0]).cross(v[2] - v[0]);
        let len = cross.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        Some(Placed {
            v,
            n: t.normals
                .map(|i| (normal * mesh.normals[i as usize]).normalize_or_zero()),
            face: cross / len,
            material: t.material,
        })
    })
}

struct Triangle {
    placed: Placed,
    object: u32,
}

struct Solid {
    /// Placed camera-relative.
    csg: Csg,
    material: u32,
    object: u32,
}

/// The scene's surfaces, camera-relative (as the geometry stage's).
pub struct World {
    triangles: Vec<Triangle>,
    /// The triangles' vertices and a kd-tree (SAH) over them, past
    /// [`INDEXED`] triangles: it returns brute force's first hit, ties
    /// included (`ray::partition`), so the image does not depend on it.
    index: Option<(Triangles, KdTree)>,
    solids: Vec<Solid>,
}

/// Triangles from which the host cast indexes a scene.
pub const INDEXED: usize = 256;

impl World {
    pub fn new(scene: &Scene3D) -> World {
        let mut triangles = Vec::new();
        let mut solids = Vec::new();
        for (k, object) in scene.objects.iter().enumerate() {
            let m = scene.camera.relative_from(&object.transform);
            if let Some(exact) = &object.exact {
                solids.push(Solid {
                    csg: exact.solid.placed(m),
                    material: object.material,
                    object: k as u32,
                });
                continue;
            }
            triangles.extend(placed_triangles(scene, object).map(|placed| Triangle {
                placed,
                object: k as u32,
            }));
        }
        let index = (triangles.len() > INDEXED).then(|| {
            let tris = Triangles {
                v: triangles.iter().map(|t| t.placed.v).collect(),
            };
            let tree = KdTree::build(&tris, Split::Sah);
            (tris, tree)
        });
        World {
            triangles,
            index,
            solids,
        }
    }

    /// The first hit with `t_min < t <= t_max`.
    pub fn first_hit(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let s = Sheared::new(ray);
        let mut t_best = t_max;
        let indexed = self.index.as_ref().and_then(|(tris, tree)| {
            // Inclusive of t_max, as the loop below.
            let mut work = Work::default();
            tree.first_hit_between(tris, ray, t_min, t_max.next_up(), &mut work)
        });
        // The indexed winner alone, or every triangle.
        let candidates: &[Triangle] = match (&self.index, indexed) {
            (None, _) => &self.triangles,
            (Some(_), Some((_, i))) => std::slice::from_ref(&self.triangles[i as usize]),
            (Some(_), None) => &[],
        };
        for tri in candidates {
            // Strictly nearer only: the earlier triangle keeps a tie.
            let p = &tri.placed;
            let Some((t, w)) = s.hit(p.v, t_min, t_best.next_up()) else {
                continue;
            };
            if best.is_some() && t >= t_best {
                continue;
            }
            let face = p.face;
            let n = p.n[0] * w[0] + p.n[1] * w[1] + p.n[2] * w[2];
            best = Some(Hit {
                t,
                point: ray.at(t),
                normal: n.try_normalize().unwrap_or(face),
                face,
                material: p.material,
                object: tri.object,
            });
            t_best = t;
        }
        for solid in &self.solids {
            let intervals = solid.csg.intervals(ray);
            let Some((t, n, face)) = super::csg::first_crossing(&intervals, t_min) else {
                continue;
            };
            let nearer = match &best {
                None => t <= t_max,
                Some(b) => t < b.t || (t == b.t && solid.object < b.object),
            };
            if nearer {
                best = Some(Hit {
                    t,
                    point: ray.at(t),
                    normal: n,
                    face,
                    material: solid.material,
                    object: solid.object,
                });
            }
        }
        best
    }
}
