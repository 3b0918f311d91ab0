//! The scenes one anti-aliased image is made of.
//!
//! Anti-aliasing sits above the strategies: every sampling method becomes
//! ordinary scenes that any strategy renders exactly as it renders any
//! other, so every strategy supports every sampling method and the exactness
//! the strategies share carries over. A supersample is the scene scaled by
//! n into an n-times larger target, cut into tiles where that would exceed
//! the device; a stochastic sample is the scene moved by minus the sample's
//! offset. Both only scale or move fixed-point coordinates by whole
//! sub-pixel steps, so no new rounding enters.
//!
//! Lines are one pixel wide under anti-aliasing: each becomes its region
//! ([`line_region`]), the parallelogram one pixel thick along its minor axis
//! that its pixels cover, so every method (and the analytic ground truth)
//! sees the same shape.

use crate::constants::FIXED_ONE;
use crate::scene::space::Scene3D;
use crate::scene::{FillRule, Line, Polygon, Scene2D, Shape, COORD_MARGIN};

/// The region a line's pixels stand for: columns (rows, for a y-major
/// line) `from` up to but excluding `to`, each one pixel thick around the
/// ideal line through the two pixel centres. None for a zero-length line.
pub fn line_region(line: &Line) -> Option<Polygon> {
    let [x0, y0] = line.from.map(f64::from);
    let [x1, y1] = line.to.map(f64::from);
    let (dx, dy) = (x1 - x0, y1 - y0);
    if dx == 0.0 && dy == 0.0 {
        return None;
    }
    let x_major = dx.abs() >= dy.abs();
    // In (major, minor) coordinates of pixel edges; centres are at +0.5.
    let (a0, b0, da, db) = if x_major {
        (x0, y0, dx, dy)
    } else {
        (y0, x0, dy, dx)
    };
    // Half-open: the pixels from a0 up to a0 + da, exclusive.
    let (lo, hi) = if da > 0.0 {
        (a0, a0 + da)
    } else {
        (a0 + da + 1.0, a0 + 1.0)
    };
    let minor = |a: f64| b0 + 0.5 + db / da * (a - (a0 + 0.5));
    let corners = [
        (lo, minor(lo) - 0.5),
        (hi, minor(hi) - 0.5),
        (hi, minor(hi) + 0.5),
        (lo, minor(lo) + 0.5),
    ];
    let fixed = f64::from(FIXED_ONE);
    let points = corners
        .iter()
        .map(|&(a, b)| {
            let (x, y) = if x_major { (a, b) } else { (b, a) };
            [
                (x * fixed).round_ties_even() as i32,
                (y * fixed).round_ties_even() as i32,
            ]
        })
        .collect();
    Some(Polygon {
        points,
        rule: FillRule::NonZero,
        color: line.color,
    })
}

/// The scene with every line replaced by its region, drawing order kept.
pub fn lines_as_regions(scene: &Scene2D) -> Scene2D {
    let mut out = scene.clone();
    out.shapes = scene
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Line(l) => line_region(l).map(Shape::Polygon),
            Shape::Polygon(p) => Some(Shape::Polygon(p.clone())),
            // refused before (aa::render::flat): circles are pixel algorithms
            Shape::Circle(_) => None,
        })
        .collect();
    out
}

/// The scene moved by `(-dx, -dy)` pixels, so that each pixel centre
/// samples the point `(dx, dy)` away from it; `dx`, `dy` are whole
/// sub-pixel steps. Lines must already be regions.
pub fn shifted(scene: &Scene2D, dx: f64, dy: f64) -> Scene2D {
    let fixed = f64::from(FIXED_ONE);
    let (sx, sy) = ((dx * fixed) as i32, (dy * fixed) as i32);
    let mut out = scene.clone();
    for shape in &mut out.shapes {
        match shape {
            Shape::Polygon(p) => {
                for q in &mut p.points {
                    *q = [q[0] - sx, q[1] - sy];
                }
            }
            Shape::Line(_) | Shape::Circle(_) => {
                unreachable!("lines are regions and circles refused before sampling")
            }
        }
    }
    out
}

/// A rectangle of pixels `[x0, y0, x1, y1)`.
pub type Rect = [u32; 4];

/// The tiles covering a `width` x `height` image, each at most `max` on a
/// side, row-major.
pub fn tiles(width: u32, height: u32, max: u32) -> Vec<Rect> {
    let mut out = Vec::new();
    let mut y = 0;
    while y < height {
        let mut x = 0;
        let y1 = (y + max).min(height);
        while x < width {
            let x1 = (x + max).min(width);
            out.push([x, y, x1, y1]);
            x = x1;
        }
        y = y1;
    }
    out
}

/// How far beyond a tile (pixels) polygons are cut: far enough that the
/// cut edges never reach a sample, near enough that the tile's coordinates
/// stay inside `COORD_MARGIN`.
const CUT_MARGIN: i64 = 1024;

/// The part of the scene scaled by `n` that falls in `tile` of the
/// supersampled image, in the tile's own coordinates. Lines must already be
/// regions. Polygons reaching more than `CUT_MARGIN` px beyond the tile are
/// cut there (Sutherland-Hodgman against a rectangle keeps the winding
/// number of every point inside it, so both fill rules are kept).
pub fn scaled_tile(scene: &Scene2D, n: u32, tile: Rect) -> Scene2D {
    let fixed = i64::from(FIXED_ONE);
    let [tx0, ty0, tx1, ty1] = tile.map(i64::from);
    let n64 = i64::from(n);
    let bound = [
        -CUT_MARGIN * fixed,
        -CUT_MARGIN * fixed,
        (tx1 - tx0 + CUT_MARGIN) * fixed,
        (ty1 - ty0 + CUT_MARGIN) * fixed,
    ];
    debug_assert!(CUT_MARGIN < i64::from(COORD_MARGIN));
    let shapes = scene
        .shapes
        .iter()
        .filter_map(|s| {
            let Shape::Polygon(p) = s else {
                unreachable!("lines are regions before sampling")
            };
            let pts: Vec<[i64; 2]> = p
                .points
                .iter()
                .map(|q| {
                    [
                        i64::from(q[0]) * n64 - tx0 * fixed,
                        i64::from(q[1]) * n64 - ty0 * fixed,
                    ]
                })
                .collect();
            let inside = pts.iter().all(|q| {
                q[0] >= bound[0] && q[1] >= bound[1] && q[0] <= bound[2] && q[1] <= bound[3]
            });
            let pts = if inside { pts } else { cut(&pts, bound) };
            (pts.len() >= 3).then(|| {
                Shape::Polygon(Polygon {
                    points: pts.iter().map(|q| [q[0] as i32, q[1] as i32]).collect(),
                    rule: p.rule,
                    color: p.color,
                })
            })
        })
        .collect();
    let [cx0, cy0, cx1, cy1] = scene.clip_rect();
    let local = |v: u32, t0: u32, t1: u32| (v * n).clamp(t0, t1) - t0;
    Scene2D {
        width: tile[2] - tile[0],
        height: tile[3] - tile[1],
        background: scene.background,
        shapes,
        clip: Some([
            local(cx0, tile[0], tile[2]),
            local(cy0, tile[1], tile[3]),
            local(cx1, tile[0], tile[2]),
            local(cy1, tile[1], tile[3]),
        ]),
    }
}

/// Sutherland-Hodgman against the rectangle `[x0, y0, x1, y1]` (fixed
/// point), new vertices rounded to the grid.
fn cut(points: &[[i64; 2]], [x0, y0, x1, y1]: [i64; 4]) -> Vec<[i64; 2]> {
    let mut poly: Vec<[f64; 2]> = points.iter().map(|q| [q[0] as f64, q[1] as f64]).collect();
    let planes: [(usize, f64, bool); 4] = [
        (0, x0 as f64, true),
        (0, x1 as f64, false),
        (1, y0 as f64, true),
        (1, y1 as f64, false),
    ];
    for (axis, at, keep_above) in planes {
        let inside = |p: &[f64; 2]| {
            if keep_above {
                p[axis] >= at
            } else {
                p[axis] <= at
            }
        };
        let mut out = Vec::with_capacity(poly.len() + 4);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia {
                out.push(a);
            }
            if ia != ib {
                let t = (at - a[axis]) / (b[axis] - a[axis]);
                let mut p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                p[axis] = at;
                out.push(p);
            }
        }
        poly = out;
        if poly.is_empty() {
            break;
        }
    }
    poly.iter()
        .map(|p| [p[0].round() as i64, p[1].round() as i64])
        .collect()
}

/// The 3D scene moved by `(-dx, -dy)` pixels (its viewport moves).
pub fn shifted_3d(scene: &Scene3D, dx: f64, dy: f64) -> Scene3D {
    let mut out = scene.clone();
    out.viewport.x -= dx;
    out.viewport.y -= dy;
    out
}

/// The 3D scene scaled by `n`, the part in `tile` of the supersampled
/// image: a viewport n times larger, moved to the tile's origin.
pub fn scaled_tile_3d(scene: &Scene3D, n: u32, tile: Rect) -> Scene3D {
    let mut out = scene.clone();
    let nf = f64::from(n);
    out.width = tile[2] - tile[0];
    out.height = tile[3] - tile[1];
    out.viewport.x = scene.viewport.x * nf - f64::from(tile[0]);
    out.viewport.y = scene.viewport.y * nf - f64::from(tile[1]);
    out.viewport.width = scene.viewport.width * nf;
    out.viewport.height = scene.viewport.height * nf;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{LineAlgorithm, Rgb};

    fn line(from: [i32; 2], to: [i32; 2]) -> Line {
        Line {
            from,
            to,
            algorithm: LineAlgorithm::Bresenham,
            color: [255, 255, 255] as Rgb,
        }
    }

    #[test]
    fn a_horizontal_line_is_its_pixel_row() {
        let p = line_region(&line([2, 3], [6, 3])).unwrap();
        let f = FIXED_ONE;
        assert_eq!(
            p.points,
            vec![
                [2 * f, 3 * f],
                [6 * f, 3 * f],
                [6 * f, 4 * f],
                [2 * f, 4 * f]
            ]
        );
        // Going left covers the pixels 6 down to 3.
        let q = line_region(&line([6, 3], [2, 3])).unwrap();
        assert_eq!(q.points[0], [3 * f, 3 * f]);
        assert_eq!(q.points[1], [7 * f, 3 * f]);
        assert!(line_region(&line([1, 1], [1, 1])).is_none());
    }

    #[test]
    fn tiles_cover_exactly() {
        let t = tiles(10, 7, 4);
        assert_eq!(t.len(), 6);
        let area: u32 = t.iter().map(|r| (r[2] - r[0]) * (r[3] - r[1])).sum();
        assert_eq!(area, 70);
    }

    #[test]
    fn cutting_keeps_a_polygon_inside_unchanged_and_bounds_one_outside() {
        let f = i64::from(FIXED_ONE);
        let square = vec![[0, 0], [10 * f, 0], [10 * f, 10 * f], [0, 10 * f]];
        assert_eq!(cut(&square, [-f, -f, 20 * f, 20 * f]), square);
        let big = vec![[-5000 * f, -5000 * f], [5000 * f, -5000 * f], [0, 5000 * f]];
        let c = cut(&big, [-f, -f, 4 * f, 4 * f]);
        assert!(c
            .iter()
            .all(|p| p[0] >= -f && p[0] <= 4 * f && p[1] >= -f && p[1] <= 4 * f));
    }
}
