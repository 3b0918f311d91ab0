//! The host ray caster's image: one primary ray per pixel centre through
//! [`super::world::World`], lit by the f64 lighting model at the hit, with the ray-traced
//! effects of [`super::trace`] (mirrors, refraction, shadow rays) where the
//! scene's materials and lights ask for them. This is the oracle
//! of the exact shapes (spheres, tori, CSG trees), which the rasterizers
//! only draw tessellated.
//!
//! Rays shade every hit per pixel with the hit's normal (exact for solids,
//! interpolated for meshes) whatever the scene's shading model: there are
//! no vertices of an exact surface to light Gouraud-style.

use glam::DVec3;
use image::RgbaImage;

use super::cast::{primary, MISS};
use super::trace::Tracer;
use super::world::Hit;
use crate::raster::cpu::explain::LIGHTING_MARGIN;
use crate::raster::cpu::mesh::quantise;
use crate::scene::space::Scene3D;
use crate::shade::model::discontinuity_distance_relative;

/// What each pixel's ray hit, and the image.
pub struct Cast {
    pub image: RgbaImage,
    /// The hit object's index, or [`MISS`].
    pub object: Vec<u32>,
    /// The hit's parameter (0 at the front clip plane, 1 at the back), or
    /// infinity.
    pub t: Vec<f64>,
    /// Whether the hit's lighting lies within [`LIGHTING_MARGIN`] of a
    /// discontinuity (a terminator, a spot cone's edge, the two-sided
    /// normal's flip), where the device's f32 lighting may fall on the
    /// other side.
    pub lighting_edge: Vec<bool>,
}

/// Traces one ray per pixel centre, inside the view volume, and calls
/// `out(x, y, hit, colour)` for every pixel whose ray hits (colour in
/// linear f64, unclamped): the one loop behind [`render`] and the CPU
/// oracle's image of a scene only the tracer draws.
pub fn trace_pixels(scene: &Scene3D, mut out: impl FnMut(u32, u32, &Hit, DVec3)) {
    let tracer = Tracer::new(scene);
    let inverse = scene.camera.clip_from_relative().inverse();
    for y in 0..scene.height {
        for x in 0..scene.width {
            let ray = primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
            if let Some((hit, c)) = tracer.primary(ray) {
                out(x, y, &hit, c);
            }
        }
    }
}

/// Casts and shades one ray per pixel centre, inside the view volume.
pub fn render(scene: &Scene3D) -> Cast {
    let (w, h) = (scene.width, scene.height);
    let mut image = RgbaImage::from_pixel(w, h, image::Rgba(scene.background));
    let mut object = vec![MISS; (w * h) as usize];
    let mut t = vec![f64::INFINITY; (w * h) as usize];
    let mut lighting_edge = vec![false; (w * h) as usize];
    trace_pixels(scene, |x, y, hit, c| {
        let i = (y * w + x) as usize;
        object[i] = hit.object;
        t[i] = hit.t;
        lighting_edge[i] =
            discontinuity_distance_relative(scene, hit.point, hit.normal, hit.face, hit.material)
                < LIGHTING_MARGIN;
        image.put_pixel(x, y, quantise(c));
    });
    Cast {
        image,
        object,
        t,
        lighting_edge,
    }
}
