//! Exact analytic area sampling of 2D scenes, on the host in f64: the
//! ground truth the accuracy report measures every other method against.
//!
//! One sweep over all shapes at once. Each pixel column is cut into
//! x-slabs at every vertex and every crossing of two edges inside it, so
//! that no two edges cross inside a slab. There the edges are sorted by y
//! at the slab's middle and walked top to bottom, keeping each polygon's
//! winding number; each gap between consecutive edges is a trapezoid owned
//! by the latest polygon whose fill rule holds there (painter's order), or
//! by the background. The trapezoid's area in each pixel row is integrated
//! in closed form (the integral of a linear function clamped to the row).
//! Self-intersecting polygons and both fill rules are therefore exact, and
//! so are edges on pixel boundaries and coincident edges.
//!
//! Lines count as their one-pixel-thick region (`sampling::line_region`),
//! the same shape every sampling method sees: a documented choice.
//!
//! The conflation artifact: blending each shape's own coverage fraction in
//! turn (`coverage_conflated`, the common vector-renderer way) lets the
//! background bleed through where two shapes abut, because two halves of a
//! pixel blended one after the other leave a quarter of what was under
//! them. `coverage` resolves it by giving each pixel the exact visible area
//! of each shape from the one sweep: a shared edge splits the pixel, and no
//! background is left where the shapes' union covers it.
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
    for (x, rows) in sweep(&polys, scene.clip_rect(), Mode::Visible) {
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
    for (x, rows) in sweep(&polys, scene.clip_rect(), Mode::Each) {
        for_rows(&rows, |y, owners| {
            let px = &mut out[(y * scene.width + x) as usize];
            // Owners come in drawing order, the background last.
            for &(o, a) in owners.iter().filter(|(o, _)| *o != BACKGROUND) {
                let oc = to_f64(colors[o as usize]);
                for i in 0..3 {
                    px[i] = px[i] * (1.0 - a) + oc[i] * a;
                }
            }
        });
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
    for (x, rows) in sweep(&[poly], [0, 0, width, height], Mode::Visible) {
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
fn for_rows(entries: &[(u32, u32, f64)], mut f: impl FnMut(u32, &[(u32, f64)])) {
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

/// Who gets a gap's area.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The topmost polygon whose rule holds (or the background).
    Visible,
    /// Every polygon whose rule holds (each one's own coverage).
    Each,
}

/// A non-vertical edge, left to right; `wind` is +1 where the polygon's
/// edge runs towards +x.
#[derive(Clone, Copy, Debug)]
struct Edge {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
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
            self.y0 + (x - self.x0) * (self.y1 - self.y0) / (self.x1 - self.x0)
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
fn sweep(polys: &[Region], clip: [u32; 4], mode: Mode) -> Vec<(u32, Vec<(u32, u32, f64)>)> {
    let [cx0, cy0, cx1, cy1] = clip;
    if cx0 >= cx1 || cy0 >= cy1 || polys.is_empty() {
        return Vec::new();
    }
    let edges = edges(polys);
    let rules: Vec<FillRule> = polys.iter().map(|p| p.rule).collect();
    (cx0..cx1)
        .into_par_iter()
        .map_init(
            || Column::new(rules.len(), (cy1 - cy0) as usize),
            |col, x| (x, col.run(&edges, &rules, x, [cy0, cy1], mode)),
        )
        .filter(|(_, e)| !e.is_empty())
        .collect()
}

/// One column's working storage, reused across the columns of a thread.
struct Column {
    winding: Vec<i32>,
    /// Polygons whose rule holds in the current gap, ascending.
    inside: Vec<u32>,
    /// Per row: area per owner, and the row's summed gap area.
    cells: Vec<Vec<(u32, f64)>>,
    totals: Vec<f64>,
    here: Vec<u32>,
    xs: Vec<f64>,
    active: Vec<(f64, u32)>,
    ends: Vec<(f64, f64)>,
}

impl Column {
    fn new(polygons: usize, rows: usize) -> Column {
        Column {
            winding: vec![0; polygons],
            inside: Vec::new(),
            cells: vec![Vec::new(); rows],
            totals: vec![0.0; rows],
            here: Vec::new(),
            xs: Vec::new(),
            active: Vec::new(),
            ends: Vec::new(),
        }
    }

    fn run(
        &mut self,
        edges: &[Edge],
        rules: &[FillRule],
        x: u32,
        [r0, r1]: [u32; 2],
        mode: Mode,
    ) -> Vec<(u32, u32, f64)> {
        let (xa, xb) = (f64::from(x), f64::from(x) + 1.0);
        self.here.clear();
        self.here.extend(
            (0..edges.len() as u32).filter(|&i| edges[i as usize].x0 < xb && edges[i as usize].x1 > xa),
        );
        if self.here.is_empty() {
            return Vec::new();
        }
        self.breakpoints(edges, xa, xb);
        for k in 1..self.xs.len() {
            let (sa, sb) = (self.xs[k - 1], self.xs[k]);
            self.slab(edges, rules, sa, sb, [r0, r1], mode);
        }
        let mut out = Vec::new();
        for (i, cell) in self.cells.iter_mut().enumerate() {
            let total = self.totals[i];
            if !cell.is_empty() && total > 0.0 && cell.iter().any(|(o, _)| *o != BACKGROUND) {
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
        self.xs.clear();
        self.xs.extend([xa, xb]);
        for &i in &self.here {
            let e = &edges[i as usize];
            for v in [e.x0, e.x1] {
                if v > xa && v < xb {
                    self.xs.push(v);
                }
            }
        }
        // Edges by the top of their y range in the column: only edges whose
        // ranges overlap can cross.
        self.ends.clear();
        self.ends.extend(self.here.iter().map(|&i| {
            let e = &edges[i as usize];
            let (a, b) = (e.y_at(xa), e.y_at(xb));
            (a.min(b), a.max(b))
        }));
        let mut by_top: Vec<usize> = (0..self.here.len()).collect();
        by_top.sort_unstable_by(|&a, &b| self.ends[a].0.total_cmp(&self.ends[b].0));
        for (k, &a) in by_top.iter().enumerate() {
            let bottom = self.ends[a].1;
            for &b in &by_top[k + 1..] {
                if self.ends[b].0 > bottom {
                    break;
                }
                let (p, q) = (
                    &edges[self.here[a] as usize],
                    &edges[self.here[b] as usize],
                );
                if let Some(c) = crossing(p, q, xa, xb) {
                    self.xs.push(c);
                }
            }
        }
        self.xs.sort_unstable_by(f64::total_cmp);
        self.xs.dedup();
    }

    /// Walks the edges spanning [sa, sb] top to bottom and hands each gap's
    /// area per row to its owners.
    fn slab(
        &mut self,
        edges: &[Edge],
        rules: &[FillRule],
        sa: f64,
        sb: f64,
        rows: [u32; 2],
        mode: Mode,
    ) {
        let w = sb - sa;
        if w <= 0.0 {
            return;
        }
        let mid = 0.5 * (sa + sb);
        self.active.clear();
        self.active.extend(self.here.iter().filter_map(|&i| {
            let e = &edges[i as usize];
            (e.x0 <= sa && e.x1 >= sb).then(|| (e.y_at(mid), i))
        }));
        self.active.sort_unstable_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(edges[a.1 as usize].owner.cmp(&edges[b.1 as usize].owner))
                .then(a.1.cmp(&b.1))
        });
        let mut top: Option<(f64, f64)> = None;
        for k in 0..=self.active.len() {
            let edge = self.active.get(k).map(|&(_, i)| &edges[i as usize]);
            let bottom = edge.map(|e| (e.y_at(sa), e.y_at(sb)));
            self.gap(top, bottom, w, rows, mode);
            if let Some(e) = edge {
                let o = e.owner as usize;
                let was = holds(rules[o], self.winding[o]);
                self.winding[o] += e.wind;
                let is = holds(rules[o], self.winding[o]);
                if was != is {
                    let pos = self.inside.binary_search(&e.owner);
                    match (is, pos) {
                        (true, Err(p)) => self.inside.insert(p, e.owner),
                        (false, Ok(p)) => {
                            self.inside.remove(p);
                        }
                        _ => {}
                    }
                }
            }
            top = bottom;
        }
        debug_assert!(self.inside.is_empty());
    }

    /// The gap between `top` and `bottom` (y at the slab's two sides; None:
    /// beyond every edge) over a slab `w` wide, per row.
    fn gap(
        &mut self,
        top: Option<(f64, f64)>,
        bottom: Option<(f64, f64)>,
        w: f64,
        [r0, r1]: [u32; 2],
        mode: Mode,
    ) {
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
            let below = |h: Option<(f64, f64)>, beyond: f64| match h {
                None => beyond,
                Some((a, b)) => area_above(a - row, b - row, w),
            };
            let area = (below(bottom, w) - below(top, 0.0)).max(0.0);
            if area == 0.0 {
                continue;
            }
            let i = (r - r0) as usize;
            self.totals[i] += area;
            let cell = &mut self.cells[i];
            match (mode, self.inside.last()) {
                (_, None) => add(cell, BACKGROUND, area),
                (Mode::Visible, Some(&o)) => add(cell, o, area),
                (Mode::Each, Some(_)) => {
                    for &o in &self.inside {
                        add(cell, o, area);
                    }
                }
            }
        }
    }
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
        let x = l + (r - l) * (dl / (dl - dr));
        (x > xa && x < xb).then_some(x)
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
        let e = |x0, y0, x1, y1| Edge {
            x0,
            y0,
            x1,
            y1,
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
}
