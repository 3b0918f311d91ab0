//! Exact analytic area sampling of 2D scenes, on the host in f64: the
//! ground truth the accuracy report measures every other method against.
//!
//! One sweep over all shapes at once, per pixel column. The column is cut
//! into x-slabs at every vertex and every crossing of two edges inside it,
//! so that no two edges cross inside a slab. There the edges lie in one y
//! order; walking them top to bottom with each polygon's winding number,
//! each gap between consecutive edges is a trapezoid owned by the latest
//! polygon whose fill rule holds there (painter's order), or by the
//! background. The trapezoid's area in each pixel row is integrated in
//! closed form (the integral of a linear function clamped to the row).
//! Self-intersecting polygons and both fill rules are therefore exact, and
//! so are edges on pixel boundaries and coincident edges.
//!
//! Between two vertices the order changes only where two edges cross, by
//! swapping them, and a swap changes only the three gaps around it. So the
//! order is kept from slab to slab, each gap is integrated once over its
//! lifetime, and only the new gap between the swapped edges needs an
//! owner: the two edges' polygons are the only ones whose state differs
//! from the gaps beside it. Crossings are found as the inversions between
//! the edges' orders at the column's two sides. Cost: O((k + c) log k) per
//! column for k edges and c crossings, rather than one walk per slab, so a
//! star of a thousand edges through one point stays cheap.
//!
//! Lines count as their one-pixel-thick region (`sampling::line_region`),
//! the same shape every sampling method sees: a documented choice.
//!
//! The conflation artifact: blending each shape's own coverage fraction in
//! turn (`coverage_conflated`, the common vector-renderer way) lets the
//! background bleed through where two shapes abut, because two halves of a
//! pixel blended one after the other leave a quarter of what was under
//! them. `coverage` resolves it by giving each pixel the exact visible area
//! of each shape from the one sweep over all shapes: a shared edge splits
//! the pixel between its two sides, and no background is left where the
//! shapes' union covers it.
//!
//! Fractions are each owner's area divided by the pixel's summed gap area
//! (which is 1 up to rounding), so a pixel one owner covers gets exactly 1
//! and an untouched one exactly 0.

use image::{Rgba, RgbaImage};
use rayon::prelude::*;

use super::sampling::line_region;
use crate::constants::FIXED_ONE;
use crate::scene::{FillRule, Polygon, Rgb, Scene2D, Shape};

/// The owner of area no polygon holds.
const BACKGROUND: u32 = u32::MAX;

/// Exact visible-area colour per pixel, row-major, RGBA in 0..=255: the sum
/// over everything visible in the pixel of its area times its colour (the
/// background where nothing is). Pixels outside `scene.clip` are the
/// background.
pub fn coverage(scene: &Scene2D) -> Vec<[f64; 4]> {
    let (polys, colors) = regions(scene);
    let mut out = background(scene);
    let bg = to_f64(scene.background);
    let color = |o: u32| {
        if o == BACKGROUND {
            bg
        } else {
            to_f64(colors[o as usize])
        }
    };
    for (x, rows) in sweep(&polys, scene.clip_rect()) {
        for_rows(&rows, |y, owners| {
            let mut c = [0.0; 3];
            for &(o, a) in owners {
                let oc = color(o);
                for i in 0..3 {
                    c[i] += a * oc[i];
                }
            }
            out[(y * scene.width + x) as usize] = [c[0], c[1], c[2], 255.0];
        });
    }
    out
}

/// Each polygon's own coverage fraction `a`, blended in drawing order,
/// `c = c (1 - a) + colour a`: the conflation artifact shows along shared
/// edges.
pub fn coverage_conflated(scene: &Scene2D) -> Vec<[f64; 4]> {
    let (polys, colors) = regions(scene);
    let mut out = background(scene);
    for (poly, color) in polys.into_iter().zip(colors) {
        let oc = to_f64(color);
        for (x, rows) in sweep(&[poly], scene.clip_rect()) {
            for_rows(&rows, |y, owners| {
                let px = &mut out[(y * scene.width + x) as usize];
                if let Some(&(_, a)) = owners.iter().find(|(o, _)| *o == 0) {
                    for i in 0..3 {
                        px[i] = px[i] * (1.0 - a) + oc[i] * a;
                    }
                }
            });
        }
    }
    out
}

/// One polygon's coverage fraction per pixel of a `width` x `height`
/// target, row-major; `points` in pixels, y down.
pub fn polygon_coverage(points: &[[f64; 2]], rule: FillRule, width: u32, height: u32) -> Vec<f64> {
    let mut out = vec![0.0; (width as usize) * (height as usize)];
    let poly = Region {
        points: points.to_vec(),
        rule,
    };
    for (x, rows) in sweep(&[poly], [0, 0, width, height]) {
        for_rows(&rows, |y, owners| {
            if let Some(&(_, a)) = owners.iter().find(|(o, _)| *o == 0) {
                out[(y * width + x) as usize] = a;
            }
        });
    }
    out
}

/// The scene area-sampled, rounded to 8 bits; `conflated` blends each
/// shape's coverage in turn instead.
pub fn render(scene: &Scene2D, conflated: bool) -> RgbaImage {
    let values = if conflated {
        coverage_conflated(scene)
    } else {
        coverage(scene)
    };
    let mut img = RgbaImage::new(scene.width, scene.height);
    for (p, v) in img.pixels_mut().zip(&values) {
        *p = Rgba(v.map(|c| c.round().clamp(0.0, 255.0) as u8));
    }
    img
}

/// The conflation demonstration: a red and a green triangle abutting along
/// a diagonal that crosses pixels at many fractions, over a blue
/// background. Area sampling shows no blue inside the square they make;
/// blending each triangle's coverage in turn leaves blue along the seam.
pub fn conflation_demo() -> Scene2D {
    let f = FIXED_ONE;
    let (x0, y0, x1, y1) = (2 * f, 2 * f, 30 * f, 14 * f);
    let tri = |points: Vec<[i32; 2]>, color: Rgb| {
        Shape::Polygon(Polygon {
            points,
            rule: FillRule::NonZero,
            color,
        })
    };
    Scene2D {
        width: 32,
        height: 16,
        background: [0, 0, 255],
        shapes: vec![
            tri(vec![[x0, y0], [x1, y0], [x1, y1]], [255, 0, 0]),
            tri(vec![[x0, y0], [x1, y1], [x0, y1]], [0, 255, 0]),
        ],
        clip: None,
    }
}

/// One polygon in pixels.
struct Region {
    points: Vec<[f64; 2]>,
    rule: FillRule,
}

/// The scene's polygons (lines as their regions) in drawing order, with
/// their colours.
fn regions(scene: &Scene2D) -> (Vec<Region>, Vec<Rgb>) {
    let fixed = f64::from(FIXED_ONE);
    let mut polys = Vec::with_capacity(scene.shapes.len());
    let mut colors = Vec::with_capacity(scene.shapes.len());
    for shape in &scene.shapes {
        let p = match shape {
            Shape::Polygon(p) => p.clone(),
            Shape::Line(l) => match line_region(l) {
                Some(p) => p,
                None => continue,
            },
            // refused before (aa::render::flat): circles are pixel algorithms
            Shape::Circle(_) => continue,
        };
        polys.push(Region {
            points: p
                .points
                .iter()
                .map(|q| [f64::from(q[0]) / fixed, f64::from(q[1]) / fixed])
                .collect(),
            rule: p.rule,
        });
        colors.push(p.color);
    }
    (polys, colors)
}

fn background(scene: &Scene2D) -> Vec<[f64; 4]> {
    let [r, g, b] = to_f64(scene.background);
    vec![[r, g, b, 255.0]; (scene.width as usize) * (scene.height as usize)]
}

fn to_f64(c: Rgb) -> [f64; 3] {
    c.map(f64::from)
}

/// Calls `f(row, owners)` for each run of entries with one row.
fn for_rows(entries: &[Entry], mut f: impl FnMut(u32, &[(u32, f64)])) {
    let mut owners = Vec::new();
    let mut i = 0;
    while i < entries.len() {
        let row = entries[i].0;
        owners.clear();
        while i < entries.len() && entries[i].0 == row {
            owners.push((entries[i].1, entries[i].2));
            i += 1;
        }
        f(row, &owners);
    }
}

/// One owner's share of one pixel of a column: (row, owner, fraction).
type Entry = (u32, u32, f64);

/// A non-vertical edge, left to right; `wind` is +1 where the polygon's
/// edge runs towards +x.
#[derive(Clone, Copy, Debug)]
struct Edge {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    slope: f64,
    wind: i32,
    owner: u32,
}

impl Edge {
    /// y on the edge at `x`, exact at the endpoints.
    fn y_at(&self, x: f64) -> f64 {
        if x <= self.x0 {
            self.y0
        } else if x >= self.x1 {
            self.y1
        } else {
            self.y0 + (x - self.x0) * self.slope
        }
    }
}

fn edges(polys: &[Region]) -> Vec<Edge> {
    let mut out = Vec::new();
    for (owner, p) in polys.iter().enumerate() {
        let n = p.points.len();
        for i in 0..n {
            let (a, b) = (p.points[i], p.points[(i + 1) % n]);
            // Vertical edges bound no slab; they change no winding number
            // along a vertical walk.
            if a[0] == b[0] {
                continue;
            }
            let (l, r, wind) = if a[0] < b[0] { (a, b, 1) } else { (b, a, -1) };
            out.push(Edge {
                x0: l[0],
                y0: l[1],
                x1: r[0],
                y1: r[1],
                slope: (r[1] - l[1]) / (r[0] - l[0]),
                wind,
                owner: owner as u32,
            });
        }
    }
    out
}

/// Per column of `clip` ([x0, y0, x1, y1) pixels) that any edge meets: the
/// column and its entries `(row, owner, fraction)`, by row, owners
/// ascending (the background last). Rows with only background are left
/// out, as are columns no edge meets.
fn sweep(polys: &[Region], clip: [u32; 4]) -> Vec<(u32, Vec<Entry>)> {
    let edges = edges(polys);
    let [mut cx0, cy0, mut cx1, cy1] = clip;
    // Only the columns the edges reach.
    let lo = edges.iter().map(|e| e.x0).fold(f64::INFINITY, f64::min);
    let hi = edges.iter().map(|e| e.x1).fold(f64::NEG_INFINITY, f64::max);
    if edges.is_empty() || cy0 >= cy1 {
        return Vec::new();
    }
    cx0 = cx0.max(lo.floor().clamp(0.0, f64::from(cx1)) as u32);
    cx1 = cx1.min(hi.ceil().max(0.0).min(f64::from(u32::MAX)) as u32);
    if cx0 >= cx1 {
        return Vec::new();
    }
    let rules: Vec<FillRule> = polys.iter().map(|p| p.rule).collect();
    (cx0..cx1)
        .into_par_iter()
        .map_init(
            || Column::new(rules.len(), edges.len(), (cy1 - cy0) as usize),
            |col, x| (x, col.run(&edges, &rules, x, [cy0, cy1])),
        )
        .filter(|(_, e)| !e.is_empty())
        .collect()
}

/// The region between two consecutive edges of the column's ordered list,
/// since `start`.
#[derive(Clone, Copy, Debug)]
struct Gap {
    start: f64,
    /// The topmost polygon whose rule holds here, or `BACKGROUND`.
    owner: u32,
    /// How many polygons' rules hold here.
    holders: u32,
    /// The winding numbers, here, of the polygons of the edges above and
    /// below the gap (0 where there is none).
    w_top: i32,
    w_bottom: i32,
}

/// One column's sweep state, reused across the columns of a thread.
///
/// The edges crossing the column are kept in y order, with the gaps
/// between them. Between two vertices the order changes only where two
/// edges cross, by swapping them; a swap changes only the three gaps
/// around it, so each gap is integrated once over its whole lifetime and
/// only the new gap between the swapped edges needs its owner worked out.
/// At a vertex the order is rebuilt.
struct Column {
    winding: Vec<i32>,
    touched: Vec<u32>,
    /// Polygons whose rule holds at the walk's position, ascending.
    inside: Vec<u32>,
    /// Per row: area per owner, and the row's summed gap area.
    cells: Vec<Vec<(u32, f64)>>,
    totals: Vec<f64>,
    /// The edges meeting the column.
    here: Vec<u32>,
    /// Edges spanning the column (y at its sides), the others, and
    /// scratch for finding crossings.
    full: Vec<(f64, f64, u32)>,
    partial: Vec<u32>,
    merge: Vec<(f64, f64, u32)>,
    pairs: Vec<(u32, u32)>,
    vertices: Vec<f64>,
    crossings: Vec<(f64, u32, u32)>,
    xs: Vec<f64>,
    /// Edges in y order, the gaps around them (`gaps[i]` above `list[i]`)
    /// and each edge's position in `list`.
    list: Vec<u32>,
    gaps: Vec<Gap>,
    pos: Vec<u32>,
    ranges: Vec<(usize, usize)>,
    rows: [u32; 2],
}

impl Column {
    fn new(polygons: usize, edges: usize, rows: usize) -> Column {
        Column {
            winding: vec![0; polygons],
            touched: Vec::new(),
            inside: Vec::new(),
            cells: vec![Vec::new(); rows],
            totals: vec![0.0; rows],
            here: Vec::new(),
            full: Vec::new(),
            partial: Vec::new(),
            merge: Vec::new(),
            pairs: Vec::new(),
            vertices: Vec::new(),
            crossings: Vec::new(),
            xs: Vec::new(),
            list: Vec::new(),
            gaps: Vec::new(),
            pos: vec![0; edges],
            ranges: Vec::new(),
            rows: [0, 0],
        }
    }

    fn run(&mut self, edges: &[Edge], rules: &[FillRule], x: u32, rows: [u32; 2]) -> Vec<Entry> {
        let (xa, xb) = (f64::from(x), f64::from(x) + 1.0);
        self.rows = rows;
        self.here.clear();
        self.here.extend(
            (0..edges.len() as u32)
                .filter(|&i| edges[i as usize].x0 < xb && edges[i as usize].x1 > xa),
        );
        if self.here.is_empty() {
            return Vec::new();
        }
        self.breakpoints(edges, xa, xb);
        let xs = std::mem::take(&mut self.xs);
        // The edges entering the column, in their order just right of it.
        self.list.clear();
        self.list.extend(
            self.here
                .iter()
                .copied()
                .filter(|&i| edges[i as usize].x0 <= xa),
        );
        self.list.sort_unstable_by(|&a, &b| after(edges, a, b, xa));
        self.walk(edges, rules, xa);
        let mut c = 0;
        for &at in &xs[1..xs.len() - 1] {
            if self.vertices.binary_search_by(|v| v.total_cmp(&at)).is_ok() {
                self.vertex(edges, rules, at);
            }
            let first = c;
            while c < self.crossings.len() && self.crossings[c].0 == at {
                c += 1;
            }
            if c > first {
                self.cross(edges, rules, first..c, at);
            }
        }
        debug_assert_eq!(c, self.crossings.len());
        self.end_all(edges, xb);
        self.xs = xs;
        self.emit()
    }

    /// The normalised entries of the finished column; clears the cells.
    fn emit(&mut self) -> Vec<Entry> {
        let r0 = self.rows[0];
        let mut out = Vec::new();
        for (i, cell) in self.cells.iter_mut().enumerate() {
            let total = self.totals[i];
            if total > 0.0 && cell.iter().any(|(o, _)| *o != BACKGROUND) {
                cell.sort_unstable_by_key(|(o, _)| *o);
                out.extend(cell.iter().map(|&(o, a)| (r0 + i as u32, o, a / total)));
            }
            cell.clear();
            self.totals[i] = 0.0;
        }
        out
    }

    /// The slab boundaries in [xa, xb]: the column's sides, the vertices
    /// inside it and every crossing of two edges inside it.
    fn breakpoints(&mut self, edges: &[Edge], xa: f64, xb: f64) {
        self.vertices.clear();
        for &i in &self.here {
            let e = &edges[i as usize];
            for v in [e.x0, e.x1] {
                if v > xa && v < xb {
                    self.vertices.push(v);
                }
            }
        }
        self.vertices.sort_unstable_by(f64::total_cmp);
        self.vertices.dedup();
        // Edges spanning the column cross where their order at its two
        // sides differs: the inversions, found by a merge sort. Edges
        // ending inside it are tested against every other edge.
        self.crossings.clear();
        self.full.clear();
        self.partial.clear();
        for &i in &self.here {
            let e = &edges[i as usize];
            if e.x0 <= xa && e.x1 >= xb {
                self.full.push((e.y_at(xa), e.y_at(xb), i));
            } else {
                self.partial.push(i);
            }
        }
        self.full
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.clear();
        inversions(&mut self.full, &mut self.merge, &mut pairs);
        for &(i, j) in &pairs {
            if let Some(c) = crossing(&edges[i as usize], &edges[j as usize], xa, xb) {
                self.crossings.push((c, i, j));
            }
        }
        self.pairs = pairs;
        for (k, &i) in self.partial.iter().enumerate() {
            let p = &edges[i as usize];
            let others = self
                .full
                .iter()
                .map(|f| f.2)
                .chain(self.partial[k + 1..].iter().copied());
            for j in others {
                if let Some(c) = crossing(p, &edges[j as usize], xa, xb) {
                    self.crossings.push((c, i, j));
                }
            }
        }
        self.crossings.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        self.xs.clear();
        self.xs.extend([xa, xb]);
        self.xs.extend(&self.vertices);
        self.xs.extend(self.crossings.iter().map(|c| c.0));
        self.xs.sort_unstable_by(f64::total_cmp);
        self.xs.dedup();
    }

    /// At a vertex: the edges ending at `at` leave the order, those
    /// starting there enter it where they belong just right of it, and
    /// every gap is worked out afresh. The rest keep their order, which the
    /// crossings so far have made.
    fn vertex(&mut self, edges: &[Edge], rules: &[FillRule], at: f64) {
        self.end_all(edges, at);
        self.list.retain(|&i| edges[i as usize].x1 > at);
        for k in 0..self.here.len() {
            let i = self.here[k];
            if edges[i as usize].x0 == at {
                let p = self
                    .list
                    .partition_point(|&j| after(edges, j, i, at).is_lt());
                self.list.insert(p, i);
            }
        }
        self.walk(edges, rules, at);
    }

    /// Every gap worked out afresh by one walk down the order, starting at
    /// `at`.
    fn walk(&mut self, edges: &[Edge], rules: &[FillRule], at: f64) {
        self.gaps.clear();
        for g in 0..=self.list.len() {
            let w_top = if g > 0 {
                self.winding[edges[self.list[g - 1] as usize].owner as usize]
            } else {
                0
            };
            let w_bottom = match self.list.get(g) {
                Some(&i) => self.winding[edges[i as usize].owner as usize],
                None => 0,
            };
            self.gaps.push(Gap {
                start: at,
                owner: self.inside.last().copied().unwrap_or(BACKGROUND),
                holders: self.inside.len() as u32,
                w_top,
                w_bottom,
            });
            if let Some(&i) = self.list.get(g) {
                self.pos[i as usize] = g as u32;
                self.step(rules, &edges[i as usize]);
            }
        }
        self.reset_walk();
    }

    /// Crosses `e` on a walk down the column.
    fn step(&mut self, rules: &[FillRule], e: &Edge) {
        let o = e.owner as usize;
        if self.winding[o] == 0 {
            self.touched.push(e.owner);
        }
        let was = holds(rules[o], self.winding[o]);
        self.winding[o] += e.wind;
        let is = holds(rules[o], self.winding[o]);
        if was != is {
            match (is, self.inside.binary_search(&e.owner)) {
                (true, Err(p)) => self.inside.insert(p, e.owner),
                (false, Ok(p)) => {
                    self.inside.remove(p);
                }
                _ => {}
            }
        }
    }

    fn reset_walk(&mut self) {
        for &o in &self.touched {
            self.winding[o as usize] = 0;
        }
        self.touched.clear();
        self.inside.clear();
    }

    /// Applies the crossings `which` (all at `at`): each run of positions
    /// they span is put in its order just right of the crossing point, by
    /// slope, with adjacent swaps. Deciding by slope rather than by y a
    /// little further on keeps two edges that cross in a sliver of a slab
    /// from keeping their old order; every edge between two crossing ones
    /// passes through the same point.
    fn cross(
        &mut self,
        edges: &[Edge],
        rules: &[FillRule],
        which: std::ops::Range<usize>,
        at: f64,
    ) {
        self.ranges.clear();
        for k in which {
            let (_, a, b) = self.crossings[k];
            let (pa, pb) = (self.pos[a as usize] as usize, self.pos[b as usize] as usize);
            self.ranges.push((pa.min(pb), pa.max(pb)));
        }
        self.ranges.sort_unstable();
        let mut r = 0;
        while r < self.ranges.len() {
            let (lo, mut hi) = self.ranges[r];
            r += 1;
            while r < self.ranges.len() && self.ranges[r].0 <= hi {
                hi = hi.max(self.ranges[r].1);
                r += 1;
            }
            // Insertion sort by adjacent swaps.
            for j in lo + 1..=hi {
                let mut k = j;
                while k > lo && by_slope(edges, self.list[k - 1], self.list[k]).is_gt() {
                    self.swap(edges, rules, k - 1, at);
                    k -= 1;
                }
            }
        }
    }

    /// Swaps `list[i]` and `list[i + 1]` at `at`. Only the polygons of the
    /// two edges change state in the gap between them; every other
    /// polygon's state is that of the gaps above and below.
    fn swap(&mut self, edges: &[Edge], rules: &[FillRule], i: usize, at: f64) {
        for g in i..i + 3 {
            self.end_gap(edges, g, at);
        }
        let (e1, e2) = (
            edges[self.list[i] as usize],
            edges[self.list[i + 1] as usize],
        );
        let (p1, p2) = (e1.owner, e2.owner);
        let same = p1 == p2;
        let (a, m, b) = (self.gaps[i], self.gaps[i + 1], self.gaps[i + 2]);
        let wp2_a = m.w_bottom - if same { e1.wind } else { 0 };
        let wp1_b = m.w_top + if same { e2.wind } else { 0 };
        let (wp2_m, wp1_m) = (wp2_a + e2.wind, wp1_b - e1.wind);
        let (r1, r2) = (rules[p1 as usize], rules[p2 as usize]);
        // The polygons other than p1 and p2 hold alike in all three gaps:
        // count them from A's holders, and find the topmost of them from
        // an owner not in {p1, p2}, or else by a walk.
        let mut others = a.holders - u32::from(holds(r1, m.w_top - e1.wind));
        if !same {
            others -= u32::from(holds(r2, wp2_a));
        }
        let other = if others == 0 {
            BACKGROUND
        } else {
            [a.owner, m.owner, b.owner]
                .into_iter()
                .find(|&o| o != p1 && o != p2)
                .unwrap_or_else(|| self.topmost_except(edges, rules, i, p1, p2))
        };
        let (h1, h2) = (holds(r1, wp1_m), !same && holds(r2, wp2_m));
        let mut owner = other;
        for (p, h) in [(p1, h1), (p2, h2)] {
            if h && (owner == BACKGROUND || p > owner) {
                owner = p;
            }
        }
        self.gaps[i] = Gap {
            start: at,
            w_bottom: wp2_a,
            ..a
        };
        self.gaps[i + 1] = Gap {
            start: at,
            owner,
            holders: others + u32::from(h1) + u32::from(h2),
            w_top: wp2_m,
            w_bottom: wp1_m,
        };
        self.gaps[i + 2] = Gap {
            start: at,
            w_top: wp1_b,
            ..b
        };
        self.list.swap(i, i + 1);
        self.pos[self.list[i] as usize] = i as u32;
        self.pos[self.list[i + 1] as usize] = (i + 1) as u32;
    }

    /// The topmost polygon holding in gap `g`, other than `p1` and `p2`, by
    /// a walk from the top.
    fn topmost_except(
        &mut self,
        edges: &[Edge],
        rules: &[FillRule],
        g: usize,
        p1: u32,
        p2: u32,
    ) -> u32 {
        for k in 0..g {
            let e = edges[self.list[k] as usize];
            self.step(rules, &e);
        }
        let found = self
            .inside
            .iter()
            .rev()
            .copied()
            .find(|&o| o != p1 && o != p2)
            .unwrap_or(BACKGROUND);
        self.reset_walk();
        found
    }

    fn end_all(&mut self, edges: &[Edge], at: f64) {
        for g in 0..self.gaps.len() {
            self.end_gap(edges, g, at);
        }
    }

    /// Adds gap `g`'s area from its start to `at`, per row, to its owner.
    fn end_gap(&mut self, edges: &[Edge], g: usize, at: f64) {
        let gap = self.gaps[g];
        let w = at - gap.start;
        if w <= 0.0 {
            return;
        }
        let side = |k: Option<usize>| {
            k.and_then(|k| self.list.get(k)).map(|&i| {
                let e = &edges[i as usize];
                (e.y_at(gap.start), e.y_at(at))
            })
        };
        let top = side(g.checked_sub(1));
        let bottom = side(Some(g));
        let [r0, r1] = self.rows;
        let lo = match top {
            None => f64::from(r0),
            Some((a, b)) => a.min(b).floor().max(f64::from(r0)),
        };
        let hi = match bottom {
            None => f64::from(r1),
            Some((a, b)) => a.max(b).ceil().min(f64::from(r1)),
        };
        if hi <= lo {
            return;
        }
        for r in lo as u32..hi as u32 {
            let row = f64::from(r);
            let above = |h: Option<(f64, f64)>, beyond: f64| match h {
                None => beyond,
                Some((a, b)) => area_above(a - row, b - row, w),
            };
            let area = (above(bottom, w) - above(top, 0.0)).max(0.0);
            if area > 0.0 {
                let i = (r - r0) as usize;
                self.totals[i] += area;
                add(&mut self.cells[i], gap.owner, area);
            }
        }
    }
}

/// Sorts `items` (ordered by their first value) by their second, listing
/// in `out` every pair whose two values are strictly in opposite orders.
fn inversions(
    items: &mut [(f64, f64, u32)],
    scratch: &mut Vec<(f64, f64, u32)>,
    out: &mut Vec<(u32, u32)>,
) {
    let n = items.len();
    if n < 2 {
        return;
    }
    let half = n / 2;
    inversions(&mut items[..half], scratch, out);
    inversions(&mut items[half..], scratch, out);
    scratch.clear();
    let (mut i, mut j) = (0, half);
    while i < half || j < n {
        // Right before left only where strictly less: a crossing with every
        // left item not yet taken.
        if j < n && (i == half || items[j].1 < items[i].1) {
            for l in &items[i..half] {
                // Equal first values (touching on the left side) do not cross.
                if l.0 < items[j].0 {
                    out.push((l.2, items[j].2));
                }
            }
            scratch.push(items[j]);
            j += 1;
        } else {
            scratch.push(items[i]);
            i += 1;
        }
    }
    items.copy_from_slice(scratch);
}

/// The order of edges `a` and `b` just right of `x`: by y there, then by
/// slope (the lesser slope is above, y being down).
fn after(edges: &[Edge], a: u32, b: u32, x: f64) -> std::cmp::Ordering {
    let (p, q) = (&edges[a as usize], &edges[b as usize]);
    p.y_at(x)
        .total_cmp(&q.y_at(x))
        .then_with(|| by_slope(edges, a, b))
}

/// The order of two edges just right of a point both pass through; then
/// by polygon and edge, so coincident edges keep one order.
fn by_slope(edges: &[Edge], a: u32, b: u32) -> std::cmp::Ordering {
    let (p, q) = (&edges[a as usize], &edges[b as usize]);
    p.slope
        .total_cmp(&q.slope)
        .then(p.owner.cmp(&q.owner))
        .then(a.cmp(&b))
}

fn add(cell: &mut Vec<(u32, f64)>, owner: u32, area: f64) {
    match cell.iter_mut().find(|(o, _)| *o == owner) {
        Some(entry) => entry.1 += area,
        None => cell.push((owner, area)),
    }
}

fn holds(rule: FillRule, winding: i32) -> bool {
    match rule {
        FillRule::EvenOdd => winding & 1 != 0,
        FillRule::NonZero => winding != 0,
    }
}

/// Where `p` and `q` cross strictly inside (xa, xb), if they do.
fn crossing(p: &Edge, q: &Edge, xa: f64, xb: f64) -> Option<f64> {
    let l = xa.max(p.x0).max(q.x0);
    let r = xb.min(p.x1).min(q.x1);
    if l >= r {
        return None;
    }
    let dl = p.y_at(l) - q.y_at(l);
    let dr = p.y_at(r) - q.y_at(r);
    if (dl < 0.0 && dr > 0.0) || (dl > 0.0 && dr < 0.0) {
        // Strictly inside (l, r) even where rounding says otherwise: the
        // two orders differ, so the swap must happen in between.
        let x = (l + (r - l) * (dl / (dl - dr)))
            .max(l.next_up())
            .min(r.next_down());
        (x > l && x < r).then_some(x)
    } else {
        None
    }
}

/// The area, within one pixel row and a slab `w` wide, of the part of the
/// row above an edge (y less than it): `u0`, `u1` are the edge's heights
/// above the row's top at the slab's sides, in pixels. The integral over
/// the slab of the height clamped to [0, 1].
fn area_above(u0: f64, u1: f64, w: f64) -> f64 {
    let (lo, hi) = if u0 <= u1 { (u0, u1) } else { (u1, u0) };
    if lo >= 1.0 {
        return w;
    }
    if hi <= 0.0 {
        return 0.0;
    }
    if hi == lo {
        return w * lo;
    }
    // The share of the slab where the height is inside [0, 1], times its
    // mean there, plus the share where it is above 1.
    let (a, b) = (lo.max(0.0), hi.min(1.0));
    let inside = (b - a) * (a + b) * 0.5;
    let over = if hi > 1.0 { hi - lo.max(1.0) } else { 0.0 };
    w * ((inside + over) / (hi - lo)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// The sweep without events: every slab sorted and walked afresh, each
    /// gap integrated per slab. Per pixel: (owner, fraction), ascending.
    fn reference(polys: &[Region], width: u32, height: u32) -> Vec<Vec<(u32, f64)>> {
        let edges = edges(polys);
        let mut out = vec![Vec::new(); (width * height) as usize];
        for x in 0..width {
            let (xa, xb) = (f64::from(x), f64::from(x) + 1.0);
            let mut xs = vec![xa, xb];
            for (k, p) in edges.iter().enumerate() {
                xs.extend([p.x0, p.x1].into_iter().filter(|&v| v > xa && v < xb));
                xs.extend(edges[k + 1..].iter().filter_map(|q| crossing(p, q, xa, xb)));
            }
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            let mut cells: Vec<Vec<(u32, f64)>> = vec![Vec::new(); height as usize];
            for s in xs.windows(2) {
                let (sa, sb, mid) = (s[0], s[1], 0.5 * (s[0] + s[1]));
                let mut active: Vec<&Edge> =
                    edges.iter().filter(|e| e.x0 < mid && e.x1 > mid).collect();
                active.sort_by(|a, b| a.y_at(mid).total_cmp(&b.y_at(mid)));
                let mut winding = vec![0; polys.len()];
                let mut top: Option<(f64, f64)> = None;
                for k in 0..=active.len() {
                    let bottom = active.get(k).map(|e| (e.y_at(sa), e.y_at(sb)));
                    let owner = (0..polys.len())
                        .rev()
                        .find(|&o| holds(polys[o].rule, winding[o]))
                        .map_or(BACKGROUND, |o| o as u32);
                    for r in 0..height {
                        let row = f64::from(r);
                        let above = |h: Option<(f64, f64)>, beyond: f64| match h {
                            None => beyond,
                            Some((a, b)) => area_above(a - row, b - row, sb - sa),
                        };
                        let area = (above(bottom, sb - sa) - above(top, 0.0)).max(0.0);
                        if area > 0.0 {
                            add(&mut cells[r as usize], owner, area);
                        }
                    }
                    if let Some(e) = active.get(k) {
                        winding[e.owner as usize] += e.wind;
                    }
                    top = bottom;
                }
            }
            for (y, mut cell) in cells.into_iter().enumerate() {
                let total: f64 = cell.iter().map(|c| c.1).sum();
                cell.sort_by_key(|c| c.0);
                out[y * width as usize + x as usize] =
                    cell.into_iter().map(|(o, a)| (o, a / total)).collect();
            }
        }
        out
    }

    fn swept(polys: &[Region], width: u32, height: u32) -> Vec<Vec<(u32, f64)>> {
        let mut out = vec![vec![(BACKGROUND, 1.0)]; (width * height) as usize];
        for (x, rows) in sweep(polys, [0, 0, width, height]) {
            for_rows(&rows, |y, owners| {
                out[(y * width + x) as usize] = owners.to_vec();
            });
        }
        out
    }

    #[test]
    fn the_event_sweep_matches_the_slab_by_slab_reference() {
        let mut rng = Pcg64::seed_from_u64(1);
        for round in 0..80 {
            let polys: Vec<Region> = (0..rng.random_range(1..7))
                .map(|_| Region {
                    points: (0..rng.random_range(3..9))
                        .map(|_| {
                            // On the 1/256 grid, some on pixel lines.
                            let mut v = || {
                                let t: f64 = rng.random_range(-3.0..15.0);
                                if rng.random_bool(0.2) {
                                    t.round()
                                } else {
                                    (t * 256.0).round() / 256.0
                                }
                            };
                            [v(), v()]
                        })
                        .collect(),
                    rule: if rng.random_bool(0.5) {
                        FillRule::EvenOdd
                    } else {
                        FillRule::NonZero
                    },
                })
                .collect();
            let mut polys = polys;
            if round % 2 == 1 {
                // Copies moved by whole pixels: crossings at the same x, or
                // a rounding step apart, in several places of a column.
                let copies: Vec<Region> = polys
                    .iter()
                    .map(|p| Region {
                        points: p.points.iter().map(|q| [q[0], q[1] + 5.0]).collect(),
                        rule: p.rule,
                    })
                    .collect();
                polys.extend(copies);
            }
            let (a, b) = (swept(&polys, 12, 12), reference(&polys, 12, 12));
            for (i, (p, q)) in a.iter().zip(&b).enumerate() {
                let visible = |v: &[(u32, f64)]| -> Vec<(u32, f64)> {
                    v.iter().copied().filter(|c| c.1 > 1e-12).collect()
                };
                let (p, q) = (visible(p), visible(q));
                assert_eq!(p.len(), q.len(), "round {round}, pixel {i}: {p:?} vs {q:?}");
                for (u, v) in p.iter().zip(&q) {
                    assert!(
                        u.0 == v.0 && (u.1 - v.1).abs() < 1e-9,
                        "round {round}, pixel {i}: {p:?} vs {q:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn area_above_an_edge_in_closed_form() {
        // Flat at half height: half the slab.
        assert_eq!(area_above(0.5, 0.5, 1.0), 0.5);
        // A diagonal corner to corner: half.
        assert_eq!(area_above(0.0, 1.0, 1.0), 0.5);
        // Rising from 0.5 to 1.5: the triangle missing is 1/8.
        assert_eq!(area_above(0.5, 1.5, 1.0), 1.0 - 0.125);
        // Entirely above or below the row.
        assert_eq!(area_above(1.0, 7.0, 0.25), 0.25);
        assert_eq!(area_above(-3.0, 0.0, 0.25), 0.0);
        // Across the whole row, from -1 to 2: the mean of the clamped height.
        assert!((area_above(-1.0, 2.0, 3.0) - 1.5).abs() < 1e-15);
        // Symmetric in direction.
        assert_eq!(area_above(0.2, 0.9, 0.5), area_above(0.9, 0.2, 0.5));
    }

    #[test]
    fn crossings_are_found_inside_the_column_only() {
        let e = |x0: f64, y0: f64, x1: f64, y1: f64| Edge {
            x0,
            y0,
            x1,
            y1,
            slope: (y1 - y0) / (x1 - x0),
            wind: 1,
            owner: 0,
        };
        let c = crossing(&e(0.0, 0.0, 4.0, 4.0), &e(0.0, 4.0, 4.0, 0.0), 1.0, 3.0);
        assert_eq!(c, Some(2.0));
        assert_eq!(
            crossing(&e(0.0, 0.0, 4.0, 4.0), &e(0.0, 4.0, 4.0, 0.0), 2.0, 3.0),
            None
        );
        // Touching at an endpoint is not a crossing.
        assert_eq!(
            crossing(&e(0.0, 0.0, 2.0, 2.0), &e(0.0, 4.0, 2.0, 2.0), 0.0, 3.0),
            None
        );
    }

    #[test]
    fn crossings_a_rounding_step_apart_are_both_made() {
        // Two line regions of assets/lines.toml and their copies 128 px
        // lower: the copies' crossings come out one ulp to the right, so
        // the first pair's swap has a slab one ulp wide to be decided in.
        let quad = |x: [f64; 4], y0: f64, y1: f64| Region {
            points: vec![[x[0], y0], [x[1], y1], [x[2], y1], [x[3], y0]],
            rule: FillRule::NonZero,
        };
        let (a, b) = (
            [27.75, 7.75, 8.75, 28.75],
            [18.8515625, 7.8515625, 8.8515625, 19.8515625],
        );
        let polys = vec![
            quad(a, 5.0, 45.0),
            quad(b, 8.0, 45.0),
            quad(a, 133.0, 173.0),
            quad(b, 136.0, 173.0),
        ];
        let (got, want) = (swept(&polys, 24, 48), reference(&polys, 24, 48));
        // Pixel (10, 38): covered by both regions and part background.
        let px = &got[38 * 24 + 10];
        assert_eq!(px.len(), 3, "{px:?}");
        for (p, q) in got.iter().zip(&want) {
            let visible = |v: &[(u32, f64)]| -> Vec<(u32, f64)> {
                v.iter().copied().filter(|c| c.1 > 1e-12).collect()
            };
            let (p, q) = (visible(p), visible(q));
            assert_eq!(p.len(), q.len(), "{p:?} vs {q:?}");
            for (u, v) in p.iter().zip(&q) {
                assert!(u.0 == v.0 && (u.1 - v.1).abs() < 1e-9, "{p:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn a_star_of_lines_through_one_point_matches_the_reference() {
        // Line regions from and through the centre: thousands of crossings
        // within a pixel or two, many at the same x or a rounding step
        // apart.
        let mut rng = Pcg64::seed_from_u64(3);
        let mut shapes = Vec::new();
        for k in 0..40 {
            let to = [rng.random_range(0..20), rng.random_range(0..20)];
            let from = if k % 2 == 0 {
                [10, 10]
            } else {
                [20 - to[0], 20 - to[1]]
            };
            shapes.push(Shape::Line(crate::scene::Line {
                from,
                to,
                algorithm: crate::scene::LineAlgorithm::Bresenham,
                color: [255, 255, 255],
            }));
        }
        let scene = Scene2D {
            width: 20,
            height: 20,
            background: [0, 0, 0],
            shapes,
            clip: None,
        };
        let (polys, _) = regions(&scene);
        let (got, want) = (swept(&polys, 20, 20), reference(&polys, 20, 20));
        for (i, (p, q)) in got.iter().zip(&want).enumerate() {
            let visible = |v: &[(u32, f64)]| -> Vec<(u32, f64)> {
                v.iter().copied().filter(|c| c.1 > 1e-12).collect()
            };
            let (p, q) = (visible(p), visible(q));
            assert_eq!(p.len(), q.len(), "pixel {i}: {p:?} vs {q:?}");
            for (u, v) in p.iter().zip(&q) {
                assert!(
                    u.0 == v.0 && (u.1 - v.1).abs() < 1e-9,
                    "pixel {i}: {p:?} vs {q:?}"
                );
            }
        }
    }
}
