//! Spatial partitions for first-hit queries over triangles: a uniform voxel
//! grid, an octree and kd-trees (BSP trees with axis-aligned planes) split
//! by the surface-area heuristic or at the median, built on the host.
//!
//! Every structure must return the first hit brute force returns, ties
//! included. The tie rule: the smallest `t`, and among equal `t` the lowest
//! triangle index. A triangle is put in every cell its bounding box meets
//! (conservative), and traversal visits cells in ray order and stops only
//! when the best hit so far lies *strictly* before the current cell's exit
//! (less a relative margin for the rounding of cell boundaries): a
//! triangle hit at the same `t` in the next cell, with a lower index, is
//! then still seen.

use glam::DVec3;

use super::triangle::Sheared;
use super::Ray;

/// Triangles by index, and the first-hit query against them.
pub struct Triangles {
    pub v: Vec<[DVec3; 3]>,
}

/// A first hit: parameter and triangle index.
pub type Hit = (f64, u32);

/// What a query did, for the partitions bench.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    /// Cells or nodes visited.
    pub steps: u64,
    /// Ray-triangle tests made.
    pub tests: u64,
}

impl Triangles {
    /// The first hit by testing every triangle.
    pub fn brute_force(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let s = Sheared::new(ray);
        let mut best: Option<Hit> = None;
        for (i, v) in self.v.iter().enumerate() {
            consider(&s, *v, i as u32, (0.0, t_max), &mut best);
        }
        best
    }

    fn bounds(&self, i: usize) -> Aabb {
        let v = self.v[i];
        Aabb {
            lo: v[0].min(v[1]).min(v[2]),
            hi: v[0].max(v[1]).max(v[2]),
        }
    }

    /// The triangles' box, grown by a relative 1e-9 so a hit on its faces
    /// is inside it whatever the rounding of the slab test.
    fn all_bounds(&self) -> Aabb {
        let b = (0..self.v.len()).fold(Aabb::empty(), |b, i| b.union(&self.bounds(i)));
        let grow = (b.hi - b.lo)
            .max_element()
            .max(b.lo.abs().max(b.hi.abs()).max_element())
            * 1e-9
            + 1e-300;
        Aabb {
            lo: b.lo - DVec3::splat(grow),
            hi: b.hi + DVec3::splat(grow),
        }
    }
}

/// Tests triangle `i` and keeps it when it beats `best` under the tie rule.
fn consider(
    s: &Sheared,
    v: [DVec3; 3],
    i: u32,
    (t_min, t_max): (f64, f64),
    best: &mut Option<Hit>,
) {
    // Inclusive of the current best t, so an equal t with a lower index wins.
    let limit = best.map_or(t_max, |(t, _)| t.next_up());
    if let Some((t, _)) = s.hit(v, t_min, limit) {
        let better = match *best {
            None => true,
            Some((bt, bi)) => t < bt || (t == bt && i < bi),
        };
        if better {
            *best = Some((t, i));
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Aabb {
    fn empty() -> Aabb {
        Aabb {
            lo: DVec3::INFINITY,
            hi: DVec3::NEG_INFINITY,
        }
    }

    fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    fn overlaps(&self, o: &Aabb) -> bool {
        self.lo.cmple(o.hi).all() && o.lo.cmple(self.hi).all()
    }

    fn area(&self) -> f64 {
        let d = (self.hi - self.lo).max(DVec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// The parameter range of `ray` inside the box (slabs), if any.
    fn clip(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for a in 0..3 {
            let inv = 1.0 / ray.dir[a];
            let (mut ta, mut tb) = (
                (self.lo[a] - ray.origin[a]) * inv,
                (self.hi[a] - ray.origin[a]) * inv,
            );
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            // NaN (0 * inf) when the ray lies in a slab face: no limit.
            if !ta.is_nan() {
                t0 = t0.max(ta);
            }
            if !tb.is_nan() {
                t1 = t1.min(tb);
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

/// The margin by which traversal keeps going past a cell's exit: cell
/// boundaries are computed in f64, so a hit exactly on one may be found a
/// cell late.
fn margin(t: f64) -> f64 {
    1e-9 * t.abs().max(1e-12)
}

/// A uniform grid of voxels, each listing the triangles whose bounding box
/// meets it; traversed by 3D DDA (Amanatides & Woo).
pub struct Grid {
    bounds: Aabb,
    res: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    /// About `per_cell` triangles per voxel on average.
    pub fn build(tris: &Triangles, per_cell: f64) -> Grid {
        let bounds = tris.all_bounds();
        let size = (bounds.hi - bounds.lo).max(DVec3::splat(1e-12));
        let volume = size.x * size.y * size.z;
        let cells_wanted = (tris.v.len() as f64 / per_cell).max(1.0);
        let k = (cells_wanted / volume).cbrt();
        let res = [0, 1, 2].map(|a| ((size[a] * k).ceil() as usize).clamp(1, 256));
        let mut cells = vec![Vec::new(); res[0] * res[1] * res[2]];
        let cell_size = size / DVec3::new(res[0] as f64, res[1] as f64, res[2] as f64);
        for i in 0..tris.v.len() {
            let b = tris.bounds(i);
            let lo = [0, 1, 2].map(|a| {
                (((b.lo[a] - bounds.lo[a]) / cell_size[a]).floor().max(0.0) as usize)
                    .min(res[a] - 1)
            });
            let hi = [0, 1, 2].map(|a| {
                (((b.hi[a] - bounds.lo[a]) / cell_size[a]).floor().max(0.0) as usize)
                    .min(res[a] - 1)
            });
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        cells[(z * res[1] + y) * res[0] + x].push(i as u32);
                    }
                }
            }
        }
        Grid { bounds, res, cells }
    }

    pub fn first_hit(
        &self,
        tris: &Triangles,
        ray: &Ray,
        t_max: f64,
        work: &mut Work,
    ) -> Option<Hit> {
        let t_min = 0.0;
        let (t_enter, t_exit) = self.bounds.clip(ray, t_max)?;
        let size = (self.bounds.hi - self.bounds.lo).max(DVec3::splat(1e-12));
        let cell = size / DVec3::new(self.res[0] as f64, self.res[1] as f64, self.res[2] as f64);
        let p = ray.at(t_enter);
        let mut idx = [0usize; 3];
        let mut step = [0i64; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for a in 0..3 {
            let c = (((p[a] - self.bounds.lo[a]) / cell[a]).floor().max(0.0) as usize)
                .min(self.res[a] - 1);
            idx[a] = c;
            let d = ray.dir[a];
            if d > 0.0 {
                step[a] = 1;
                t_next[a] = (self.bounds.lo[a] + (c + 1) as f64 * cell[a] - ray.origin[a]) / d;
                t_delta[a] = cell[a] / d;
            } else if d < 0.0 {
                step[a] = -1;
                t_next[a] = (self.bounds.lo[a] + c as f64 * cell[a] - ray.origin[a]) / d;
                t_delta[a] = -cell[a] / d;
            }
        }
        let s = Sheared::new(ray);
        let mut best: Option<Hit> = None;
        loop {
            work.steps += 1;
            let list = &self.cells[(idx[2] * self.res[1] + idx[1]) * self.res[0] + idx[0]];
            for &i in list {
                work.tests += 1;
                consider(&s, tris.v[i as usize], i, (t_min, t_max), &mut best);
            }
            let a = if t_next[0] <= t_next[1] && t_next[0] <= t_next[2] {
                0
            } else if t_next[1] <= t_next[2] {
                1
            } else {
                2
            };
            let cell_exit = t_next[a].min(t_exit);
            if let Some((t, _)) = best {
                if t + margin(t) < cell_exit {
                    return best;
                }
            }
            if t_next[a] > t_exit + margin(t_exit) {
                return best;
            }
            let n = idx[a] as i64 + step[a];
            if n < 0 || n >= self.res[a] as i64 {
                return best;
            }
            idx[a] = n as usize;
            t_next[a] += t_delta[a];
        }
    }
}

/// How a kd-tree picks its planes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    /// The surface-area heuristic over candidate planes at box edges.
    Sah,
    /// The median of the triangles' centres on the longest axis.
    Median,
    /// The box's middle on every axis in turn, eight children per level: an
    /// octree, stored as three binary levels.
    Octree,
}

enum Node {
    Leaf(Vec<u32>),
    Inner {
        axis: usize,
        at: f64,
        below: Box<Node>,
        above: Box<Node>,
    },
}

/// A kd-tree (or an octree, see [`Split::Octree`]).
pub struct KdTree {
    bounds: Aabb,
    root: Node,
}

const LEAF: usize = 4;
const MAX_DEPTH: usize = 24;

impl KdTree {
    pub fn build(tris: &Triangles, split: Split) -> KdTree {
        let bounds = tris.all_bounds();
        let all: Vec<u32> = (0..tris.v.len() as u32).collect();
        KdTree {
            bounds,
            root: build(tris, &all, bounds, split, 0),
        }
    }

    pub fn first_hit(
        &self,
        tris: &Triangles,
        ray: &Ray,
        t_max: f64,
        work: &mut Work,
    ) -> Option<Hit> {
        self.first_hit_between(tris, ray, 0.0, t_max, work)
    }

    /// [`KdTree::first_hit`] with `t_min < t < t_max` (a secondary ray
    /// leaving a surface).
    pub fn first_hit_between(
        &self,
        tris: &Triangles,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        work: &mut Work,
    ) -> Option<Hit> {
        let (t0, t1) = self.bounds.clip(ray, t_max)?;
        let s = Sheared::new(ray);
        let mut best: Option<Hit> = None;
        // Near-to-far with an explicit stack of (node, t_min, t_max).
        let mut stack: Vec<(&Node, f64, f64)> = vec![(&self.root, t0, t1)];
        while let Some((node, lo, hi)) = stack.pop() {
            if let Some((t, _)) = best {
                if t + margin(t) < lo {
                    continue;
                }
            }
            work.steps += 1;
            match node {
                Node::Leaf(list) => {
                    for &i in list {
                        work.tests += 1;
                        consider(&s, tris.v[i as usize], i, (t_min, t_max), &mut best);
                    }
                }
                Node::Inner {
                    axis,
                    at,
                    below,
                    above,
                } => {
                    let (o, d) = (ray.origin[*axis], ray.dir[*axis]);
                    let (near, far) = if o < *at || (o == *at && d <= 0.0) {
                        (below, above)
                    } else {
                        (above, below)
                    };
                    if d == 0.0 {
                        stack.push((near, lo, hi));
                        continue;
                    }
                    let t_split = (at - o) / d;
                    // Keep both sides around the plane (margin): a hit on
                    // the plane itself is then seen from either side.
                    if t_split > hi + margin(hi) || t_split < 0.0 {
                        stack.push((near, lo, hi));
                    } else if t_split < lo - margin(lo) {
                        stack.push((far, lo, hi));
                    } else {
                        stack.push((far, t_split.min(hi), hi));
                        stack.push((near, lo, t_split.max(lo)));
                    }
                }
            }
        }
        best
    }
}

fn build(tris: &Triangles, items: &[u32], bounds: Aabb, split: Split, depth: usize) -> Node {
    if items.len() <= LEAF || depth >= MAX_DEPTH {
        return Node::Leaf(items.to_vec());
    }
    let choice = match split {
        Split::Octree => {
            let axis = depth % 3;
            Some((axis, 0.5 * (bounds.lo[axis] + bounds.hi[axis])))
        }
        Split::Median => {
            let size = bounds.hi - bounds.lo;
            let axis = if size.x >= size.y && size.x >= size.z {
                0
            } else if size.y >= size.z {
                1
            } else {
                2
            };
            let mut c: Vec<f64> = items
                .iter()
                .map(|&i| {
                    let b = tris.bounds(i as usize);
                    0.5 * (b.lo[axis] + b.hi[axis])
                })
                .collect();
            c.sort_by(f64::total_cmp);
            Some((axis, c[c.len() / 2]))
        }
        Split::Sah => sah(tris, items, bounds),
    };
    let Some((axis, at)) = choice else {
        return Node::Leaf(items.to_vec());
    };
    let (mut lo_box, mut hi_box) = (bounds, bounds);
    lo_box.hi[axis] = at;
    hi_box.lo[axis] = at;
    let below: Vec<u32> = items
        .iter()
        .copied()
        .filter(|&i| tris.bounds(i as usize).overlaps(&lo_box))
        .collect();
    let above: Vec<u32> = items
        .iter()
        .copied()
        .filter(|&i| tris.bounds(i as usize).overlaps(&hi_box))
        .collect();
    // A split that separates nothing only grows the tree.
    if below.len() == items.len() && above.len() == items.len() && split != Split::Octree {
        return Node::Leaf(items.to_vec());
    }
    Node::Inner {
        axis,
        at,
        below: Box::new(build(tris, &below, lo_box, split, depth + 1)),
        above: Box::new(build(tris, &above, hi_box, split, depth + 1)),
    }
}

/// The SAH's best plane among the triangles' box edges (sampled to at most
/// 32 candidates per axis), or None when no plane beats a leaf.
fn sah(tris: &Triangles, items: &[u32], bounds: Aabb) -> Option<(usize, f64)> {
    const TRAVERSE: f64 = 1.0;
    const TEST: f64 = 1.5;
    let parent = bounds.area().max(1e-300);
    let mut best: Option<(f64, usize, f64)> = None;
    let boxes: Vec<Aabb> = items.iter().map(|&i| tris.bounds(i as usize)).collect();
    for axis in 0..3 {
        let mut candidates: Vec<f64> = boxes
            .iter()
            .flat_map(|b| [b.lo[axis], b.hi[axis]])
            .filter(|&p| p > bounds.lo[axis] && p < bounds.hi[axis])
            .collect();
        candidates.sort_by(f64::total_cmp);
        candidates.dedup();
        let stride = (candidates.len() / 32).max(1);
        for &at in candidates.iter().step_by(stride) {
            let below = boxes.iter().filter(|b| b.lo[axis] <= at).count();
            let above = boxes.iter().filter(|b| b.hi[axis] >= at).count();
            let (mut lo_box, mut hi_box) = (bounds, bounds);
            lo_box.hi[axis] = at;
            hi_box.lo[axis] = at;
            let cost = TRAVERSE
                + TEST * (lo_box.area() * below as f64 + hi_box.area() * above as f64) / parent;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, at));
            }
        }
    }
    let leaf = TEST * items.len() as f64;
    best.filter(|&(c, _, _)| c < leaf).map(|(_, a, at)| (a, at))
}

/// A structure flattened into the arrays a GPU traversal reads
/// (`src/raster/partitions.rs`): the box it was built in (already grown),
/// its nodes or cells, and the triangle index lists they point into.
#[derive(Clone, Debug, PartialEq)]
pub struct Flat {
    pub lo: DVec3,
    pub hi: DVec3,
    pub kind: FlatKind,
    /// Triangle indices, each cell's or leaf's list in turn.
    pub items: Vec<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum FlatKind {
    /// `first[c]..first[c + 1]` is cell c's list, cells x fastest.
    Grid { res: [u32; 3], first: Vec<u32> },
    /// Pre-order nodes, 16 bytes each (one record, so a million-triangle
    /// tree's nodes need few storage-buffer bindings): `[below, above |
    /// axis << 30, plane's f64 bits low, high]` for an inner node, `[first
    /// item, count | FLAT_LEAF << 30, 0, 0]` for a leaf (indices and
    /// counts below 2^30).
    Tree { nodes: Vec<[u32; 4]>, depth: usize },
}

/// The `axis` a flattened leaf carries.
pub const FLAT_LEAF: u32 = crate::constants::PARTITION_LEAF;
/// The bit above a flattened node's child or count where its axis starts.
pub const FLAT_AXIS_SHIFT: u32 = crate::constants::PARTITION_AXIS_SHIFT;

impl Flat {
    /// Bytes of the arrays (not counting the triangles themselves).
    pub fn bytes(&self) -> usize {
        let lists = 4 * self.items.len();
        lists
            + match &self.kind {
                FlatKind::Grid { first, .. } => 4 * first.len(),
                FlatKind::Tree { nodes, .. } => 16 * nodes.len(),
            }
    }
}

impl Grid {
    pub fn flatten(&self) -> Flat {
        let mut first = Vec::with_capacity(self.cells.len() + 1);
        let mut items = Vec::new();
        for c in &self.cells {
            first.push(items.len() as u32);
            items.extend_from_slice(c);
        }
        first.push(items.len() as u32);
        Flat {
            lo: self.bounds.lo,
            hi: self.bounds.hi,
            kind: FlatKind::Grid {
                res: self.res.map(|r| r as u32),
                first,
            },
            items,
        }
    }
}

impl KdTree {
    pub fn flatten(&self) -> Flat {
        let (mut nodes, mut items) = (Vec::new(), Vec::new());
        let depth = flatten_node(&self.root, 0, &mut nodes, &mut items);
        Flat {
            lo: self.bounds.lo,
            hi: self.bounds.hi,
            kind: FlatKind::Tree { nodes, depth },
            items,
        }
    }
}

/// Appends `node` and its subtree in pre-order; returns the subtree's depth
/// below `depth`'s level (a lone leaf: 0).
fn flatten_node(
    node: &Node,
    depth: usize,
    nodes: &mut Vec<[u32; 4]>,
    items: &mut Vec<u32>,
) -> usize {
    let me = nodes.len();
    match node {
        Node::Leaf(list) => {
            nodes.push([
                items.len() as u32,
                list.len() as u32 | FLAT_LEAF << FLAT_AXIS_SHIFT,
                0,
                0,
            ]);
            items.extend_from_slice(list);
            depth
        }
        Node::Inner {
            axis,
            at: plane,
            below,
            above,
        } => {
            let bits = plane.to_bits();
            nodes.push([0, 0, bits as u32, (bits >> 32) as u32]);
            nodes[me][0] = nodes.len() as u32;
            let a = flatten_node(below, depth + 1, nodes, items);
            nodes[me][1] = nodes.len() as u32 | (*axis as u32) << FLAT_AXIS_SHIFT;
            let b = flatten_node(above, depth + 1, nodes, items);
            a.max(b)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A bumpy closed sphere plus a grid of coplanar squares (ties).
    fn soup() -> Triangles {
        let mut v = Vec::new();
        let (nu, nv) = (24, 12);
        let at = |i: usize, j: usize| {
            let (u, w) = (
                std::f64::consts::TAU * i as f64 / nu as f64,
                std::f64::consts::PI * j as f64 / nv as f64,
            );
            let r = 1.0 + 0.1 * (3.0 * u).sin() * (2.0 * w).sin();
            DVec3::new(r * w.sin() * u.cos(), r * w.cos(), r * w.sin() * u.sin())
        };
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                v.push([a, b, c]);
                v.push([a, c, d]);
            }
        }
        // Coplanar squares at z = -1.5, each drawn twice (exact ties).
        for x in -3..3 {
            for y in -3..3 {
                let (x0, y0) = (x as f64 * 0.5, y as f64 * 0.5);
                let q = [
                    DVec3::new(x0, y0, -1.5),
                    DVec3::new(x0 + 0.5, y0, -1.5),
                    DVec3::new(x0 + 0.5, y0 + 0.5, -1.5),
                    DVec3::new(x0, y0 + 0.5, -1.5),
                ];
                for _ in 0..2 {
                    v.push([q[0], q[1], q[2]]);
                    v.push([q[0], q[2], q[3]]);
                }
            }
        }
        Triangles { v }
    }

    #[test]
    fn every_structure_returns_brute_force_s_first_hit() {
        let tris = soup();
        let grid = Grid::build(&tris, 2.0);
        let trees = [Split::Sah, Split::Median, Split::Octree].map(|s| KdTree::build(&tris, s));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut hits = 0;
        for k in 0..20_000 {
            let origin = DVec3::new(
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
            );
            // Aim some rays at vertices and edges, where ties live.
            let target = if k % 3 == 0 {
                let t = tris.v[rng.random_range(0..tris.v.len())];
                let s = rng.random_range(0.0..1.0);
                t[0] + (t[1] - t[0]) * if k % 2 == 0 { 0.0 } else { s }
            } else {
                DVec3::new(
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.6..1.5),
                )
            };
            let ray = Ray {
                origin,
                dir: target - origin,
            };
            let expect = tris.brute_force(&ray, 1e30);
            hits += usize::from(expect.is_some());
            let mut w = Work::default();
            assert_eq!(
                grid.first_hit(&tris, &ray, 1e30, &mut w),
                expect,
                "grid, ray {k}"
            );
            for (tree, name) in trees.iter().zip(["sah", "median", "octree"]) {
                assert_eq!(
                    tree.first_hit(&tris, &ray, 1e30, &mut w),
                    expect,
                    "{name}, ray {k}"
                );
            }
        }
        assert!(hits > 10_000, "{hits} rays hit");
    }
}
