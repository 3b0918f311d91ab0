//! Area sampling of 3D scenes, on the host, in f64.
//!
//! The textbook's three steps, per pixel: what each screen triangle covers
//! of the pixel square (the triangle clipped to it, exactly), which of
//! those parts are visible, and their intensities weighted by area. Exact
//! visible-area resolution needs hidden-surface removal inside the pixel;
//! it is done exactly where it is trivial and sampled where it is not:
//!
//! - where no two triangles' parts overlap inside the pixel (the inside of
//!   a mesh, where neighbours only share edges), the parts are all visible
//!   and the pixel is the area-weighted sum of each part's shade, taken at
//!   the part's centroid, plus the uncovered area times the background;
//! - where parts overlap (silhouettes over other surfaces, intersecting
//!   objects), the pixel falls back to a [`FALLBACK`] x [`FALLBACK`]
//!   supersample of the parts: the nearest part at each sample point.
//!
//! [`AreaStats`] says how many pixels took each road.

use glam::DVec3;
use image::{Rgba, RgbaImage};

use crate::constants::FIXED_ONE;
use crate::geom::stage::{self, ScreenTriangle};
use crate::scene::space::{Scene3D, ShadingModel};
use crate::shade::model::light_point_relative;

/// Samples per axis where parts overlap inside a pixel.
pub const FALLBACK: u32 = 8;

/// How the pixels were resolved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct AreaStats {
    /// Touched by exactly non-overlapping parts: exact.
    pub exact: usize,
    /// Parts overlapped: supersampled.
    pub sampled: usize,
}

/// A triangle's part of one pixel.
struct Part {
    triangle: usize,
    polygon: Vec<[f64; 2]>,
    area: f64,
}

/// The area-sampled image of a (filled) 3D scene.
pub fn render(scene: &Scene3D) -> (RgbaImage, AreaStats) {
    let geometry = stage::run(scene);
    let triangles = &geometry.triangles;
    let (w, h) = (scene.width, scene.height);
    let mut parts: Vec<Vec<Part>> = (0..w * h).map(|_| Vec::new()).collect();
    let one = f64::from(FIXED_ONE);
    for (index, t) in triangles.iter().enumerate() {
        let pts: Vec<[f64; 2]> =
            t.v.iter()
                .map(|v| [f64::from(v.fixed[0]) / one, f64::from(v.fixed[1]) / one])
                .collect();
        let (x0, x1) = span(pts.iter().map(|p| p[0]), w);
        let (y0, y1) = span(pts.iter().map(|p| p[1]), h);
        for y in y0..y1 {
            for x in x0..x1 {
                let polygon = clip_to_pixel(&pts, x, y);
                let area = polygon_area(&polygon);
                if area > 0.0 {
                    parts[(y * w + x) as usize].push(Part {
                        triangle: index,
                        polygon,
                        area,
                    });
                }
            }
        }
    }
    let bg = scene.background.map(f64::from);
    let mut stats = AreaStats::default();
    let mut image = RgbaImage::from_pixel(w, h, Rgba(scene.background));
    for y in 0..h {
        for x in 0..w {
            let here = &parts[(y * w + x) as usize];
            if here.is_empty() {
                continue;
            }
            let mut sum = [0.0; 4];
            if overlap(here) {
                stats.sampled += 1;
                let n = FALLBACK;
                let weight = 1.0 / f64::from(n * n);
                for j in 0..n {
                    for i in 0..n {
                        let p = [
                            f64::from(x) + (f64::from(i) + 0.5) / f64::from(n),
                            f64::from(y) + (f64::from(j) + 0.5) / f64::from(n),
                        ];
                        let c = nearest_at(here, triangles, p)
                            .map_or(bg, |k| opaque(shade(scene, &triangles[k], p)));
                        for ch in 0..4 {
                            sum[ch] += weight * c[ch];
                        }
                    }
                }
            } else {
                stats.exact += 1;
                let mut covered = 0.0;
                for part in here {
                    let c = opaque(shade(
                        scene,
                        &triangles[part.triangle],
                        centroid(&part.polygon),
                    ));
                    for ch in 0..4 {
                        sum[ch] += part.area * c[ch];
                    }
                    covered += part.area;
                }
                let rest = (1.0 - covered).max(0.0);
                for ch in 0..4 {
                    sum[ch] += rest * bg[ch];
                }
            }
            image.put_pixel(x, y, Rgba(sum.map(|v| v.round().clamp(0.0, 255.0) as u8)));
        }
    }
    (image, stats)
}

/// The pixels `values` touch along one axis, cut to `0..size`.
fn span(values: impl Iterator<Item = f64> + Clone, size: u32) -> (u32, u32) {
    let lo = values
        .clone()
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0);
    let hi = values
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .min(f64::from(size));
    if hi <= lo {
        (0, 0)
    } else {
        (lo as u32, hi as u32)
    }
}

fn opaque(c: DVec3) -> [f64; 4] {
    let c = c.clamp(DVec3::ZERO, DVec3::ONE) * 255.0;
    [c.x, c.y, c.z, 255.0]
}

/// The triangle's shade at screen point `p` (pixels), as the oracle shades
/// a pixel centre: perspective-correct interpolation of the vertex data.
fn shade(scene: &Scene3D, t: &ScreenTriangle, p: [f64; 2]) -> DVec3 {
    let lit = |k: usize| {
        let v = &t.v[k];
        light_point_relative(scene, v.world, v.normal, t.face, t.material)
    };
    match scene.shading {
        ShadingModel::Flat => lit(0),
        ShadingModel::Gouraud => {
            let w = perspective(t, p);
            (0..3).map(|k| lit(k) * w[k]).sum()
        }
        ShadingModel::Phong => {
            let w = perspective(t, p);
            let world: DVec3 = (0..3).map(|k| t.v[k].world * w[k]).sum();
            let normal: DVec3 = (0..3).map(|k| t.v[k].normal * w[k]).sum();
            light_point_relative(scene, world, normal, t.face, t.material)
        }
    }
}

/// Screen-space barycentric weights of `p` in `t`.
fn barycentric(t: &ScreenTriangle, p: [f64; 2]) -> [f64; 3] {
    let one = f64::from(FIXED_ONE);
    let v = |k: usize| {
        [
            f64::from(t.v[k].fixed[0]) / one,
            f64::from(t.v[k].fixed[1]) / one,
        ]
    };
    let edge =
        |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let l = [edge(v(1), v(2)), edge(v(2), v(0)), edge(v(0), v(1))];
    let sum = l[0] + l[1] + l[2];
    [l[0] / sum, l[1] / sum, l[2] / sum]
}

/// Perspective-correct weights of `p` in `t`.
fn perspective(t: &ScreenTriangle, p: [f64; 2]) -> [f64; 3] {
    let l = barycentric(t, p);
    let w: Vec<f64> = (0..3).map(|k| l[k] * f64::from(t.v[k].inv_w)).collect();
    let sum = w[0] + w[1] + w[2];
    [w[0] / sum, w[1] / sum, w[2] / sum]
}

/// The nearest part's triangle covering `p` (reversed Z: largest depth;
/// the earlier triangle on an exact tie), if any.
fn nearest_at(parts: &[Part], triangles: &[ScreenTriangle], p: [f64; 2]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for part in parts {
        if !inside(&part.polygon, p) {
            continue;
        }
        let t = &triangles[part.triangle];
        let l = barycentric(t, p);
        let z: f64 = (0..3).map(|k| l[k] * f64::from(t.v[k].depth)).sum();
        if best.is_none_or(|(_, d)| z > d) {
            best = Some((part.triangle, z));
        }
    }
    best.map(|(k, _)| k)
}

/// Whether `p` lies inside (or on) the convex polygon.
fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let sign = orientation(poly);
    (0..poly.len()).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        sign * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) >= 0.0
    })
}

fn orientation(poly: &[[f64; 2]]) -> f64 {
    if signed_area(poly) >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Whether any two parts overlap by a positive area.
fn overlap(parts: &[Part]) -> bool {
    // Disjoint parts cannot cover more than the pixel.
    let total: f64 = parts.iter().map(|p| p.area).sum();
    if total > 1.0 + 1e-9 {
        return true;
    }
    for i in 0..parts.len() {
        for j in i + 1..parts.len() {
            let common = clip_convex(&parts[i].polygon, &parts[j].polygon);
            // Shared edges give zero area; 1e-9 px² is far below any
            // part a sample could see.
            if polygon_area(&common) > 1e-9 {
                return true;
            }
        }
    }
    false
}

/// The triangle clipped to pixel (x, y)'s square.
fn clip_to_pixel(tri: &[[f64; 2]], x: u32, y: u32) -> Vec<[f64; 2]> {
    let (x0, y0) = (f64::from(x), f64::from(y));
    let square = [
        [x0, y0],
        [x0 + 1.0, y0],
        [x0 + 1.0, y0 + 1.0],
        [x0, y0 + 1.0],
    ];
    clip_convex(tri, &square)
}

/// Sutherland-Hodgman: `subject` clipped by the convex polygon `clip`.
fn clip_convex(subject: &[[f64; 2]], clip: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let sign = orientation(clip);
    let mut out = subject.to_vec();
    for i in 0..clip.len() {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % clip.len()]);
        let side =
            |p: [f64; 2]| sign * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]));
        let input = std::mem::take(&mut out);
        for k in 0..input.len() {
            let (p, q) = (input[k], input[(k + 1) % input.len()]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
    }
    out
}

fn signed_area(poly: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    if poly.len() < 3 {
        0.0
    } else {
        signed_area(poly).abs()
    }
}

fn centroid(poly: &[[f64; 2]]) -> [f64; 2] {
    let a = signed_area(poly);
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let cross = p[0] * q[1] - q[0] * p[1];
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
    }
    [cx / (6.0 * a), cy / (6.0 * a)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_triangle_to_pixels_keeps_its_area() {
        let tri = [[0.3, 0.2], [5.7, 1.9], [2.2, 4.6]];
        let total: f64 = (0..6)
            .flat_map(|y| (0..6).map(move |x| (x, y)))
            .map(|(x, y)| polygon_area(&clip_to_pixel(&tri, x, y)))
            .sum();
        assert!((total - polygon_area(&tri)).abs() < 1e-12);
        let c = centroid(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!((c[0] - 0.5).abs() < 1e-15 && (c[1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn neighbours_sharing_an_edge_do_not_overlap_but_stacked_ones_do() {
        let part = |triangle, polygon: Vec<[f64; 2]>| Part {
            triangle,
            area: polygon_area(&polygon),
            polygon,
        };
        let a = part(
            0,
            clip_to_pixel(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0, 0),
        );
        let b = part(
            1,
            clip_to_pixel(&[[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], 0, 0),
        );
        assert!(!overlap(&[a, b]));
        let c = part(
            0,
            clip_to_pixel(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0, 0),
        );
        let d = part(
            1,
            clip_to_pixel(&[[0.2, 0.2], [1.0, 0.2], [0.2, 1.0]], 0, 0),
        );
        assert!(overlap(&[c, d]));
    }
}
