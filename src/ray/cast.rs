//! Primary rays from a scene's camera, and a brute-force host ray cast of
//! its meshes: the f64 reference a GPU ray caster is checked against.
//!
//! A pixel's ray is the inverse of the rasterizers' mapping: its centre
//! through the viewport back to normalised device coordinates, then the
//! points on the front (z = 1, reversed Z) and back (z = 0) clip planes
//! through the inverse of the camera's projection. So every camera kind,
//! oblique parallel projections included, casts exactly the rays whose
//! points the rasterizers project onto that pixel, and `t` in [0, 1] spans
//! the view volume. Positions are relative to the camera's origin, as in
//! the geometry stage.

use glam::{DMat4, DVec3, DVec4};

use super::triangle::Sheared;
use super::Ray;
use crate::scene::space::Scene3D;

/// No hit.
pub const MISS: u32 = u32::MAX;

/// The ray through framebuffer point (x, y) (pixels, y down).
pub fn primary(scene: &Scene3D, inverse: &DMat4, x: f64, y: f64) -> Ray {
    let vp = scene.viewport;
    let ndc_x = (x - vp.x) / vp.width * 2.0 - 1.0;
    let ndc_y = 1.0 - (y - vp.y) / vp.height * 2.0;
    let unproject = |z: f64| {
        let p = *inverse * DVec4::new(ndc_x, ndc_y, z, 1.0);
        p.truncate() / p.w
    };
    let near = unproject(1.0);
    let far = unproject(0.0);
    Ray {
        origin: near,
        dir: far - near,
    }
}

/// What the host ray cast saw at each pixel centre, row-major.
pub struct Traced {
    pub width: u32,
    pub height: u32,
    /// The scene material of the nearest hit, or [`MISS`].
    pub material: Vec<u32>,
    /// Its parameter along the ray (0 at the front plane, 1 at the back).
    pub t: Vec<f64>,
}

/// Casts one ray per pixel centre against every triangle of every object
/// (watertight test, no acceleration structure): the nearest hit inside
/// the view volume, the earlier triangle on an exact tie.
pub fn cast_meshes(scene: &Scene3D) -> Traced {
    let inverse = scene.camera.clip_from_relative().inverse();
    let mut triangles: Vec<([DVec3; 3], u32)> = Vec::new();
    for object in &scene.objects {
        let m = scene.camera.relative_from(&object.transform);
        let mesh = &object.mesh;
        for t in &mesh.triangles {
            let v = t
                .positions
                .map(|i| m.transform_point3(mesh.positions[i as usize]));
            triangles.push((v, object.material_of(t.material)));
        }
    }
    let n = (scene.width * scene.height) as usize;
    let mut material = vec![MISS; n];
    let mut depth = vec![f64::INFINITY; n];
    for y in 0..scene.height {
        for x in 0..scene.width {
            let ray = primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
            let s = Sheared::new(&ray);
            let i = (y * scene.width + x) as usize;
            for (v, m) in &triangles {
                // Only the view volume, as the rasterizers clip it.
                if let Some((t, _)) = s.hit(*v, 0.0, depth[i].min(1.0)) {
                    depth[i] = t;
                    material[i] = *m;
                }
            }
        }
    }
    Traced {
        width: scene.width,
        height: scene.height,
        material,
        t: depth,
    }
}
