//! Scanline polygon fill of the CPU oracle.
//!
//! Classic edge table + active edge list: each edge's crossing is set up once
//! with exact integer division and then stepped scanline to scanline with an
//! integer quotient and remainder (edge coherence), so no arithmetic is ever
//! rounded and the compute shader, which sets edges up per band of
//! scanlines, gets the same crossings. Samples are pixel centres; an edge
//! covers scanlines whose centre lies in [top, bottom) and a pixel belongs to
//! the span right of a crossing it lies exactly on, which is the top-left
//! rule: polygons sharing an edge cover each pixel exactly once.

use crate::constants::FIXED_ONE;
use crate::scene::{FillRule, Polygon};

const HALF: i64 = FIXED_ONE as i64 / 2;
const ONE: i64 = FIXED_ONE as i64;

/// One edge's state in the active edge list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Scanlines `row..end` remain; `row` is the one `x` is for.
    pub row: i64,
    pub end: i64,
    /// First pixel at or right of the crossing on `row`, i.e. the smallest
    /// px with 256 px + 128 >= Xcross.
    pub x: i64,
    /// Remainder of that ceiling division, in `0..den`.
    pub num: i64,
    /// Per scanline: x += q, num += r (carry when num >= den).
    pub q: i64,
    pub r: i64,
    pub den: i64,
    /// +1 for an edge going down (y grows), -1 going up.
    pub winding: i32,
}

impl Edge {
    /// The edge from `p0` to `p1` (fixed point), set up at scanline
    /// `max(row, first scanline it crosses)`. `None` if it crosses none.
    pub fn new(p0: [i32; 2], p1: [i32; 2], row: i64) -> Option<Edge> {
        let (top, bottom, winding) = match p0[1].cmp(&p1[1]) {
            std::cmp::Ordering::Less => (p0, p1, 1),
            std::cmp::Ordering::Greater => (p1, p0, -1),
            std::cmp::Ordering::Equal => return None,
        };
        let (xt, yt) = (i64::from(top[0]), i64::from(top[1]));
        let dx = i64::from(bottom[0]) - xt;
        let dy = i64::from(bottom[1]) - yt;
        // Scanline py is crossed when yt <= 256 py + 128 < yb.
        let first = first_row(yt);
        let end = first_row(i64::from(bottom[1]));
        let row = row.max(first);
        if row >= end {
            return None;
        }
        // Xcross = xt + (Yc - yt) dx / dy; x = ceil((Xcross - 128) / 256)
        // = ceil(n / den) = floor((n + den - 1) / den).
        let den = ONE * dy;
        let yc = ONE * row + HALF;
        let n = (xt - HALF) * dy + (yc - yt) * dx + den - 1;
        let step = ONE * dx;
        Some(Edge {
            row,
            end,
            x: n.div_euclid(den),
            num: n.rem_euclid(den),
            q: step.div_euclid(den),
            r: step.rem_euclid(den),
            den,
            winding,
        })
    }

    /// Moves to the next scanline.
    pub fn step(&mut self) {
        self.row += 1;
        self.x += self.q;
        self.num += self.r;
        if self.num >= self.den {
            self.x += 1;
            self.num -= self.den;
        }
    }
}

/// The first scanline whose centre is at or below fixed-point `y`.
fn first_row(y: i64) -> i64 {
    (y - HALF + ONE - 1).div_euclid(ONE)
}

/// Emits the spans of one scanline from its crossings `(x, winding)`,
/// sorting them first; spans are clipped to `0..width`.
pub fn scanline_spans(
    crossings: &mut [(i64, i32)],
    rule: FillRule,
    width: u32,
    mut out: impl FnMut(i32, i32),
) {
    crossings.sort_unstable_by_key(|c| c.0);
    let inside = |sum: i32| match rule {
        FillRule::EvenOdd => sum & 1 != 0,
        FillRule::NonZero => sum != 0,
    };
    let (mut sum, mut start) = (0, 0);
    for &(x, w) in crossings.iter() {
        let was = inside(sum);
        sum += w;
        match (was, inside(sum)) {
            (false, true) => start = x,
            (true, false) => {
                let (x0, x1) = (start.max(0), x.min(i64::from(width)));
                if x0 < x1 {
                    out(x0 as i32, x1 as i32);
                }
            }
            _ => {}
        }
    }
}

/// The spans `poly` covers, row by row from the top, clipped to the target.
pub fn polygon_spans(poly: &Polygon, width: u32, height: u32, out: &mut impl FnMut(i32, i32, i32)) {
    let pts = &poly.points;
    if pts.len() < 3 || width == 0 || height == 0 {
        return;
    }
    let height = i64::from(height);
    // Edge table: every edge that crosses a visible scanline, set up at the
    // first one, ordered by it.
    let mut table: Vec<Edge> = (0..pts.len())
        .filter_map(|i| Edge::new(pts[i], pts[(i + 1) % pts.len()], 0))
        .filter(|e| e.row < height)
        .collect();
    table.sort_by_key(|e| std::cmp::Reverse(e.row));

    let mut active: Vec<Edge> = Vec::new();
    let mut crossings: Vec<(i64, i32)> = Vec::new();
    let mut row = match table.last() {
        Some(e) => e.row,
        None => return,
    };
    while row < height && !(active.is_empty() && table.is_empty()) {
        if active.is_empty() {
            row = row.max(table.last().map_or(row, |e| e.row));
        }
        while table.last().is_some_and(|e| e.row == row) {
            active.extend(table.pop());
        }
        active.retain(|e| e.end > row);
        crossings.clear();
        crossings.extend(active.iter().map(|e| (e.x, e.winding)));
        scanline_spans(&mut crossings, poly.rule, width, |x0, x1| {
            out(row as i32, x0, x1)
        });
        for e in &mut active {
            debug_assert_eq!(e.row, row);
            e.step();
        }
        row += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn poly(points: Vec<[i32; 2]>, rule: FillRule) -> Polygon {
        Polygon {
            points,
            rule,
            color: [1, 2, 3],
        }
    }

    /// Per-pixel coverage count from polygon_spans.
    fn raster(p: &Polygon, w: u32, h: u32) -> Vec<u8> {
        let mut v = vec![0u8; (w * h) as usize];
        polygon_spans(p, w, h, &mut |y, x0, x1| {
            assert!(0 <= y && y < h as i32 && 0 <= x0 && x0 < x1 && x1 <= w as i32);
            for x in x0..x1 {
                v[(y as u32 * w + x as u32) as usize] += 1;
            }
        });
        v
    }

    /// Brute force: at each pixel centre, add the winding of every edge
    /// whose scanline range [top, bottom) holds the centre and whose crossing
    /// is at or left of it, tested with the integer edge function.
    fn oracle(p: &Polygon, w: u32, h: u32) -> Vec<u8> {
        let pts = &p.points;
        let mut v = vec![0u8; (w * h) as usize];
        for py in 0..h as i64 {
            for px in 0..w as i64 {
                let (xc, yc) = (ONE * px + HALF, ONE * py + HALF);
                let mut sum = 0i32;
                for i in 0..pts.len() {
                    let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                    let (t, bt, wnd) = if a[1] < b[1] { (a, b, 1) } else { (b, a, -1) };
                    let (xt, yt, xb, yb) = (t[0] as i64, t[1] as i64, bt[0] as i64, bt[1] as i64);
                    if !(yt <= yc && yc < yb) {
                        continue;
                    }
                    if (xc - xt) * (yb - yt) - (yc - yt) * (xb - xt) >= 0 {
                        sum += wnd;
                    }
                }
                let inside = match p.rule {
                    FillRule::EvenOdd => sum & 1 != 0,
                    FillRule::NonZero => sum != 0,
                };
                v[(py as u32 * w + px as u32) as usize] = u8::from(inside);
            }
        }
        v
    }

    fn random_polygon(rng: &mut Pcg64, w: u32, h: u32) -> Vec<[i32; 2]> {
        let n = rng.random_range(3..12);
        let kind = rng.random_range(0..5);
        let margin = 3 * ONE as i32;
        let pt = |rng: &mut Pcg64| {
            let x = rng.random_range(-margin..(w as i32 * ONE as i32 + margin));
            let y = rng.random_range(-margin..(h as i32 * ONE as i32 + margin));
            match kind {
                // On pixel centres.
                0 => [(x & !255) + 128, (y & !255) + 128],
                // On pixel edges (corners).
                1 => [x & !255, y & !255],
                // Coarse grid: many horizontal/vertical edges, collinear points.
                2 => [(x & !511) + 128 * (x & 1), y & !511],
                _ => [x, y],
            }
        };
        let mut v: Vec<_> = (0..n).map(|_| pt(rng)).collect();
        if kind == 4 {
            // Sliver: a long thin triangle thinner than a pixel.
            let d = [rng.random_range(-200..200), rng.random_range(-200..200)];
            v = vec![v[0], v[1], [v[1][0] + d[0], v[1][1] + d[1]]];
        }
        v
    }

    #[test]
    fn spans_equal_brute_force_oracle() {
        let mut rng = Pcg64::seed_from_u64(2024);
        let (w, h) = (37, 29);
        for case in 0..3000 {
            let pts = random_polygon(&mut rng, w, h);
            for rule in [FillRule::EvenOdd, FillRule::NonZero] {
                let p = poly(pts.clone(), rule);
                assert_eq!(raster(&p, w, h), oracle(&p, w, h), "case {case}: {p:?}");
            }
        }
    }

    #[test]
    fn incremental_crossing_equals_direct() {
        let mut rng = Pcg64::seed_from_u64(5);
        for _ in 0..2000 {
            let mut q = || {
                [
                    rng.random_range(-1 << 21..1 << 21),
                    rng.random_range(-1 << 21..1 << 21),
                ]
            };
            let (a, b) = (q(), q());
            let Some(mut e) = Edge::new(a, b, -(1 << 14)) else {
                continue;
            };
            for _ in 0..200.min(e.end - e.row) {
                assert_eq!(Some(e), Edge::new(a, b, e.row), "{a:?} {b:?}");
                e.step();
            }
        }
    }

    #[test]
    fn shared_edges_cover_once() {
        let mut rng = Pcg64::seed_from_u64(99);
        let (w, h) = (40u32, 40u32);
        for _ in 0..500 {
            let mut q = || {
                [
                    rng.random_range(-300..w as i32 * 256 + 300),
                    rng.random_range(-300..h as i32 * 256 + 300),
                ]
            };
            let (a, b, c, d) = (q(), q(), q(), q());
            // Two triangles on either side of the diagonal a-c of a quad.
            let t1 = poly(vec![a, b, c], FillRule::NonZero);
            let t2 = poly(vec![a, c, d], FillRule::NonZero);
            let (r1, r2) = (raster(&t1, w, h), raster(&t2, w, h));
            // Where both sides of a-c are covered (b and d on opposite sides),
            // the union equals the quad; always, no pixel is covered twice
            // unless the triangles overlap.
            let side = |p: [i32; 2]| {
                let (a, c, p) = (a.map(i64::from), c.map(i64::from), p.map(i64::from));
                ((c[0] - a[0]) * (p[1] - a[1]) - (c[1] - a[1]) * (p[0] - a[0])).signum()
            };
            if side(b) * side(d) < 0 {
                let quad = poly(vec![a, b, c, d], FillRule::NonZero);
                let rq = raster(&quad, w, h);
                for i in 0..r1.len() {
                    assert!(r1[i] + r2[i] <= 1);
                    assert_eq!(r1[i] + r2[i], rq[i]);
                }
            }
        }
        // A fan of triangles around a centre on a pixel centre, plus a
        // square split along both diagonals through pixel centres.
        let c = [20 * 256 + 128, 20 * 256 + 128];
        let ring: Vec<[i32; 2]> = (0..12)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 12.0;
                [
                    c[0] + (4000.0 * t.cos()) as i32,
                    c[1] + (4000.0 * t.sin()) as i32,
                ]
            })
            .collect();
        let mut total = vec![0u8; (w * h) as usize];
        for i in 0..12 {
            let t = poly(vec![c, ring[i], ring[(i + 1) % 12]], FillRule::EvenOdd);
            for (s, v) in total.iter_mut().zip(raster(&t, w, h)) {
                *s += v;
            }
        }
        let all = raster(&poly(ring.clone(), FillRule::EvenOdd), w, h);
        assert_eq!(total, all);
    }

    #[test]
    fn axis_aligned_square_on_pixel_edges() {
        // Square [2,6) x [3,5) in pixels: exactly those pixels.
        let p = poly(
            vec![[512, 768], [1536, 768], [1536, 1280], [512, 1280]],
            FillRule::EvenOdd,
        );
        let mut spans = Vec::new();
        polygon_spans(&p, 10, 10, &mut |y, a, b| spans.push((y, a, b)));
        assert_eq!(spans, [(3, 2, 6), (4, 2, 6)]);
        // Square with edges through pixel centres: left/top inclusive.
        let p = poly(
            vec![[640, 896], [1664, 896], [1664, 1408], [640, 1408]],
            FillRule::NonZero,
        );
        let mut spans = Vec::new();
        polygon_spans(&p, 10, 10, &mut |y, a, b| spans.push((y, a, b)));
        assert_eq!(spans, [(3, 2, 6), (4, 2, 6)]);
    }

    #[test]
    fn fill_rules_differ_on_overlap() {
        // Pentagram-like self-intersection: a doubly wound centre.
        let s = 256;
        let pts = vec![
            [10 * s, 0],
            [16 * s, 20 * s],
            [0, 7 * s],
            [20 * s, 7 * s],
            [4 * s, 20 * s],
        ];
        let eo = raster(&poly(pts.clone(), FillRule::EvenOdd), 20, 20);
        let nz = raster(&poly(pts, FillRule::NonZero), 20, 20);
        let centre = 10 * 20 + 10;
        assert_eq!((eo[centre], nz[centre]), (0, 1));
    }

    #[test]
    fn degenerate_and_clipped() {
        let mut n = 0;
        let mut count = |p: &Polygon, w, h| {
            polygon_spans(p, w, h, &mut |_, _, _| n += 1);
        };
        count(&poly(vec![], FillRule::EvenOdd), 10, 10);
        count(&poly(vec![[0, 0], [2560, 2560]], FillRule::EvenOdd), 10, 10);
        count(
            &poly(vec![[0, 0], [2560, 0], [5000, 0]], FillRule::EvenOdd),
            10,
            10,
        );
        let big = poly(
            vec![[-1 << 21, -1 << 21], [1 << 21, -1 << 21], [0, 1 << 21]],
            FillRule::NonZero,
        );
        count(&big, 0, 10);
        assert_eq!(n, 0);
        let r = raster(&big, 16, 16);
        assert!(r.iter().all(|&c| c == 1));
    }
}
