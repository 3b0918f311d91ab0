//! Transparency: how a pixel's transparent layers combine, the same rule for
//! the CPU oracle (f64) and both GPU paths (f32).
//!
//! A transparent surface with shading I1 in front of I2 (what lies behind
//! it, recursively, ending at the nearest opaque surface or the background)
//! shows
//!
//! - interpolated: I = (1 - Kt) I1 + Kt I2,
//! - filtered: I = I1 + Kt Ot I2.
//!
//! Both are `I = e I1 + t I2` with per-material factors (e, t), so the
//! layers, sorted front to back, fold into an accumulator and a
//! transmittance: `acc += T e clamp(I1)`, `T *= t`, and the pixel is
//! `clamp(acc + T I_opaque)`. Each layer's I1 is clamped to [0, 1] as an
//! opaque surface's colour is. Only fragments strictly nearer than the
//! pixel's opaque surface count (the graphics path's GREATER depth test);
//! among transparent fragments the order is by depth, then by triangle
//! index, so it never depends on the GPU's scheduling. Triangle indices
//! follow the scene's object order, so only exactly coplanar transparent
//! surfaces of different objects would swap if the objects were shuffled.
//!
//! The geometry stage's triangles are stably partitioned ([`partition`]):
//! opaque first, transparent after, so every strategy draws
//! `triangles[..split]` as before and the transparent suffix is peeled.

use glam::DVec3;

use crate::geom::stage::ScreenTriangle;
use crate::scene::space::{Scene3D, TransparencyForm};

/// Layers resolved per pixel unless the scene says otherwise.
pub const DEFAULT_LAYERS: u32 = 8;
/// Most layers a scene may ask for (each is a pass over its transparent
/// triangles).
pub const MAX_LAYERS: u32 = 64;

/// The (e, t) factors of material `m`: opaque is (1, 0).
pub fn factors(scene: &Scene3D, m: u32) -> (DVec3, DVec3) {
    match scene.materials[m as usize].transmission {
        None => (DVec3::ONE, DVec3::ZERO),
        Some(t) => match t.form {
            TransparencyForm::Interpolated => (DVec3::splat(1.0 - t.kt), DVec3::splat(t.kt)),
            TransparencyForm::Filtered => (DVec3::ONE, t.kt * t.ot),
        },
    }
}

pub fn is_transparent(scene: &Scene3D, m: u32) -> bool {
    scene.materials[m as usize].transmission.is_some()
}

/// Moves the transparent triangles after the opaque ones, each group in
/// its original order, and returns where they start.
pub fn partition(scene: &Scene3D, triangles: &mut Vec<ScreenTriangle>) -> usize {
    let (opaque, transparent): (Vec<_>, Vec<_>) = std::mem::take(triangles)
        .into_iter()
        .partition(|t| !is_transparent(scene, t.material));
    let split = opaque.len();
    *triangles = opaque;
    triangles.extend(transparent);
    split
}

/// Where the transparent suffix of partitioned `triangles` starts (their
/// length when there is none).
pub fn split(scene: &Scene3D, triangles: &[ScreenTriangle]) -> usize {
    triangles.partition_point(|t| !is_transparent(scene, t.material))
}

/// Whether `triangles` are partitioned (every transparent one after every
/// opaque one).
pub fn is_partitioned(scene: &Scene3D, triangles: &[ScreenTriangle]) -> bool {
    let s = split(scene, triangles);
    triangles[s..]
        .iter()
        .all(|t| is_transparent(scene, t.material))
}

/// Folds front-to-back layers `(I1, material)` over `back` in f64.
pub fn composite(
    scene: &Scene3D,
    layers: impl IntoIterator<Item = (DVec3, u32)>,
    back: DVec3,
) -> DVec3 {
    let mut acc = DVec3::ZERO;
    let mut through = DVec3::ONE;
    for (i1, m) in layers {
        let (e, t) = factors(scene, m);
        acc += through * e * i1.clamp(DVec3::ZERO, DVec3::ONE);
        through *= t;
    }
    acc + through * back
}

/// Per material, as the shaders read it (`transparency.glsl`): e (w: 1 for
/// a transparent material), then t.
pub fn pack(scene: &Scene3D) -> Vec<[f32; 8]> {
    (0..scene.materials.len() as u32)
        .map(|m| {
            let (e, t) = factors(scene, m);
            let on = if is_transparent(scene, m) { 1.0 } else { 0.0 };
            [
                e.x as f32, e.y as f32, e.z as f32, on, t.x as f32, t.y as f32, t.z as f32, 0.0,
            ]
        })
        .collect()
}
