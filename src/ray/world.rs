//! A scene as the ray casters see it: every object's triangles and exact
//! solids, camera-relative, and the first hit along a ray.
//!
//! Objects with an exact form (`shape` in the scene file) are intersected
//! as their CSG tree; every other object as its triangles with the
//! watertight test. One tie rule for everything: the smallest parameter,
//! then the earlier object, then the earlier triangle.

use glam::DVec3;

use super::csg::Csg;
use super::triangle::Sheared;
use super::{first_crossing, Ray};
use crate::scene::space::Scene3D;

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

struct Triangle {
    v: [DVec3; 3],
    n: [DVec3; 3],
    material: u32,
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
    solids: Vec<Solid>,
}

impl World {
    pub fn new(scene: &Scene3D) -> World {
        let mut triangles = Vec::new();
        let mut solids = Vec::new();
        for (k, object) in scene.objects.iter().enumerate() {
            let m = scene.camera.relative_from(&object.transform);
            if let Some(exact) = &object.exact {
                solids.push(Solid {
                    csg: Csg::transformed(m, exact.solid.clone()),
                    material: object.material,
                    object: k as u32,
                });
                continue;
            }
            let normal = glam::DMat3::from_mat4(m.inverse()).transpose();
            let mesh = &object.mesh;
            for t in &mesh.triangles {
                let v = t
                    .positions
                    .map(|i| m.transform_point3(mesh.positions[i as usize]));
                let n = t
                    .normals
                    .map(|i| (normal * mesh.normals[i as usize]).normalize_or_zero());
                triangles.push(Triangle {
                    v,
                    n,
                    material: object.material_of(t.material),
                    object: k as u32,
                });
            }
        }
        World { triangles, solids }
    }

    /// The first hit with `t_min < t <= t_max`.
    pub fn first_hit(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let s = Sheared::new(ray);
        let mut t_best = t_max;
        for tri in &self.triangles {
            // Strictly nearer only: the earlier triangle keeps a tie.
            let Some((t, w)) = s.hit(tri.v, t_min, t_best.next_up()) else {
                continue;
            };
            if best.is_some() && t >= t_best {
                continue;
            }
            let face = (tri.v[1] - tri.v[0])
                .cross(tri.v[2] - tri.v[0])
                .normalize_or_zero();
            let n = tri.n[0] * w[0] + tri.n[1] * w[1] + tri.n[2] * w[2];
            best = Some(Hit {
                t,
                point: ray.at(t),
                normal: n.try_normalize().unwrap_or(face),
                face,
                material: tri.material,
                object: tri.object,
            });
            t_best = t;
        }
        for solid in &self.solids {
            let spans: Vec<_> = solid.csg.intervals(ray).iter().map(|i| i.span).collect();
            let Some((t, n)) = first_crossing(&spans, t_min) else {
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
                    face: n,
                    material: solid.material,
                    object: solid.object,
                });
            }
        }
        best
    }
}
