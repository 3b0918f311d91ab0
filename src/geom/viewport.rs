//! Window to viewport for 2D scenes, and the polygon clip that goes with it.
//!
//! A 2D scene may be written in world coordinates: a window
//! `[u_min, v_min, u_max, v_max]` (y up) is mapped onto a viewport rectangle
//! of the target (pixels, y down) by `x = A u + T`, with
//! `A = diag(W / Δu, -H / Δv)`. [`WindowMap::map`] evaluates it as
//! `X + W (u - u_min) / Δu` so that the window's corners land on the
//! viewport's corners exactly, not within rounding.
//!
//! Polygons are clipped after the mapping, in the target's fixed-point
//! coordinates, by Sutherland-Hodgman ([`clip_polygon_to_pixels`]). Why
//! there and why this form: it walks each polygon's closed vertex loop
//! (last point back to the first included) against one boundary at a time
//! and puts a vertex on the boundary wherever the outline crosses it, so
//! the result is one closed loop again and fills correctly. The naive form,
//! clipping each edge on its own as a line (Cohen-Sutherland), keeps the
//! pieces inside but drops the parts of the outline that run along the
//! window, so the outline comes back open and a fill of it leaks or
//! vanishes. Here, in addition, each new vertex is the last fixed-point
//! point of its edge that lies just outside the boundary's first row or
//! column of pixel centres, exactly on the edge, rather than a rounded
//! intersection. So every edge of the result is a piece of an original edge
//! and everything that changed lies outside the pixels kept: the clipped
//! polygon covers exactly the pixels of the unclipped one inside the
//! viewport (the scene's scissor cuts the thin margin outside).

use glam::DVec2;

use crate::constants::FIXED_ONE;

/// A world window mapped onto a viewport of the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowMap {
    /// `[u_min, v_min, u_max, v_max]`, finite, `u_min < u_max`, `v_min < v_max`.
    pub window: [f64; 4],
    /// `[x, y, width, height]` in pixels.
    pub viewport: [u32; 4],
}

impl WindowMap {
    /// The target point (pixels, y down; pixel (i, j) spans [i, i + 1) x
    /// [j, j + 1)) of world point `p`.
    pub fn map(&self, p: DVec2) -> DVec2 {
        let [u0, v0, u1, v1] = self.window;
        let [x, y, w, h] = self.viewport.map(f64::from);
        DVec2::new(
            x + w * ((p.x - u0) / (u1 - u0)),
            y + h * ((v1 - p.y) / (v1 - v0)),
        )
    }

    /// The mapping as the course writes it: `(A, T)` with `x = A u + T`,
    /// `A` diagonal (returned as its two entries).
    pub fn affine(&self) -> (DVec2, DVec2) {
        let [u0, v0, u1, v1] = self.window;
        let [x, y, w, h] = self.viewport.map(f64::from);
        let a = DVec2::new(w / (u1 - u0), -h / (v1 - v0));
        (a, DVec2::new(x - a.x * u0, y - a.y * v1))
    }

    /// The window as a Cohen-Sutherland rectangle (world coordinates).
    pub fn window_rect(&self) -> crate::geom::Rect {
        let [x0, y0, x1, y1] = self.window;
        crate::geom::Rect { x0, y0, x1, y1 }
    }

    /// The viewport as a scene clip rectangle `[x0, y0, x1, y1)`.
    pub fn clip(&self) -> [u32; 4] {
        let [x, y, w, h] = self.viewport;
        [x, y, x + w, y + h]
    }
}

/// Which half-plane a clip stage keeps: coordinate `axis` of a point,
/// times `sign`, at least `bound` (fixed point).
#[derive(Clone, Copy)]
struct Keep {
    axis: usize,
    sign: i64,
    bound: i64,
}

impl Keep {
    fn value(&self, p: [i64; 2]) -> i64 {
        self.sign * p[self.axis]
    }

    fn inside(&self, p: [i64; 2]) -> bool {
        self.value(p) >= self.bound
    }

    /// The fixed-point point of segment `out -> inside` that lies exactly
    /// on it, outside, and nearest the inside end.
    fn crossing(&self, out: [i64; 2], inside: [i64; 2]) -> [i64; 2] {
        let d = [inside[0] - out[0], inside[1] - out[1]];
        let g = gcd(d[0].unsigned_abs(), d[1].unsigned_abs()) as i64;
        let step = [d[0] / g, d[1] / g];
        // value(out) < bound <= value(inside), so the step along the axis
        // is positive; t < (bound - value(out)) / s keeps the point outside.
        let s = self.sign * step[self.axis];
        let t = (self.bound - 1 - self.value(out)).div_euclid(s);
        [out[0] + t * step[0], out[1] + t * step[1]]
    }
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Sutherland-Hodgman against the pixel rectangle `[x0, y0, x1, y1)`
/// (pixels) of a closed polygon in fixed point (`FIXED_ONE` per pixel). The
/// result is closed, its edges are pieces of the input's edges, and its
/// vertices lie inside or just outside the rectangle's pixel centres (see
/// the module docs); fewer than 3 points when nothing of it is left. A
/// polygon wholly inside the rectangle (its edges included) is returned
/// as it is.
pub fn clip_polygon_to_pixels(points: &[[i64; 2]], rect: [i64; 4]) -> Vec<[i64; 2]> {
    let one = i64::from(FIXED_ONE);
    let half = one / 2;
    let [x0, y0, x1, y1] = rect;
    // Trivially inside (the rectangle's own edges included): nothing to cut.
    let within = |p: &[i64; 2]| {
        (x0 * one..=x1 * one).contains(&p[0]) && (y0 * one..=y1 * one).contains(&p[1])
    };
    if points.iter().all(within) {
        return points.to_vec();
    }
    let stages = [
        Keep {
            axis: 0,
            sign: 1,
            bound: x0 * one + half,
        },
        Keep {
            axis: 0,
            sign: -1,
            bound: -((x1 - 1) * one + half),
        },
        Keep {
            axis: 1,
            sign: 1,
            bound: y0 * one + half,
        },
        Keep {
            axis: 1,
            sign: -1,
            bound: -((y1 - 1) * one + half),
        },
    ];
    let mut poly = points.to_vec();
    for keep in stages {
        poly = clip_stage(&poly, keep);
        if poly.len() < 3 {
            return Vec::new();
        }
    }
    poly
}

/// One Sutherland-Hodgman stage over the closed loop `poly`.
fn clip_stage(poly: &[[i64; 2]], keep: Keep) -> Vec<[i64; 2]> {
    let mut out: Vec<[i64; 2]> = Vec::with_capacity(poly.len() + 2);
    let mut push = |p: [i64; 2]| {
        if out.last() != Some(&p) {
            out.push(p);
        }
    };
    let Some(&last) = poly.last() else {
        return Vec::new();
    };
    let mut s = last;
    for &e in poly {
        match (keep.inside(s), keep.inside(e)) {
            (true, true) => push(e),
            (true, false) => push(keep.crossing(e, s)),
            (false, true) => {
                push(keep.crossing(s, e));
                push(e);
            }
            (false, false) => {}
        }
        s = e;
    }
    if out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_map_exactly() {
        let m = WindowMap {
            window: [-1.3, 0.1, 2.7, 5.9],
            viewport: [3, 5, 17, 11],
        };
        assert_eq!(m.map(DVec2::new(-1.3, 5.9)), DVec2::new(3.0, 5.0));
        assert_eq!(m.map(DVec2::new(2.7, 0.1)), DVec2::new(20.0, 16.0));
        assert_eq!(m.map(DVec2::new(-1.3, 0.1)), DVec2::new(3.0, 16.0));
        assert_eq!(m.map(DVec2::new(2.7, 5.9)), DVec2::new(20.0, 5.0));
        let (a, t) = m.affine();
        let p = DVec2::new(0.4, 2.2);
        assert!((a * p + t - m.map(p)).length() < 1e-12);
    }

    #[test]
    fn crossings_lie_on_the_edge_just_outside() {
        let keep = Keep {
            axis: 0,
            sign: 1,
            bound: 10 * 256 + 128,
        };
        let (out, inside) = ([0, 7], [30 * 256, 3 * 256 + 7]);
        let p = keep.crossing(out, inside);
        assert!(!keep.inside(p));
        // exactly on the segment: cross product zero
        let cross = (p[0] - out[0]) * (inside[1] - out[1]) - (p[1] - out[1]) * (inside[0] - out[0]);
        assert_eq!(cross, 0);
        // the next point of the edge along it is inside
        let g = gcd(30 * 256, 3 * 256) as i64;
        let next = [p[0] + 30 * 256 / g, p[1] + 3 * 256 / g];
        assert!(keep.inside(next));
    }

    #[test]
    fn a_polygon_inside_is_unchanged_and_one_outside_vanishes() {
        let sq = [[512, 512], [1024, 512], [1024, 1024], [512, 1024]];
        assert_eq!(clip_polygon_to_pixels(&sq, [0, 0, 8, 8]), sq.to_vec());
        assert!(clip_polygon_to_pixels(&sq, [5, 0, 8, 8]).is_empty());
    }
}
