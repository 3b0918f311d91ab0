//! Line algorithms of the CPU oracle.
//!
//! Every algorithm is half-open (the `to` pixel is never drawn) and emits its
//! pixels in order from `from` to `to`, unclipped. The float algorithms are
//! written as a sequence of single IEEE f32 operations (no fused
//! multiply-add, no wider intermediates) so that the compute shaders, with
//! `precise`, repeat them bit for bit; the only f32 operation a Vulkan
//! implementation need not round correctly is division, so every quotient
//! here is of two integers and the shaders compute it exactly with
//! [`div_rn`]'s integer algorithm.
//!
//! [`LineAlgorithm::Bresenham`] reproduces lavapipe's (Mesa 22.3.6 llvmpipe)
//! Bresenham line: the float set-up of `try_setup_line` is repeated operation
//! for operation to get the same fixed-point parallelogram, and the pixels
//! inside its four integer edge functions are then walked one major-axis step
//! at a time, the edge functions themselves serving as the decision variable.
//! Two details of that Mesa version decide pixels and differ from later Mesa:
//! its end-point tests drop the start pixel of y-major lines going up, and
//! its `util_iround` rounds ties away from zero. Both were checked against
//! lavapipe itself (the graphics path), ties and far-from-origin lines
//! included.

use crate::constants::FIXED_ONE;
use crate::scene::{Line, LineAlgorithm};

/// Every pixel `line` covers, in order from start to end, unclipped.
pub fn line_pixels(line: &Line, out: &mut impl FnMut(i32, i32)) {
    match line.algorithm {
        LineAlgorithm::Bresenham => lavapipe_bresenham(line.from, line.to, out),
        LineAlgorithm::BresenhamClassic => classic_bresenham(line.from, line.to, out),
        LineAlgorithm::BresenhamFloat => float_bresenham(line.from, line.to, out),
        LineAlgorithm::Dda => dda(line.from, line.to, out),
    }
}

/// The line in major/minor terms: `major` is 0 for x-major (ties go to x).
struct Axes {
    major: usize,
    /// |delta| along the major and minor axes.
    dmaj: i32,
    dmin: i32,
    /// Step direction (+-1) along the major and minor axes.
    smaj: i32,
    smin: i32,
}

fn axes(from: [i32; 2], to: [i32; 2]) -> Axes {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let major = usize::from(dx.abs() < dy.abs());
    let d = [dx, dy];
    let (dmaj, dmin) = (d[major], d[1 - major]);
    Axes {
        major,
        dmaj: dmaj.abs(),
        dmin: dmin.abs(),
        smaj: if dmaj < 0 { -1 } else { 1 },
        smin: if dmin < 0 { -1 } else { 1 },
    }
}

/// Emits (major, minor) as (x, y).
fn plot(major: usize, a: i32, b: i32, out: &mut impl FnMut(i32, i32)) {
    if major == 0 {
        out(a, b)
    } else {
        out(b, a)
    }
}

/// Textbook integer Bresenham: E = -dmaj; per step E += 2 dmin; E >= 0 steps.
fn classic_bresenham(from: [i32; 2], to: [i32; 2], out: &mut impl FnMut(i32, i32)) {
    let a = axes(from, to);
    let (mut p, mut q) = (from[a.major], from[1 - a.major]);
    let mut e = -i64::from(a.dmaj);
    for _ in 0..a.dmaj {
        plot(a.major, p, q, out);
        e += 2 * i64::from(a.dmin);
        if e >= 0 {
            q += a.smin;
            e -= 2 * i64::from(a.dmaj);
        }
        p += a.smaj;
    }
}

/// Bresenham with an f32 error term: e += |m|; e >= 0.5 steps, e -= 1.
fn float_bresenham(from: [i32; 2], to: [i32; 2], out: &mut impl FnMut(i32, i32)) {
    let a = axes(from, to);
    if a.dmaj == 0 {
        return;
    }
    let m = a.dmin as f32 / a.dmaj as f32;
    let (mut p, mut q) = (from[a.major], from[1 - a.major]);
    let mut e = 0.0f32;
    for _ in 0..a.dmaj {
        plot(a.major, p, q, out);
        e += m;
        if e >= 0.5 {
            q += a.smin;
            e -= 1.0;
        }
        p += a.smaj;
    }
}

/// DDA: minor starts at the start's minor coordinate, += m per step (f32),
/// pixel = floor(minor + 0.5).
fn dda(from: [i32; 2], to: [i32; 2], out: &mut impl FnMut(i32, i32)) {
    let a = axes(from, to);
    if a.dmaj == 0 {
        return;
    }
    let m = (a.smin * a.dmin) as f32 / a.dmaj as f32;
    let mut p = from[a.major];
    let mut minor = from[1 - a.major] as f32;
    for _ in 0..a.dmaj {
        plot(a.major, p, (minor + 0.5).floor() as i32, out);
        minor += m;
        p += a.smaj;
    }
}

/// `n / d` rounded to nearest-even f32, computed with integers only.
///
/// The compute shaders use this algorithm instead of GLSL `/`, which Vulkan
/// allows to be off by 2.5 ULP; tests check it equals IEEE division.
/// Requires `d != 0` and |n|, |d| < 2^24.
pub fn div_rn(n: i32, d: i32) -> f32 {
    debug_assert!(d != 0 && n.unsigned_abs() < 1 << 24 && d.unsigned_abs() < 1 << 24);
    let negative = (n < 0) != (d < 0);
    if n == 0 {
        return if negative { -0.0 } else { 0.0 };
    }
    let (a, b) = (i64::from(n.unsigned_abs()), i64::from(d.unsigned_abs()));
    // Scale a by 2^k (0 <= k <= 47) so the quotient has exactly 24 bits.
    let msb = |v: i64| 63 - v.leading_zeros() as i32;
    let mut k = 23 + msb(b) - msb(a);
    if a << k < b << 23 {
        k += 1;
    }
    let mut q = (a << k) / b;
    let r = (a << k) - q * b;
    if 2 * r > b || (2 * r == b && q & 1 == 1) {
        q += 1;
    }
    // q <= 2^24 and 2^-k are exact f32 values, and so is their product.
    let v = q as f32 * f32::from_bits(((127 - k) as u32) << 23);
    if negative {
        -v
    } else {
        v
    }
}

/// lavapipe's parallelogram: 4 integer edge functions. A sample at fixed
/// point (X, Y) = (256 px, 256 py) is inside when, for every i,
/// `c[i] - dcdx[i] * X + dcdy[i] * Y > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinePlanes {
    /// Whether |dx| >= |dy| (then planes 1 and 3 are the vertical ends).
    pub x_major: bool,
    pub c: [i64; 4],
    pub dcdx: [i64; 4],
    pub dcdy: [i64; 4],
    /// The corners, fixed point, pixel offset already subtracted.
    pub x: [i32; 4],
    pub y: [i32; 4],
}

impl LinePlanes {
    /// The edge function of plane `i` at pixel (px, py).
    pub fn eval(&self, i: usize, px: i64, py: i64) -> i64 {
        let f = i64::from(FIXED_ONE);
        self.c[i] - self.dcdx[i] * px * f + self.dcdy[i] * py * f
    }

    /// Whether pixel (px, py) is inside all four planes.
    pub fn covers(&self, px: i64, py: i64) -> bool {
        (0..4).all(|i| self.eval(i, px, py) > 0)
    }
}

/// `util_iround(FIXED_ONE * a)`. On x86-64 Mesa's `util_iround` is not
/// round-half-to-even but `(int)(f + 0.5f)` (`f - 0.5f` below zero): ties
/// round away from zero, after an f32 addition of its own.
fn subpixel_snap(a: f32) -> i32 {
    let f = FIXED_ONE as f32 * a;
    if f >= 0.0 {
        (f + 0.5) as i32
    } else {
        (f - 0.5) as i32
    }
}

fn fracf(f: f32) -> f32 {
    f - f.floor()
}

/// Repeats lavapipe's `try_setup_line` (Mesa 22.3.6) for a 1-pixel
/// Bresenham line (`rectangular_lines` off, `pixel_offset` 0.5,
/// `bottom_edge_rule` 0) on framebuffer-space vertices `v1`, `v2`. `None`
/// for a zero-length line.
///
/// Each statement is one f32 operation in the driver's order; Rust never
/// fuses or widens them, so ties fall exactly where the driver's do. (The
/// driver writes some constants as doubles, e.g. `-x1diff + 0.5`; each such
/// expression is exact in double and rounded to float once, which is the
/// f32 operation.)
///
/// In this Mesa version the "are we already drawing the end point" tests
/// use the float signs of the end offsets, so with end points on pixel
/// centres (all offsets 0) the start pixel of a y-major line going up
/// (dy < 0) is not drawn, nor is the end pixel of any line.
// The branches mirror the driver's one for one, on purpose.
#[allow(clippy::if_same_then_else, clippy::manual_range_contains)]
pub fn lavapipe_line_planes(v1: [f32; 2], v2: [f32; 2]) -> Option<LinePlanes> {
    let sign = |v: f32| v >= 0.0;
    let pixel_offset = 0.5f32;
    let half_width = FIXED_ONE / 2; // fixed_width / 2 for width 1

    let dx = v1[0] - v2[0];
    let dy = v1[1] - v2[1];
    let area = dx * dx + dy * dy;
    if area == 0.0 {
        return None;
    }

    let x1diff = v1[0] - v1[0].floor() - 0.5;
    let y1diff = v1[1] - v1[1].floor() - 0.5;
    let mut x2diff = v2[0] - v2[0].floor() - 0.5;
    let mut y2diff = v2[1] - v2[1].floor() - 0.5;
    // (x1diff etc. stay bound to the original v1/v2 through the swap below.)
    let (mut x_offset, mut y_offset) = (0.0f32, 0.0f32);
    let (mut x_offset_end, mut y_offset_end) = (0.0f32, 0.0f32);
    let (mut a, mut b) = (v1, v2);

    let x_major = dx.abs() >= dy.abs();
    if x_major {
        let dydx = dy / dx;
        if y2diff == -0.5 && dy < 0.0 {
            y2diff = 0.5;
        }
        // Diamond-exit tests for the two end points.
        let draw_start = if x1diff.abs() + y1diff.abs() < 0.5 {
            true
        } else if sign(x1diff) == sign(-dx) {
            false
        } else if sign(-y1diff) != sign(dy) {
            true
        } else {
            let yi = fracf(v1[1]) + x1diff * dydx;
            yi < 1.0 && yi > 0.0
        };
        let draw_end = if x2diff.abs() + y2diff.abs() < 0.5 {
            false
        } else if sign(x2diff) != sign(-dx) {
            false
        } else if sign(-y2diff) == sign(dy) {
            true
        } else {
            let yi = fracf(v2[1]) + x2diff * dydx;
            yi < 1.0 && yi > 0.0
        };
        // Whether the plane test alone would draw them.
        let will_draw_start = sign(-x1diff) != sign(dx);
        let will_draw_end = sign(x2diff) == sign(-dx) || x2diff == 0.0;
        // Where they disagree, shift that end's plane by half a pixel.
        if dx < 0.0 {
            std::mem::swap(&mut a, &mut b);
            if will_draw_start != draw_start {
                x_offset_end = -x1diff - 0.5;
                y_offset_end = x_offset_end * dydx;
            }
            if will_draw_end != draw_end {
                x_offset = -x2diff - 0.5;
                y_offset = x_offset * dydx;
            }
        } else {
            if will_draw_start != draw_start {
                x_offset = -x1diff + 0.5;
                y_offset = x_offset * dydx;
            }
            if will_draw_end != draw_end {
                x_offset_end = -x2diff + 0.5;
                y_offset_end = x_offset_end * dydx;
            }
        }
    } else {
        let dxdy = dx / dy;
        if x2diff == -0.5 && dx < 0.0 {
            x2diff = 0.5;
        }
        let draw_start = if x1diff.abs() + y1diff.abs() < 0.5 {
            true
        } else if sign(-y1diff) == sign(dy) {
            false
        } else if sign(x1diff) != sign(-dx) {
            true
        } else {
            let xi = fracf(v1[0]) + y1diff * dxdy;
            xi < 1.0 && xi > 0.0
        };
        let draw_end = if x2diff.abs() + y2diff.abs() < 0.5 {
            false
        } else if sign(-y2diff) != sign(dy) {
            false
        } else if sign(x2diff) == sign(-dx) {
            true
        } else {
            let xi = fracf(v2[0]) + y2diff * dxdy;
            xi < 1.0 && xi >= 0.0
        };
        let will_draw_start = sign(y1diff) == sign(dy);
        let will_draw_end = sign(-y2diff) == sign(dy) || y2diff == 0.0;
        if dy > 0.0 {
            std::mem::swap(&mut a, &mut b);
            if will_draw_start != draw_start {
                y_offset_end = -y1diff + 0.5;
                x_offset_end = y_offset_end * dxdy;
            }
            if will_draw_end != draw_end {
                y_offset = -y2diff + 0.5;
                x_offset = y_offset * dxdy;
            }
        } else {
            if will_draw_start != draw_start {
                y_offset = -y1diff - 0.5;
                x_offset = y_offset * dxdy;
            }
            if will_draw_end != draw_end {
                y_offset_end = -y2diff - 0.5;
                x_offset_end = y_offset_end * dxdy;
            }
        }
    }

    // The shifted end points in fixed point; the band is one pixel thick
    // along the minor axis.
    let xa = subpixel_snap(a[0] + x_offset - pixel_offset);
    let xb = subpixel_snap(b[0] + x_offset_end - pixel_offset);
    let ya = subpixel_snap(a[1] + y_offset - pixel_offset);
    let yb = subpixel_snap(b[1] + y_offset_end - pixel_offset);
    let (hw, x, y) = (half_width, [xa, xb, xb, xa], [ya, yb, yb, ya]);
    let (x, y) = if x_major {
        (x, [y[0] - hw, y[1] - hw, y[2] + hw, y[3] + hw])
    } else {
        ([x[0] - hw, x[1] - hw, x[2] + hw, x[3] + hw], y)
    };

    let mut p = LinePlanes {
        x_major,
        c: [0; 4],
        dcdx: [0; 4],
        dcdy: [0; 4],
        x,
        y,
    };
    for i in 0..4 {
        let j = (i + 1) % 4;
        let dcdx = i64::from(y[i]) - i64::from(y[j]);
        let dcdy = i64::from(x[i]) - i64::from(x[j]);
        let mut c = dcdx * i64::from(x[i]) - dcdy * i64::from(y[i]);
        // Top-left rule: left edges and flat top edges are inclusive.
        if dcdx < 0 || (dcdx == 0 && dcdy > 0) {
            c += 1;
        }
        p.c[i] = c;
        p.dcdx[i] = dcdx;
        p.dcdy[i] = dcdy;
    }
    Some(p)
}

/// The four planes in major/minor terms: the edge function of plane i at
/// (major t, minor u) is `c[i] + kmaj[i] * 256 t + kmin[i] * 256 u`.
struct AxisPlanes {
    c: [i64; 4],
    kmaj: [i64; 4],
    kmin: [i64; 4],
}

impl AxisPlanes {
    fn new(p: &LinePlanes) -> Self {
        let (mut kmaj, mut kmin) = ([0; 4], [0; 4]);
        for i in 0..4 {
            let (kx, ky) = (-p.dcdx[i], p.dcdy[i]);
            (kmaj[i], kmin[i]) = if p.x_major { (kx, ky) } else { (ky, kx) };
        }
        AxisPlanes { c: p.c, kmaj, kmin }
    }
}

/// Smallest integer t with `c + k * 256 t > 0`, for k > 0.
fn first_above(c: i64, k: i64) -> i64 {
    (-c).div_euclid(k * i64::from(FIXED_ONE)) + 1
}

/// Largest integer t with `c + k * 256 t > 0`, for k < 0.
fn last_above(c: i64, k: i64) -> i64 {
    (c - 1).div_euclid(-k * i64::from(FIXED_ONE))
}

/// The range of major-axis indices the two end planes (1 and 3) admit.
fn major_range(ap: &AxisPlanes) -> Option<(i64, i64)> {
    let (mut lo, mut hi) = (i64::MIN, i64::MAX);
    for i in [1, 3] {
        // End planes are perpendicular to the major axis.
        debug_assert_eq!(ap.kmin[i], 0);
        let k = ap.kmaj[i];
        if k > 0 {
            lo = lo.max(first_above(ap.c[i], k));
        } else if k < 0 {
            hi = hi.min(last_above(ap.c[i], k));
        } else if ap.c[i] <= 0 {
            return None;
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Walks the pixels inside `p` one major-axis step at a time, from the end
/// whose major index is `start_major` towards the other. The side planes 0
/// and 2 are parallel and one pixel apart along the minor axis, so each step
/// holds exactly one pixel; their values are the decision variables.
pub fn walk_planes(p: &LinePlanes, start_major: i64, out: &mut impl FnMut(i32, i32)) {
    let ap = AxisPlanes::new(p);
    let Some((lo, hi)) = major_range(&ap) else {
        return;
    };
    let f = i64::from(FIXED_ONE);
    // Plane 0 bounds the minor axis from below and plane 2 from above
    // (for any non-empty range; see the corners set up above).
    debug_assert!(ap.kmin[0] > 0 && ap.kmin[2] < 0);
    let (t0, step) = if (start_major - lo).abs() <= (start_major - hi).abs() {
        (lo, 1)
    } else {
        (hi, -1)
    };
    let mut t = t0;
    let mut e0 = ap.c[0] + ap.kmaj[0] * f * t;
    let mut e2 = ap.c[2] + ap.kmaj[2] * f * t;
    // Exact division once, at the first step.
    let mut u = first_above(e0, ap.kmin[0]);
    e0 += ap.kmin[0] * f * u;
    e2 += ap.kmin[2] * f * u;
    let (dmaj0, dmaj2) = (ap.kmaj[0] * f * step, ap.kmaj[2] * f * step);
    let (dmin0, dmin2) = (ap.kmin[0] * f, ap.kmin[2] * f);
    loop {
        debug_assert!(e0 > 0 && e2 > 0, "band is not one pixel thick");
        plot(usize::from(!p.x_major), t as i32, u as i32, out);
        if t == if step > 0 { hi } else { lo } {
            break;
        }
        t += step;
        e0 += dmaj0;
        e2 += dmaj2;
        while e0 <= 0 {
            u += 1;
            e0 += dmin0;
            e2 += dmin2;
        }
        while e2 <= 0 {
            u -= 1;
            e0 -= dmin0;
            e2 -= dmin2;
        }
    }
}

/// lavapipe's Bresenham line between pixel indices: vertices at the pixel
/// centres, as the graphics path feeds them.
fn lavapipe_bresenham(from: [i32; 2], to: [i32; 2], out: &mut impl FnMut(i32, i32)) {
    let v = |p: [i32; 2]| [p[0] as f32 + 0.5, p[1] as f32 + 0.5];
    if let Some(planes) = lavapipe_line_planes(v(from), v(to)) {
        let start = if planes.x_major { from[0] } else { from[1] };
        walk_planes(&planes, i64::from(start), out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn pixels(algorithm: LineAlgorithm, from: [i32; 2], to: [i32; 2]) -> Vec<[i32; 2]> {
        let line = Line {
            from,
            to,
            algorithm,
            color: [255; 3],
        };
        let mut v = Vec::new();
        line_pixels(&line, &mut |x, y| v.push([x, y]));
        v
    }

    /// Whether lavapipe drops the start pixel: y-major lines going up.
    fn lavapipe_skips_start(algorithm: LineAlgorithm, from: [i32; 2], to: [i32; 2]) -> bool {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        algorithm == LineAlgorithm::Bresenham && dy < 0 && dy.abs() > dx.abs()
    }

    /// Every algorithm: one pixel per major step, starting at `from` (one
    /// step on where lavapipe skips it), each step a king move towards `to`,
    /// never reaching `to`, ending next to it.
    fn check_shape(algorithm: LineAlgorithm, from: [i32; 2], to: [i32; 2]) {
        let v = pixels(algorithm, from, to);
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let skip = usize::from(lavapipe_skips_start(algorithm, from, to));
        let n = dx.abs().max(dy.abs()) as usize - skip;
        let msg = format!("{algorithm:?} {from:?}->{to:?}: {v:?}");
        assert_eq!(v.len(), n, "{msg}");
        if n == 0 {
            return;
        }
        if skip == 0 {
            assert_eq!(v[0], from, "{msg}");
        } else {
            assert_eq!(v[0][1], from[1] - 1, "{msg}");
            assert!((v[0][0] - from[0]).abs() <= 1, "{msg}");
        }
        let last = v[n - 1];
        let d = (last[0] - to[0]).abs().max((last[1] - to[1]).abs());
        assert_eq!(d, 1, "{msg}");
        for w in v.windows(2) {
            let (sx, sy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            assert!(sx.abs() <= 1 && sy.abs() <= 1 && (sx, sy) != (0, 0));
            assert!(sx * dx >= 0 && sy * dy >= 0, "{msg}");
        }
        assert!(!v.contains(&to));
    }

    #[test]
    fn all_octants_every_algorithm() {
        for algorithm in LineAlgorithm::ALL {
            for dx in -13..=13 {
                for dy in -13..=13 {
                    check_shape(algorithm, [3, -4], [3 + dx, -4 + dy]);
                    check_shape(algorithm, [1000, 517], [1000 + 7 * dx, 517 + 5 * dy]);
                }
            }
        }
    }

    #[test]
    fn simple_lines() {
        for algorithm in LineAlgorithm::ALL {
            let h: Vec<_> = (2..9).map(|x| [x, 5]).collect();
            assert_eq!(pixels(algorithm, [2, 5], [9, 5]), h, "{algorithm:?}");
            let h: Vec<_> = (3..=9).rev().map(|x| [x, 5]).collect();
            assert_eq!(pixels(algorithm, [9, 5], [2, 5]), h, "{algorithm:?}");
            let v: Vec<_> = (-3..4).map(|y| [7, y]).collect();
            assert_eq!(pixels(algorithm, [7, -3], [7, 4]), v, "{algorithm:?}");
            // Going up, lavapipe's Bresenham also drops the start pixel.
            let top = if algorithm == LineAlgorithm::Bresenham {
                3
            } else {
                4
            };
            let v: Vec<_> = (-2..=top).rev().map(|y| [7, y]).collect();
            assert_eq!(pixels(algorithm, [7, 4], [7, -3]), v, "{algorithm:?}");
            let d: Vec<_> = (0..6).map(|i| [10 - i, 20 + i]).collect();
            assert_eq!(pixels(algorithm, [10, 20], [4, 26]), d, "{algorithm:?}");
            assert!(pixels(algorithm, [4, 4], [4, 4]).is_empty());
            assert_eq!(pixels(algorithm, [4, 4], [5, 5]), vec![[4, 4]]);
        }
    }

    /// The true minor pixel at major step i, rounding ties towards `to`,
    /// and whether it was a tie (exactly between two pixel centres).
    fn exact_minor(from: [i32; 2], to: [i32; 2], i: i32) -> (i32, bool) {
        let a = axes(from, to);
        // floor(i m + 1/2) with m = dmin / dmaj, in integers.
        let (num, den) = (2 * i * a.dmin + a.dmaj, 2 * a.dmaj);
        let minor = from[1 - a.major] + a.smin * num.div_euclid(den);
        (minor, num % den == 0)
    }

    #[test]
    fn classic_matches_exact_rounding_and_ties_step() {
        for dx in -20..=20 {
            for dy in -20..=20 {
                let (from, to) = ([0, 0], [dx, dy]);
                let v = pixels(LineAlgorithm::BresenhamClassic, from, to);
                let a = axes(from, to);
                for (i, p) in v.iter().enumerate() {
                    // Ties step towards `to` (E >= 0), i.e. round half away
                    // from the start: floor(i m + 1/2) in the step direction.
                    let (minor, _) = exact_minor(from, to, i as i32);
                    assert_eq!(p[1 - a.major], minor, "{from:?}->{to:?} step {i}");
                    assert_eq!(p[a.major], a.smaj * i as i32);
                }
            }
        }
        // Slope exactly 1/2 and 1/4: ties at every odd (second) step.
        let v = pixels(LineAlgorithm::BresenhamClassic, [0, 0], [6, 3]);
        assert_eq!(v, [[0, 0], [1, 1], [2, 1], [3, 2], [4, 2], [5, 3]]);
        let v = pixels(LineAlgorithm::BresenhamClassic, [0, 0], [-6, -3]);
        assert_eq!(
            v,
            [[0, 0], [-1, -1], [-2, -1], [-3, -2], [-4, -2], [-5, -3]]
        );
        let v = pixels(LineAlgorithm::BresenhamClassic, [0, 0], [3, -6]);
        assert_eq!(v, [[0, 0], [1, -1], [1, -2], [2, -3], [2, -4], [3, -5]]);
        let v = pixels(LineAlgorithm::BresenhamClassic, [0, 0], [8, 2]);
        assert_eq!(v[2], [2, 1]);
    }

    #[test]
    fn float_algorithms_agree_with_classic_away_from_ties() {
        for dx in -40..=40 {
            for dy in -40..=40 {
                let (from, to) = ([5, 9], [5 + dx, 9 + dy]);
                let c = pixels(LineAlgorithm::BresenhamClassic, from, to);
                for algorithm in [LineAlgorithm::BresenhamFloat, LineAlgorithm::Dda] {
                    let v = pixels(algorithm, from, to);
                    for (i, (p, q)) in v.iter().zip(&c).enumerate() {
                        if !exact_minor(from, to, i as i32).1 {
                            assert_eq!(p, q, "{algorithm:?} {from:?}->{to:?} step {i}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn float_algorithms_at_ties() {
        // Slope 1/2: e reaches exactly 0.5 (steps); DDA's minor + 0.5 is
        // exactly k + 1 (floor gives k + 1): both round ties up the minor axis.
        let up = [[0, 0], [1, 1], [2, 1], [3, 2]];
        assert_eq!(pixels(LineAlgorithm::BresenhamFloat, [0, 0], [4, 2]), up);
        assert_eq!(pixels(LineAlgorithm::Dda, [0, 0], [4, 2]), up);
        // Going towards -y, the float Bresenham still steps towards `to`,
        // but DDA's floor(minor + 0.5) rounds the tie towards +y.
        let down = [[0, 0], [1, -1], [2, -1], [3, -2]];
        assert_eq!(pixels(LineAlgorithm::BresenhamFloat, [0, 0], [4, -2]), down);
        assert_eq!(
            pixels(LineAlgorithm::Dda, [0, 0], [4, -2]),
            [[0, 0], [1, 0], [2, -1], [3, -1]]
        );
    }

    #[test]
    fn div_rn_is_ieee_division() {
        let check = |n: i32, d: i32| {
            let want = n as f32 / d as f32;
            assert_eq!(div_rn(n, d).to_bits(), want.to_bits(), "{n}/{d}");
        };
        for n in -300..=300 {
            for d in -300..=300 {
                if d != 0 {
                    check(n, d);
                }
            }
        }
        let mut rng = Pcg64::seed_from_u64(7);
        for _ in 0..200_000 {
            let n = rng.random_range(-(1 << 23)..(1 << 23));
            let d = rng.random_range(1..(1 << 23)) * if rng.random() { 1 } else { -1 };
            check(n, d);
        }
        check((1 << 24) - 1, 1);
        check(1, (1 << 24) - 1);
    }

    fn brute_force(p: &LinePlanes) -> Vec<[i32; 2]> {
        let (x0, x1) = (*p.x.iter().min().unwrap(), *p.x.iter().max().unwrap());
        let (y0, y1) = (*p.y.iter().min().unwrap(), *p.y.iter().max().unwrap());
        let mut v = Vec::new();
        for py in (y0 >> 8) - 1..=(y1 >> 8) + 1 {
            for px in (x0 >> 8) - 1..=(x1 >> 8) + 1 {
                if p.covers(i64::from(px), i64::from(py)) {
                    v.push([px, py]);
                }
            }
        }
        v.sort();
        v
    }

    #[test]
    fn lavapipe_walk_equals_brute_force_planes() {
        let mut rng = Pcg64::seed_from_u64(11);
        let check = |from: [i32; 2], to: [i32; 2]| {
            let mut v = pixels(LineAlgorithm::Bresenham, from, to);
            v.sort();
            let v2 = |p: [i32; 2]| [p[0] as f32 + 0.5, p[1] as f32 + 0.5];
            let want = lavapipe_line_planes(v2(from), v2(to))
                .map(|p| brute_force(&p))
                .unwrap_or_default();
            assert_eq!(v, want, "{from:?}->{to:?}");
        };
        for dx in -31..=31 {
            for dy in -31..=31 {
                check([500, 300], [500 + dx, 300 + dy]);
            }
        }
        // Anywhere in the coordinate range; short lines, and a few long ones
        // (the brute force is quadratic in length).
        for i in 0..3000 {
            let len = if i % 100 == 0 { 1500 } else { 60 };
            let from = [rng.random_range(-8192..8192), rng.random_range(-8192..8192)];
            let to = [
                from[0] + rng.random_range(-len..=len),
                from[1] + rng.random_range(-len..=len),
            ];
            check(from, to);
        }
    }

    #[test]
    fn lavapipe_walk_on_subpixel_vertices_equals_brute_force() {
        // The set-up's general branches (end points off pixel centres).
        let mut rng = Pcg64::seed_from_u64(12);
        for _ in 0..20_000 {
            let mut q = || rng.random_range(-4000..4000) as f32 / 16.0;
            let (v1, v2) = ([q(), q()], [q(), q()]);
            let Some(p) = lavapipe_line_planes(v1, v2) else {
                continue;
            };
            let mut v = Vec::new();
            let start = if p.x_major { v1[0] } else { v1[1] };
            walk_planes(&p, (start - 0.5).round() as i64, &mut |x, y| v.push([x, y]));
            v.sort();
            assert_eq!(v, brute_force(&p), "{v1:?}->{v2:?}");
        }
    }

    #[test]
    fn lavapipe_sign_convention() {
        // Horizontal (2,5)->(9,5): inside is c - dcdx X + dcdy Y > 0.
        let p = lavapipe_line_planes([2.5, 5.5], [9.5, 5.5]).unwrap();
        let want: Vec<_> = (2..9).map(|x| [x, 5]).collect();
        assert_eq!(brute_force(&p), want);
        assert_eq!(pixels(LineAlgorithm::Bresenham, [2, 5], [9, 5]), want);
    }

    /// Lines with no tie equal the classic Bresenham, less the start pixel
    /// of y-major lines going up: DESIGN.md's lavapipe measurements.
    #[test]
    fn lavapipe_equals_classic_without_ties() {
        let (mut skipped, mut ties) = (0, 0);
        for dx in -31i32..=31 {
            for dy in -31i32..=31 {
                let (from, to) = ([600, 400], [600 + dx, 400 + dy]);
                let n = dx.abs().max(dy.abs());
                let skip = usize::from(lavapipe_skips_start(LineAlgorithm::Bresenham, from, to));
                skipped += skip;
                if (1..n).any(|i| exact_minor(from, to, i).1) {
                    ties += 1;
                    continue;
                }
                let c = pixels(LineAlgorithm::BresenhamClassic, from, to);
                let l = pixels(LineAlgorithm::Bresenham, from, to);
                assert_eq!(c.get(skip..).unwrap_or_default(), l, "{from:?}->{to:?}");
            }
        }
        assert_eq!((skipped, ties), (961, 1240));
    }

    /// Ties measured on lavapipe far from the origin, where the f32 set-up
    /// rounds: the end plane's corner lands exactly on a 1/512 boundary and
    /// util_iround rounds it up (round-half-even would round it down).
    #[test]
    fn lavapipe_far_tie_follows_util_iround() {
        // 4301 + 884/2048, an f32 whose 256 multiple is exactly 1101166.5.
        assert_eq!(subpixel_snap(4301.0 + 884.0 / 2048.0), 1101167);
        assert_eq!(subpixel_snap(-0.001953125), -1);
        assert_eq!(subpixel_snap(2.5 / 256.0), 3);
        let v = pixels(LineAlgorithm::Bresenham, [4320, 288], [4301, 266]);
        assert!(v.contains(&[4311, 277]) && !v.contains(&[4310, 277]));
        let v = pixels(LineAlgorithm::Bresenham, [4448, 416], [4435, 398]);
        assert!(v.contains(&[4442, 407]) && !v.contains(&[4441, 407]));
    }
}
