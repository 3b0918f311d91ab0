//! The CPU oracle for 3D scenes: visibility and shading in plain Rust.
//!
//! Coverage is the 2D polygon fill itself (so it is exactly the GPU
//! paths'), depth is each triangle's exact plane through its f32 vertex
//! depths, evaluated in f64 (reversed Z: the largest depth is nearest), and
//! the nearest triangle wins (the lower index on an exact tie, as on both
//! GPU paths). Besides the winner it records, per pixel, whether another
//! triangle covering the pixel lies within the f32 error bounds of both
//! planes ([`DepthPlane::error_bound`]): there the GPU paths' f32 depths
//! may legitimately pick either, and comparisons say so.
//!
//! Transparent triangles (the partitioned suffix, see
//! `shade::transparency`) are not visible triangles: every one of their
//! fragments nearer than the pixel's opaque surface is kept, all of them
//! sorted per pixel in f64 (depth, then index), shaded, and folded front to
//! back over the opaque pixel's 8-bit colour, as the GPU paths fold theirs.

use glam::DVec3;
use image::{Rgba, Rgba32FImage, RgbaImage};

use super::polygon_spans;
use crate::constants::FIXED_ONE;
use crate::geom::depth::exact_depth;
use crate::geom::stage::ScreenTriangle;
use crate::scene::space::{Scene3D, ShadingModel};
use crate::scene::{FillRule, Polygon};
use crate::shade::model::{light_point_relative, light_point_relative_lit};
use crate::shade::texture;
use crate::shade::transparency;
use crate::shadow::oracle::Rays;

/// Per pixel, row-major: the winning triangle (u32::MAX for none), its
/// depth, and whether that pixel is a depth tie.
pub struct Visibility {
    pub width: u32,
    pub height: u32,
    pub winner: Vec<u32>,
    pub depth: Vec<f64>,
    ties: Vec<bool>,
}

impl Visibility {
    pub fn covered(&self, i: usize) -> bool {
        self.winner[i] != u32::MAX
    }

    /// Whether pixel `i` is a depth tie: another triangle's depth there is
    /// within the sum of both planes' f32 error bounds of the winner's.
    pub fn tie(&self, i: usize) -> bool {
        self.ties[i]
    }
}

/// Calls `f(x, y, depth)` for every pixel `t` covers whose depth passes the
/// test against the cleared depth (z > 0).
fn fragments(t: &ScreenTriangle, width: u32, height: u32, f: &mut dyn FnMut(u32, u32, f64)) {
    let poly = Polygon {
        points: t.v.iter().map(|v| v.fixed).collect(),
        rule: FillRule::NonZero,
        color: [0; 3],
    };
    let fixed = t.v.map(|v| v.fixed);
    let z = t.v.map(|v| v.depth);
    polygon_spans(&poly, width, height, &mut |y, x0, x1| {
        for x in x0..x1 {
            let (x, y) = (x as u32, y as u32);
            let d = exact_depth(fixed, z, x, y).min(1.0);
            // As on the GPU: GREATER against a clear of 0 (the back plane).
            if d.is_nan() || d <= 0.0 {
                continue;
            }
            f(x, y, d);
        }
    });
}

/// The nearest triangle of every pixel (u32::MAX for none) and its depth;
/// an exact tie goes to the earlier triangle.
fn nearest(triangles: &[ScreenTriangle], width: u32, height: u32) -> (Vec<u32>, Vec<f64>) {
    let n = width as usize * height as usize;
    let mut winner = vec![u32::MAX; n];
    let mut depth = vec![f64::NEG_INFINITY; n];
    for (index, t) in triangles.iter().enumerate() {
        fragments(t, width, height, &mut |x, y, z| {
            let i = (y * width + x) as usize;
            if z > depth[i] {
                depth[i] = z;
                winner[i] = index as u32;
            }
        });
    }
    (winner, depth)
}

/// The f32 error bound of triangle `t`'s depth plane at pixel (x, y).
fn bound(t: &ScreenTriangle, x: u32, y: u32) -> f64 {
    t.plane.error_bound(t.v[0].fixed, t.v[0].depth, x, y)
}

/// Visibility with its depth ties: a second pass over the fragments marks
/// every pixel where a losing triangle lies within both error bounds of the
/// winner.
pub fn visibility(triangles: &[ScreenTriangle], width: u32, height: u32) -> Visibility {
    let (winner, depth) = nearest(triangles, width, height);
    let mut ties = vec![false; winner.len()];
    for (index, t) in triangles.iter().enumerate() {
        fragments(t, width, height, &mut |x, y, z| {
            let i = (y * width + x) as usize;
            let w = winner[i];
            if w != index as u32 && !ties[i] {
                let slack = bound(t, x, y) + bound(&triangles[w as usize], x, y);
                ties[i] = depth[i] - z <= slack;
            }
        });
    }
    Visibility {
        width,
        height,
        winner,
        depth,
        ties,
    }
}

/// Perspective-correct barycentric weights of pixel (x, y) in `t`.
pub(crate) fn weights(t: &ScreenTriangle, x: u32, y: u32) -> [f64; 3] {
    let one = i64::from(FIXED_ONE);
    let p = [i64::from(x) * one + one / 2, i64::from(y) * one + one / 2];
    let f = |k: usize| [i64::from(t.v[k].fixed[0]), i64::from(t.v[k].fixed[1])];
    let edge =
        |a: [i64; 2], b: [i64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let l = [edge(f(1), f(2)), edge(f(2), f(0)), edge(f(0), f(1))];
    let w: Vec<f64> = (0..3)
        .map(|k| l[k] as f64 * f64::from(t.v[k].inv_w))
        .collect();
    let sum = w[0] + w[1] + w[2];
    [w[0] / sum, w[1] / sum, w[2] / sum]
}

/// The shaded image of a 3D scene's geometry-stage output, and the visible
/// triangle of every pixel (u32::MAX for none).
pub fn render(scene: &Scene3D, triangles: &[ScreenTriangle]) -> (RgbaImage, Vec<u32>) {
    let mut image = RgbaImage::from_pixel(scene.width, scene.height, Rgba(scene.background));
    let winner = shade(scene, triangles, |x, y, color| {
        image.put_pixel(x, y, quantise(color))
    });
    (image, winner)
}

/// As [`render`], with the same image before the 8-bit conversion: the
/// f64 lighting rounded to f32, neither clamped nor quantised (HDR values
/// above 1 stay), alpha 1 where a triangle is seen; the background's
/// 8-bit RGBA / 255 elsewhere. The 8-bit image is made from the same f64
/// values (clamped to [0, 1], times 255, rounded).
pub fn render_linear(
    scene: &Scene3D,
    triangles: &[ScreenTriangle],
) -> (RgbaImage, Rgba32FImage, Vec<u32>) {
    let (w, h) = (scene.width, scene.height);
    let mut image = RgbaImage::from_pixel(w, h, Rgba(scene.background));
    let mut linear =
        Rgba32FImage::from_pixel(w, h, Rgba(scene.background.map(|c| f32::from(c) / 255.0)));
    let winner = shade(scene, triangles, |x, y, color| {
        image.put_pixel(x, y, quantise(color));
        linear.put_pixel(
            x,
            y,
            Rgba([color.x as f32, color.y as f32, color.z as f32, 1.0]),
        );
    });
    (image, linear, winner)
}

/// The 8-bit colour of a lit pixel.
pub(crate) fn quantise(color: DVec3) -> Rgba<u8> {
    let c = color.clamp(DVec3::ZERO, DVec3::ONE) * 255.0;
    Rgba([c.x.round() as u8, c.y.round() as u8, c.z.round() as u8, 255])
}

/// Every transparent fragment (depth, triangle index) of each pixel nearer
/// than its opaque surface (`depth`, NEG_INFINITY for none), sorted front
/// to back: larger depth first, the lower index on an exact tie.
pub fn layers(
    triangles: &[ScreenTriangle],
    split: usize,
    width: u32,
    height: u32,
    depth: &[f64],
) -> Vec<Vec<(f64, u32)>> {
    let mut out: Vec<Vec<(f64, u32)>> = vec![Vec::new(); depth.len()];
    for (index, t) in triangles.iter().enumerate().skip(split) {
        fragments(t, width, height, &mut |x, y, z| {
            let i = (y * width + x) as usize;
            if z > depth[i] {
                out[i].push((z, index as u32));
            }
        });
    }
    for l in &mut out {
        l.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    }
    out
}

/// Per pixel, whether the f32 paths may order its transparent layers (or a
/// layer and the opaque surface) differently from the oracle: two of them
/// lie within the sum of their planes' f32 error bounds.
pub fn layer_ties(scene: &Scene3D, triangles: &[ScreenTriangle]) -> Vec<bool> {
    let (w, h) = (scene.width, scene.height);
    let split = transparency::split(scene, triangles);
    let n = w as usize * h as usize;
    if split == triangles.len() {
        return vec![false; n];
    }
    let (winner, depth) = nearest(&triangles[..split], w, h);
    // Every fragment from the opaque one's bound on, so a layer just behind
    // the opaque surface counts too.
    let mut all: Vec<Vec<(f64, u32)>> = vec![Vec::new(); n];
    for (index, t) in triangles.iter().enumerate().skip(split) {
        fragments(t, w, h, &mut |x, y, z| {
            all[(y * w + x) as usize].push((z, index as u32));
        });
    }
    let mut ties = vec![false; n];
    for (i, frags) in all.iter_mut().enumerate() {
        if frags.is_empty() {
            continue;
        }
        let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
        if winner[i] != u32::MAX {
            frags.push((depth[i], winner[i]));
        }
        frags.sort_by(|a, b| b.0.total_cmp(&a.0));
        ties[i] = frags.windows(2).any(|p| {
            let slack =
                bound(&triangles[p[0].1 as usize], x, y) + bound(&triangles[p[1].1 as usize], x, y);
            p[0].0 - p[1].0 <= slack
        });
    }
    ties
}

/// Lights every pixel a triangle is seen at, calling `put(x, y, colour)`
/// with the f64 colour, and returns the visible (opaque) triangle of every
/// pixel; transparent layers fold over it.
fn shade(
    scene: &Scene3D,
    triangles: &[ScreenTriangle],
    mut put: impl FnMut(u32, u32, DVec3),
) -> Vec<u32> {
    // Mirrors and refraction: no rasterizer draws them, so the oracle's
    // image is the host tracer's (one ray per pixel centre), with no
    // visible triangle.
    if crate::ray::trace::raster_refusal(scene).is_some() {
        crate::ray::render::trace_pixels(scene, |x, y, _, c| put(x, y, c));
        return vec![u32::MAX; (scene.width * scene.height) as usize];
    }
    let split = transparency::split(scene, triangles);
    // Shading needs only the winners, not the ties.
    let (winner, depth) = nearest(&triangles[..split], scene.width, scene.height);
    // Shadows: an f64 ray from each shaded point to each shadowing light
    // (Phong only, as on the GPU paths).
    let shadowed = scene.shading == ShadingModel::Phong
        && scene.wireframe.is_none()
        && scene.lights.iter().any(|l| l.shadow.is_some());
    let rays = shadowed.then(|| Rays::new(scene));
    // Vertices are relative to the camera's origin, and so is the lighting.
    let lit = |t: &ScreenTriangle, k: usize| {
        let v = &t.v[k];
        light_point_relative(scene, v.world, v.normal, t.face, t.material)
    };
    let color_at = |t: &ScreenTriangle, x: u32, y: u32| match scene.shading {
        ShadingModel::Flat => lit(t, 0),
        ShadingModel::Gouraud => {
            let w = weights(t, x, y);
            (0..3).map(|k| lit(t, k) * w[k]).sum::<DVec3>()
        }
        ShadingModel::Phong => {
            let w = weights(t, x, y);
            let world: DVec3 = (0..3).map(|k| t.v[k].world * w[k]).sum();
            let normal: DVec3 = (0..3).map(|k| t.v[k].normal * w[k]).sum();
            let texel = texture::texel_at(scene, t, x, y);
            match &rays {
                Some(r) => {
                    let lit = |i: usize| f64::from(u8::from(r.lit(scene, i, world, t.face)));
                    light_point_relative_lit(scene, world, normal, t.face, t.material, texel, &lit)
                }
                None => light_point_relative_lit(
                    scene,
                    world,
                    normal,
                    t.face,
                    t.material,
                    texel,
                    &|_| 1.0,
                ),
            }
        }
    };
    let layers = if split < triangles.len() {
        layers(triangles, split, scene.width, scene.height, &depth)
    } else {
        Vec::new()
    };
    let background = DVec3::new(
        f64::from(scene.background[0]),
        f64::from(scene.background[1]),
        f64::from(scene.background[2]),
    ) / 255.0;
    for y in 0..scene.height {
        for x in 0..scene.width {
            let i = (y * scene.width + x) as usize;
            let opaque =
                (winner[i] != u32::MAX).then(|| color_at(&triangles[winner[i] as usize], x, y));
            match layers.get(i).filter(|l| !l.is_empty()) {
                None => {
                    if let Some(c) = opaque {
                        put(x, y, c);
                    }
                }
                Some(l) => {
                    // What the opaque pass shows, in 8 bits, as on the GPU.
                    let back = opaque.map_or(background, |c| {
                        let q = quantise(c);
                        DVec3::new(f64::from(q[0]), f64::from(q[1]), f64::from(q[2])) / 255.0
                    });
                    let folded = transparency::composite(
                        scene,
                        l.iter().map(|&(_, k)| {
                            let t = &triangles[k as usize];
                            (color_at(t, x, y), t.material)
                        }),
                        back,
                    );
                    put(x, y, folded);
                }
            }
        }
    }
    winner
}
