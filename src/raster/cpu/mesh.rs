//! The CPU oracle for 3D scenes: visibility and shading in plain Rust.
//!
//! Coverage is the 2D polygon fill itself (so it is exactly the GPU
//! paths'), depth is each triangle's plane evaluated in f64, and the
//! nearest triangle wins (the lower index on an exact tie, as on both GPU
//! paths). Besides the winner it records, per pixel, how far the runner-up
//! was: where two triangles' depths lie within [`TIE_DEPTH`], the GPU
//! paths' f32 depths may legitimately pick either, and comparisons say so.

use glam::DVec3;
use image::{Rgba, RgbaImage};

use super::polygon_spans;
use crate::constants::FIXED_ONE;
use crate::geom::stage::ScreenTriangle;
use crate::scene::space::{Scene3D, ShadingModel};
use crate::scene::{FillRule, Polygon};
use crate::shade::model::light_point;

/// Depths closer than this (in [0, 1] depth units) count as a tie: the GPU
/// paths interpolate depth in f32 from f32 planes, with errors measured
/// below 1e-6 on lavapipe; the bound leaves a margin of about ten.
pub const TIE_DEPTH: f64 = 1.0 / 65536.0;

/// Per pixel, row-major: the winning triangle (u32::MAX for none), its
/// depth, and the gap to the next-nearest triangle covering the pixel.
pub struct Visibility {
    pub width: u32,
    pub height: u32,
    pub winner: Vec<u32>,
    pub depth: Vec<f64>,
    pub gap: Vec<f64>,
}

impl Visibility {
    pub fn covered(&self, i: usize) -> bool {
        self.winner[i] != u32::MAX
    }

    /// Whether pixel `i` is a depth tie (another triangle within TIE_DEPTH).
    pub fn tie(&self, i: usize) -> bool {
        self.gap[i] <= TIE_DEPTH
    }
}

fn depth_at(t: &ScreenTriangle, x: u32, y: u32) -> f64 {
    let one = f64::from(FIXED_ONE);
    let dx = (f64::from(x) + 0.5) - f64::from(t.v[0].fixed[0]) / one;
    let dy = (f64::from(y) + 0.5) - f64::from(t.v[0].fixed[1]) / one;
    f64::from(t.plane[2]) + f64::from(t.plane[0]) * dx + f64::from(t.plane[1]) * dy
}

pub fn visibility(triangles: &[ScreenTriangle], width: u32, height: u32) -> Visibility {
    let n = width as usize * height as usize;
    let mut v = Visibility {
        width,
        height,
        winner: vec![u32::MAX; n],
        depth: vec![f64::INFINITY; n],
        gap: vec![f64::INFINITY; n],
    };
    for (index, t) in triangles.iter().enumerate() {
        let poly = Polygon {
            points: t.v.iter().map(|v| v.fixed).collect(),
            rule: FillRule::NonZero,
            color: [0; 3],
        };
        polygon_spans(&poly, width, height, &mut |y, x0, x1| {
            for x in x0..x1 {
                let (x, y) = (x as u32, y as u32);
                let z = depth_at(t, x, y);
                // As on the GPU: depth 1 (the far plane) never passes LESS.
                if z.is_nan() || z >= 1.0 {
                    continue;
                }
                let i = (y * width + x) as usize;
                if z < v.depth[i] {
                    v.gap[i] = v.depth[i] - z;
                    v.depth[i] = z;
                    v.winner[i] = index as u32;
                } else {
                    v.gap[i] = v.gap[i].min(z - v.depth[i]);
                }
            }
        });
    }
    v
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

/// The shaded image of a 3D scene's geometry-stage output.
pub fn render(scene: &Scene3D, triangles: &[ScreenTriangle]) -> RgbaImage {
    let vis = visibility(triangles, scene.width, scene.height);
    let mut image = RgbaImage::from_pixel(scene.width, scene.height, Rgba(scene.background));
    let lit = |t: &ScreenTriangle, k: usize| {
        let v = &t.v[k];
        light_point(
            scene,
            v.world.as_dvec3(),
            v.normal.as_dvec3(),
            t.face.as_dvec3(),
            t.material,
        )
    };
    for y in 0..scene.height {
        for x in 0..scene.width {
            let i = (y * scene.width + x) as usize;
            if !vis.covered(i) {
                continue;
            }
            let t = &triangles[vis.winner[i] as usize];
            let color = match scene.shading {
                ShadingModel::Flat => lit(t, 0),
                ShadingModel::Gouraud => {
                    let w = weights(t, x, y);
                    (0..3).map(|k| lit(t, k) * w[k]).sum::<DVec3>()
                }
                ShadingModel::Phong => {
                    let w = weights(t, x, y);
                    let world: DVec3 = (0..3).map(|k| t.v[k].world.as_dvec3() * w[k]).sum();
                    let normal: DVec3 = (0..3).map(|k| t.v[k].normal.as_dvec3() * w[k]).sum();
                    light_point(scene, world, normal, t.face.as_dvec3(), t.material)
                }
            };
            let c = color.clamp(DVec3::ZERO, DVec3::ONE) * 255.0;
            image.put_pixel(
                x,
                y,
                Rgba([c.x.round() as u8, c.y.round() as u8, c.z.round() as u8, 255]),
            );
        }
    }
    image
}
