//! The oracle's shadows: an f64 ray from each shaded point to each light,
//! and the comparison of a GPU path's shadow state against it.
//!
//! A shadow map decides a point by the caster seen at the centre of the
//! texel its light-space position falls in (or, with PCF K, at the
//! centres of the K x K texels around it), where the ray decides it at the
//! point itself. The two can differ only where the shadow's edge passes
//! between the point and those texel centres, i.e. within h = 1/2 + (K-1)/2
//! texels (max norm, in map space) of the point's map position: more
//! exactly, where the oracle's state at the receiver under one of the tap
//! texel centres the map consults differs from its state at the point,
//! allowing for the rasterizer's snapping (1/256 texel) and the f32
//! light-space transform by `EDGE_SLACK` (either floor of the position,
//! and the centres moved by it). Where what shadows a point lies within the
//! bias of it (at a caster's contact with its receiver), the map lets the
//! light through by design: that is the contact band, as wide as the
//! bias. [`in_band`] decides both: it casts the oracle's rays from the
//! receiver's plane under every tap centre (and the centres moved by the
//! slack) and says whether any disagrees with the point's own state or is
//! blocked within the bias. Nothing else is tolerated: outside the band a
//! GPU path must agree with the ray at every pixel.

use glam::DVec3;
use image::RgbaImage;

use super::view::{all_faces, Face};
use crate::geom::stage;
use crate::raster::cpu::mesh::{visibility, weights};
use crate::ray::optics::offset_origin;
use crate::ray::partition::{KdTree, Split, Triangles, Work};
use crate::ray::Ray;
use crate::scene::space::{LightKind, Scene3D};

/// Texels added to the band's half-width for snapping and f32 rounding of
/// the light-space position (measured differences are below 1/1000).
pub const EDGE_SLACK: f64 = 1.0 / 64.0;

/// Every triangle of the scene, relative to the camera's origin, in a
/// kd-tree for shadow rays.
pub struct Rays {
    tris: Triangles,
    tree: KdTree,
}

impl Rays {
    pub fn new(scene: &Scene3D) -> Rays {
        let mut v = Vec::new();
        for o in &scene.objects {
            let m = scene.camera.relative_from(&o.transform);
            for t in &o.mesh.triangles {
                v.push(
                    t.positions
                        .map(|i| m.transform_point3(o.mesh.positions[i as usize])),
                );
            }
        }
        let tris = Triangles { v };
        let tree = KdTree::build(&tris, Split::Sah);
        Rays { tris, tree }
    }

    /// Whether light `i` reaches point `p` (relative to the camera's
    /// origin) on a surface with unit face normal `face`: nothing lies
    /// between them. The ray leaves from `p` moved off the surface
    /// (`offset_origin`).
    pub fn lit(&self, scene: &Scene3D, i: usize, p: DVec3, face: DVec3) -> bool {
        self.blocker(scene, i, p, face).is_none()
    }

    /// How far from `p` the nearest thing between it and light `i` lies,
    /// if anything does (arguments as for [`Rays::lit`]).
    pub fn blocker(&self, scene: &Scene3D, i: usize, p: DVec3, face: DVec3) -> Option<f64> {
        let origin = scene.camera.origin;
        let (dir, t_max) = match scene.lights[i].kind {
            LightKind::Directional { direction } => (-direction, f64::MAX),
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                ((position - origin) - p, 1.0)
            }
        };
        let start = offset_origin(p, face, dir);
        let ray = Ray { origin: start, dir };
        self.tree
            .first_hit(&self.tris, &ray, t_max, &mut Work::default())
            .map(|(t, _)| (ray.at(t) - p).length())
    }
}

/// The face of `faces` that holds world point `w` (the cube face of its
/// major axis from the light, as `shadow.glsl` picks it).
pub fn face_for<'a>(
    scene: &Scene3D,
    light: usize,
    faces: &'a [Face],
    w: DVec3,
) -> Option<&'a Face> {
    match faces.len() {
        0 => None,
        6 => {
            let pos = match scene.lights[light].kind {
                LightKind::Point { position } | LightKind::Spot { position, .. } => position,
                LightKind::Directional { .. } => return faces.first(),
            };
            let r = w - pos;
            let m = r.abs();
            let axis = if m.x >= m.y && m.x >= m.z {
                0
            } else if m.y >= m.z {
                1
            } else {
                2
            };
            faces.get(2 * axis + usize::from(r[axis] < 0.0))
        }
        _ => faces.first(),
    }
}

/// The bias `shadow.glsl` applies at world point `w` (face normal `face`)
/// in `f`, in distance units: the footprint there times (constant + slope
/// x tan(angle between the normal and the light) x (1 + (K-1)/2)).
pub fn bias_at(scene: &Scene3D, light: usize, f: &Face, w: DVec3, face: DVec3) -> f64 {
    let s = scene.lights[light].shadow.unwrap_or_default();
    let l = match scene.lights[light].kind {
        LightKind::Directional { direction } => -direction,
        LightKind::Point { position } | LightKind::Spot { position, .. } => {
            (position - w).normalize_or_zero()
        }
    };
    let c = face.dot(l).abs();
    let slope = if c > 0.0 {
        ((1.0 - c * c).max(0.0).sqrt() / c).min(MAX_SLOPE)
    } else {
        MAX_SLOPE
    };
    let k = f64::from(s.pcf);
    f.footprint(f.distance(w)) * (s.bias + s.slope_bias * slope * (1.0 + 0.5 * (k - 1.0)))
}

/// `SHADOW_MAX_SLOPE` of `shadow.glsl`.
pub const MAX_SLOPE: f64 = 16.0;

/// Whether the oracle's state for light `light` at point `p` (relative)
/// on the plane with unit normal `face` may differ from a map's (module
/// docs): the state changes within the band around its map position, or
/// what shadows it lies within the bias of it (where the bias lets the
/// light through: the contact band).
pub fn in_band(
    scene: &Scene3D,
    rays: &Rays,
    light: usize,
    faces: &[Face],
    p: DVec3,
    face: DVec3,
) -> bool {
    let origin = scene.camera.origin;
    let w = p + origin;
    let Some(f) = face_for(scene, light, faces, w) else {
        return false;
    };
    let Some((mx, my, _)) = f.project(w) else {
        return false;
    };
    let k = scene.lights[light].shadow.map_or(1, |s| s.pcf);
    let bias = bias_at(scene, light, f, w, face) * (1.0 + 1e-3);
    let contact = |x: DVec3| {
        rays.blocker(scene, light, x, face)
            .is_some_and(|d| d <= bias)
    };
    if contact(p) {
        return true;
    }
    let own = rays.lit(scene, light, p, face);
    // The receiver's point under map position (qx, qy): on its plane.
    let on_plane = |qx: f64, qy: f64| -> Option<DVec3> {
        let a = f.unproject(qx, qy, 1.0);
        let b = f.unproject(qx, qy, 0.0);
        let den = face.dot(b - a);
        (den.abs() > 1e-300).then(|| a + (b - a) * (face.dot(w - a) / den) - origin)
    };
    // The first tap texel on each axis, as `shadow.glsl` floors it, for
    // either rounding of the map position within EDGE_SLACK.
    let firsts = |m: f64| {
        let lo = (m - 0.5 * f64::from(k - 1) - EDGE_SLACK).floor();
        let hi = (m - 0.5 * f64::from(k - 1) + EDGE_SLACK).floor();
        (lo as i64)..=(hi as i64)
    };
    let size = i64::from(f.size);
    for ty in firsts(my) {
        for tx in firsts(mx) {
            for j in 0..i64::from(k) {
                for i in 0..i64::from(k) {
                    let (cx, cy) = (tx + i, ty + j);
                    if cx < 0 || cy < 0 || cx >= size || cy >= size {
                        // Off the map: the tap counts as lit.
                        if !own {
                            return true;
                        }
                        continue;
                    }
                    let (cx, cy) = (cx as f64 + 0.5, cy as f64 + 0.5);
                    for (dx, dy) in [
                        (0.0, 0.0),
                        (-1.0, -1.0),
                        (1.0, -1.0),
                        (-1.0, 1.0),
                        (1.0, 1.0),
                    ] {
                        let Some(x) = on_plane(cx + dx * EDGE_SLACK, cy + dy * EDGE_SLACK) else {
                            return true;
                        };
                        if rays.lit(scene, light, x, face) != own || contact(x) {
                            return true;
                        }
                    }
                }
            }
        }
    }
    false
}

/// Per pixel, whether a light's contribution is there (`Some(true)`),
/// shadowed away (`Some(false)`), or not visible either way (`None`: the
/// fully lit and the unlit renders differ there by less than `threshold`
/// in the sum of the 8-bit channels), judged from a render `image` and
/// the same scene rendered with the light's shadows off (`lit`) and with
/// the light removed (`dark`).
pub fn classify(
    image: &RgbaImage,
    lit: &RgbaImage,
    dark: &RgbaImage,
    threshold: i32,
) -> Vec<Option<bool>> {
    let dist = |a: &image::Rgba<u8>, b: &image::Rgba<u8>| -> i32 {
        (0..3)
            .map(|c| (i32::from(a[c]) - i32::from(b[c])).abs())
            .sum()
    };
    image
        .pixels()
        .zip(lit.pixels().zip(dark.pixels()))
        .map(|(p, (l, d))| {
            if dist(l, d) < threshold {
                None
            } else {
                Some(dist(p, l) < dist(p, d))
            }
        })
        .collect()
}

/// How a path's shadow state for one light compares with the oracle's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Misclassified {
    /// Pixels where the state is visible and compared.
    pub compared: usize,
    /// Of those, where the path and the rays disagree inside the band.
    pub in_band: usize,
    /// ... and outside it: these are errors.
    pub outside_band: usize,
}

/// Compares `states` (per pixel, from [`classify`]) for light `light` with
/// the oracle's shadow rays at the same points.
pub fn misclassified(scene: &Scene3D, light: usize, states: &[Option<bool>]) -> Misclassified {
    let geometry = stage::run(scene);
    let tris = &geometry.triangles;
    let vis = visibility(tris, scene.width, scene.height);
    let rays = Rays::new(scene);
    let faces = all_faces(scene);
    let mut out = Misclassified::default();
    for y in 0..scene.height {
        for x in 0..scene.width {
            let i = (y * scene.width + x) as usize;
            let Some(state) = states[i] else { continue };
            let Some(t) = tris.get(vis.winner[i] as usize) else {
                continue;
            };
            out.compared += 1;
            let w = weights(t, x, y);
            let p: DVec3 = (0..3).map(|k| t.v[k].world * w[k]).sum();
            if rays.lit(scene, light, p, t.face) == state {
                continue;
            }
            if in_band(scene, &rays, light, &faces[light], p, t.face) {
                out.in_band += 1;
            } else {
                out.outside_band += 1;
            }
        }
    }
    out
}

/// `scene` with light `light`'s shadows off (the fully lit reference of
/// [`classify`]).
pub fn without_shadows(scene: &Scene3D, light: usize) -> Scene3D {
    let mut s = scene.clone();
    s.lights[light].shadow = None;
    s
}

/// `scene` without light `light` (the unlit reference of [`classify`]).
pub fn without_light(scene: &Scene3D, light: usize) -> Scene3D {
    let mut s = scene.clone();
    s.lights.remove(light);
    s
}
