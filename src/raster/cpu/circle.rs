//! Circles and arcs three ways, in the CPU oracle; `shaders/include/circle.glsl`
//! repeats them operation for operation.
//!
//! Why all in integers: the host does every floating-point step once
//! ([`setup`]: the arc's boundary directions, the DDA's start point and
//! step count), and both the oracle and the shader then run only integer
//! arithmetic, so they agree pixel for pixel.
//!
//! - `explicit`: for each column offset x in −r..=r, y = round(√(r² − x²))
//!   (an exact integer square root, rounded half up) and the pixels
//!   (x, ±y). One pixel per column, so where the curve is steeper than 1
//!   the column steps leave gaps: see [`explicit_gaps`].
//! - `dda`: Euler's method on x' = −y, y' = x from the arc's start point,
//!   step ε = 2^−n with 2^(n−1) <= r < 2^n (a shift), the position in
//!   fixed point with `CIRCLE_DDA_BITS` fractional bits, each step's pixel
//!   the position rounded half up. Each step multiplies the radius by
//!   √(1 + ε²), so a full turn ends about π ε r pixels outside.
//! - `midpoint`: the textbook midpoint circle, x from 0 while x <= y, the
//!   decision d = 1 − r, += 2x + 3 or += 2(x − y) + 5; each octant pixel is
//!   mirrored 8 ways.
//!
//! Arcs: a pixel offset p belongs to the arc when it lies in one of its (at
//! most 4) pieces of at most 90°, each bounded by integer directions d0, d1
//! (2^14 times the unit vectors): cross(d0, p) >= 0, cross(p, d1) >= 0 and
//! dot(d0, p) >= 0. `explicit` and `midpoint` keep the pixels of their full
//! circle that pass; `dda` steps from the start angle to the end instead.

use crate::constants::CIRCLE_DDA_BITS;
use crate::scene::{Circle, CircleAlgorithm};

/// Length of the arc boundary directions.
const DIR_ONE: f64 = 16384.0;

/// The host-computed inputs of one circle, shared by the oracle and the
/// compute pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CircleSetup {
    /// Pieces of the arc (0: the whole circle) and their boundaries.
    pub arcs: u32,
    pub dirs: [[i32; 2]; 5],
    /// DDA: start position (fixed point), step shift n and step count.
    pub dda_start: [i64; 2],
    pub dda_shift: u32,
    pub dda_steps: u32,
}

/// Euler steps per radian, 2^n with 2^(n−1) <= r < 2^n.
pub fn dda_shift(radius: i32) -> u32 {
    32 - (radius.max(1) as u32).leading_zeros()
}

pub fn setup(c: &Circle) -> CircleSetup {
    let (start, span) = match c.arc {
        Some([a, b]) if b - a < 360.0 => (a, b - a),
        Some([a, _]) => (a, 360.0),
        None => (0.0, 360.0),
    };
    let mut dirs = [[0; 2]; 5];
    let arcs = if span >= 360.0 {
        0
    } else {
        let pieces = (span / 90.0).ceil().clamp(1.0, 4.0) as usize;
        for (i, d) in dirs.iter_mut().enumerate().take(pieces + 1) {
            let deg = start + span * (i as f64 / pieces as f64);
            let (s, co) = deg.to_radians().sin_cos();
            *d = [(co * DIR_ONE).round() as i32, (s * DIR_ONE).round() as i32];
        }
        pieces as u32
    };
    let shift = dda_shift(c.radius);
    let fixed = f64::from(1u32 << CIRCLE_DDA_BITS);
    let (s, co) = start.to_radians().sin_cos();
    let r = f64::from(c.radius);
    let steps = (span.to_radians() * f64::from(1u32 << shift)).ceil() as u32;
    CircleSetup {
        arcs,
        dirs,
        dda_start: [
            (r * co * fixed).round() as i64,
            (r * s * fixed).round() as i64,
        ],
        dda_shift: shift,
        dda_steps: steps,
    }
}

/// Whether offset `p` lies on the arc of `s` (always, for a whole circle).
pub fn in_arc(s: &CircleSetup, p: [i32; 2]) -> bool {
    if s.arcs == 0 {
        return true;
    }
    let cross = |a: [i32; 2], b: [i32; 2]| a[0] * b[1] - a[1] * b[0];
    let dot = |a: [i32; 2], b: [i32; 2]| a[0] * b[0] + a[1] * b[1];
    (0..s.arcs as usize).any(|i| {
        let (d0, d1) = (s.dirs[i], s.dirs[i + 1]);
        cross(d0, p) >= 0 && cross(p, d1) >= 0 && dot(d0, p) >= 0
    })
}

/// round(√n) for n >= 0, rounded half up, exactly: k = ⌊√n⌋, plus one
/// when n > k² + k (√n >= k + ½ ⇔ n >= k² + k + ¼).
pub fn round_sqrt(n: i64) -> i64 {
    let k = n.isqrt();
    k + i64::from(n > k * k + k)
}

/// The explicit method's y for column offset x.
pub fn explicit_y(r: i64, x: i64) -> i64 {
    round_sqrt(r * r - x * x)
}

/// Calls `out(dx, dy)` for every pixel offset the circle draws (repeats
/// possible where octants or halves meet), unclipped.
pub fn circle_offsets(c: &Circle, out: &mut impl FnMut(i32, i32)) {
    let s = setup(c);
    let mut plot = |x: i32, y: i32| {
        if in_arc(&s, [x, y]) {
            out(x, y);
        }
    };
    let r = c.radius;
    match c.algorithm {
        CircleAlgorithm::Explicit => {
            for x in -r..=r {
                let y = explicit_y(i64::from(r), i64::from(x)) as i32;
                plot(x, y);
                if y != 0 {
                    plot(x, -y);
                }
            }
        }
        CircleAlgorithm::Midpoint => {
            let (mut x, mut y, mut d) = (0, r, 1 - r);
            while x <= y {
                for (a, b) in [
                    (x, y),
                    (y, x),
                    (-x, y),
                    (-y, x),
                    (x, -y),
                    (y, -x),
                    (-x, -y),
                    (-y, -x),
                ] {
                    plot(a, b);
                }
                if d < 0 {
                    d += 2 * x + 3;
                } else {
                    d += 2 * (x - y) + 5;
                    y -= 1;
                }
                x += 1;
            }
        }
        CircleAlgorithm::Dda => {
            let half = 1i64 << (CIRCLE_DDA_BITS - 1);
            let [mut x, mut y] = s.dda_start;
            let n = s.dda_shift;
            for _ in 0..=s.dda_steps {
                out(
                    ((x + half) >> CIRCLE_DDA_BITS) as i32,
                    ((y + half) >> CIRCLE_DDA_BITS) as i32,
                );
                (x, y) = (x - (y >> n), y + (x >> n));
            }
        }
    }
}

/// Calls `out(x, y)` for every target pixel the circle draws, unclipped.
pub fn circle_pixels(c: &Circle, out: &mut impl FnMut(i32, i32)) {
    let [cx, cy] = c.center;
    circle_offsets(c, &mut |dx, dy| out(cx + dx, cy + dy));
}

/// Loop passes, at most, of the shader invocation that draws `c`.
pub fn circle_iterations(c: &Circle, s: &CircleSetup) -> u64 {
    let r = c.radius.unsigned_abs() as u64;
    match c.algorithm {
        CircleAlgorithm::Explicit => 2 * r + 2,
        CircleAlgorithm::Midpoint => r + 2,
        CircleAlgorithm::Dda => u64::from(s.dda_steps) + 2,
    }
}

/// The explicit method's predicted gaps in the quadrant x, y >= 0: the
/// columns x in 0..r after which the curve skips rows, and how many, from
/// the real function f(x) = √(r² − x²) rounded half up (f64, independent
/// of the integer square root the renderer uses). Derivation: the method
/// plots one pixel per column, so columns x and x + 1 touch (8-connected)
/// iff |Y(x) − Y(x + 1)| <= 1 with Y = ⌊f + ½⌋; Y falls as x grows, so
/// Y(x) − Y(x + 1) − 1 rows are skipped. Since ⌊a⌋ − ⌊b⌋ <= ⌈a − b⌉, no
/// gap can occur while f(x) − f(x + 1) <= 1, i.e. while the slope x/f(x)
/// stays at most 1 on the step: for x + 1 <= r/√2. And a gap is certain
/// where f(x) − f(x + 1) >= 2.
pub fn explicit_gaps(r: i32) -> Vec<(i32, i32)> {
    let y = |x: i32| {
        let f = (f64::from(r).powi(2) - f64::from(x).powi(2)).sqrt();
        (f + 0.5).floor() as i32
    };
    (0..r)
        .filter_map(|x| {
            let skipped = y(x) - y(x + 1) - 1;
            (skipped > 0).then_some((x, skipped))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: i32, algorithm: CircleAlgorithm, arc: Option<[f64; 2]>) -> Circle {
        Circle {
            center: [0, 0],
            radius: r,
            algorithm,
            arc,
            color: [255; 3],
        }
    }

    fn offsets(c: &Circle) -> std::collections::BTreeSet<[i32; 2]> {
        let mut set = std::collections::BTreeSet::new();
        circle_offsets(c, &mut |x, y| {
            set.insert([x, y]);
        });
        set
    }

    #[test]
    fn round_sqrt_is_exact() {
        for n in 0..20_000i64 {
            let want = ((n as f64).sqrt() + 0.5).floor() as i64;
            // ties (n = k² + k + ¼) cannot happen for integers
            assert_eq!(round_sqrt(n), want, "{n}");
        }
    }

    #[test]
    fn arcs_keep_the_pixels_between_their_angles() {
        for algorithm in [CircleAlgorithm::Explicit, CircleAlgorithm::Midpoint] {
            let full = offsets(&circle(20, algorithm, None));
            for [a, b] in [[0.0, 90.0], [30.0, 300.0], [-45.0, 45.0], [10.0, 10.5]] {
                let arc = offsets(&circle(20, algorithm, Some([a, b])));
                assert!(arc.is_subset(&full));
                for p in &full {
                    let deg = f64::from(p[1]).atan2(f64::from(p[0])).to_degrees();
                    let rel = (deg - a).rem_euclid(360.0);
                    // a degree's margin for the 2^-14 directions
                    if rel < b - a - 1.0 && rel > 1.0 {
                        assert!(arc.contains(p), "{p:?} in [{a}, {b}]");
                    }
                    if rel > b - a + 1.0 && rel < 359.0 {
                        assert!(!arc.contains(p), "{p:?} not in [{a}, {b}]");
                    }
                }
            }
        }
    }

    #[test]
    fn dda_spirals_out_by_about_pi_eps_r() {
        let c = circle(100, CircleAlgorithm::Dda, None);
        let s = setup(&c);
        assert_eq!(s.dda_shift, 7);
        assert_eq!(s.dda_steps, (std::f64::consts::TAU * 128.0).ceil() as u32);
        let mut last = [0, 0];
        circle_offsets(&c, &mut |x, y| last = [x, y]);
        let end = f64::from(last[0]).hypot(f64::from(last[1]));
        let growth = (1.0 + 1.0 / 128f64.powi(2)).powf(f64::from(s.dda_steps) / 2.0);
        assert!((end - 100.0 * growth).abs() <= 1.0, "{end}");
        assert!(end > 101.5, "{end}");
    }
}
