//! The per-triangle strategy: one invocation per triangle (per tile of its
//! bounding box), testing every pixel centre there with exact integer edge
//! functions, as Nanite's software rasterizer does for small triangles.
//!
//! The scanline band fill (`compute`) sets up every edge of a triangle for
//! each band of rows and then walks the rows, which costs the same loop
//! passes for a 1 px² triangle as for a 16-row one; here a small triangle
//! is a few edge tests per pixel of its bounding box. It runs inside the
//! compute strategy's frame (`compute::ComputeRaster`, `compute_mesh`):
//! lines and polygons of more than three points still go to the existing
//! line and scanline passes, and the triangles a [`Routing`] picks come
//! here (`raster_triangles.comp` in 2D, `raster_mesh_triangles.comp` for
//! the 3D visibility buffer, both over `triangle_tile.glsl`). Order is kept
//! as in every compute pass: `atomicMax` of 1-based scene ids in 2D,
//! `atomicMin` of depth|id in 3D, then the shared resolve or shade pass.
//!
//! lavapipe counts loop passes per SIMD vector of 8 lanes and cuts them
//! after 65535, so a triangle's bounding box (cut to the target and the
//! clip) is split into tiles of at most `tile_shape` pixels, each a work
//! item sized by `tile_iterations`; a large triangle becomes many items,
//! which also spreads it over lavapipe's threads. How the items are ordered
//! is [`Order`]: lavapipe gives each of its threads one contiguous block of
//! a dispatch's workgroups, and a vector costs as much as its largest lane.
//! `Balanced` is the default on that reasoning; on the 2-core machine this
//! was measured on, shared with other work (load average 3-8), the orders
//! did not differ beyond the noise: balanced / scene order 0.59-1.27 over
//! five runs of four mixes (`examples/triangle_sweep.rs`), with no
//! consistent sign.

use super::completion::SENTINEL_PASSES;
use super::compute::covered_rows;
use super::strategy::{Draws, Registration, Runs, StrategyInfo};
use crate::constants::{LOOP_BUDGET, WORKGROUP_SIZE};
use crate::gpu::{GpuError, GpuResult};

/// How the per-triangle work items are ordered in their dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// Scene order, as the triangles come.
    Scene,
    /// Grouped by cost class (cheapest first), so the lanes of one SIMD
    /// vector have similar loops, but the costly items all end up in the
    /// last thread's block.
    Sorted,
    /// Grouped by cost class, then whole workgroups dealt in bit-reversed
    /// order, so every contiguous half (quarter, ...) of the dispatch gets
    /// an even sample of the cost classes: each of lavapipe's threads gets
    /// as much work as the others, and vectors stay uniform.
    Balanced,
}

/// Which triangles a compute strategy draws per triangle rather than with
/// the scanline band fill, and in what order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Routing {
    /// Triangles of screen area (px²) below this go to the per-triangle
    /// pass; the others, and every polygon of more points, to the scanline
    /// pass. 0: none (the plain compute strategy); infinity: all.
    pub below_px2: f64,
    pub order: Order,
}

impl Routing {
    /// Every triangle by the scanline pass (the `compute` strategy).
    pub const SCANLINE: Routing = Routing {
        below_px2: 0.0,
        order: Order::Balanced,
    };
    /// Every triangle by the per-triangle pass.
    pub const PER_TRIANGLE: Routing = Routing {
        below_px2: f64::INFINITY,
        order: Order::Balanced,
    };

    /// Whether any triangle can go to the per-triangle pass.
    pub fn uses_triangle_pass(&self) -> bool {
        self.below_px2 > 0.0
    }

    /// Whether the polygon `points` goes to the per-triangle pass.
    pub fn per_triangle(&self, points: &[[i32; 2]]) -> bool {
        points.len() == 3 && area_px2(points) < self.below_px2
    }
}

/// Twice the signed area of triangle `p` in fixed-point units (exact).
fn twice_area(p: &[[i32; 2]]) -> i64 {
    let d = |i: usize, j: usize, k: usize| i64::from(p[i][k]) - i64::from(p[j][k]);
    d(1, 0, 0) * d(2, 0, 1) - d(1, 0, 1) * d(2, 0, 0)
}

/// Screen area of triangle `p` in px².
pub fn area_px2(p: &[[i32; 2]]) -> f64 {
    let one = f64::from(crate::constants::FIXED_ONE);
    twice_area(p).unsigned_abs() as f64 / (2.0 * one * one)
}

/// Loop passes, at most, of one SIMD vector whose lanes run tiles of at
/// most `rows` x `cols` pixels (`triangle_tile.glsl`): the row loop runs
/// rows + 1 passes (its exit included), each entering the column loop,
/// which runs cols + 1; then the completion sentinel.
pub(super) fn tile_iterations(rows: u64, cols: u64) -> u64 {
    (rows + 1) * (cols + 2) + u64::from(SENTINEL_PASSES) + 1
}

/// Largest tile (rows, columns) of a triangle's bounding box one work
/// item covers: at most 32 x 64 pixels, smaller only if `budget` (loop
/// passes per invocation) asks for less. Small tiles spread a large
/// triangle over many items (and threads); a triangle of up to 2048 px²
/// of bounding box is still one or two items.
pub(super) fn tile_shape(budget: u64) -> (u32, u32) {
    let mut rows = 32u32;
    while rows > 1 && tile_iterations(u64::from(rows), 2 * u64::from(rows)) > budget {
        rows /= 2;
    }
    (rows, 2 * rows)
}
const _: () = assert!((32 + 1) * (64 + 2) + 3 <= LOOP_BUDGET);

/// Tile items hold pixel coordinates in 16 bits: fine for every target a
/// Vulkan device makes (maxImageDimension2D is 16384 on lavapipe, 32768 at
/// most elsewhere), refused beyond.
pub(super) fn check_target(width: u32, height: u32) -> GpuResult<()> {
    if width.max(height) >= 1 << 16 {
        return Err(GpuError::Limit(format!(
            "the per-triangle pass packs pixel coordinates in 16 bits; a {width}x{height} target is too large"
        )));
    }
    Ok(())
}

/// Appends the work items of triangle `index` (polygon index in its pass)
/// with points `p`: its bounding box's pixel centres, cut to `rect`
/// ([x0, y0, x1, y1], the target or the clip), in tiles of `shape`. A
/// triangle of zero area has none.
pub(super) fn push_tiles(
    tiles: &mut Vec<[u32; 4]>,
    index: u32,
    p: &[[i32; 2]],
    rect: [u32; 4],
    (rows, cols): (u32, u32),
) {
    if twice_area(p) == 0 {
        return;
    }
    let span = |k: usize, lo: u32, hi: u32| {
        let min = p.iter().map(|v| v[k]).min().unwrap_or(0);
        let max = p.iter().map(|v| v[k]).max().unwrap_or(0);
        // centres in [min, max): a centre on the far side of the box is on
        // a right or bottom edge (or vertex) and never inside
        let r = covered_rows(min, max, hi);
        r.start.max(lo)..r.end.max(lo)
    };
    let xs = span(0, rect[0], rect[2]);
    let ys = span(1, rect[1], rect[3]);
    for y in ys.clone().step_by(rows as usize) {
        let y1 = (y + rows).min(ys.end);
        for x in xs.clone().step_by(cols as usize) {
            let x1 = (x + cols).min(xs.end);
            tiles.push([index, x | x1 << 16, y | y1 << 16, 0]);
        }
    }
}

/// Cost class of a tile item: log2 of its loop passes.
fn cost_class(item: &[u32; 4]) -> usize {
    let w = u64::from((item[1] >> 16) - (item[1] & 0xffff));
    let h = u64::from((item[2] >> 16) - (item[2] & 0xffff));
    tile_iterations(h, w).ilog2() as usize
}

/// Puts `tiles` in `order` (a counting sort by cost class: linear time).
pub(super) fn order_tiles(tiles: &mut Vec<[u32; 4]>, order: Order) {
    if order == Order::Scene || tiles.len() <= WORKGROUP_SIZE as usize {
        return;
    }
    const CLASSES: usize = 64;
    let mut start = [0usize; CLASSES + 1];
    for t in tiles.iter() {
        start[cost_class(t) + 1] += 1;
    }
    for c in 0..CLASSES {
        start[c + 1] += start[c];
    }
    let mut sorted = vec![[0u32; 4]; tiles.len()];
    for t in tiles.iter() {
        let c = cost_class(t);
        sorted[start[c]] = *t;
        start[c] += 1;
    }
    if order == Order::Sorted {
        *tiles = sorted;
        return;
    }
    // Deal whole workgroups in bit-reversed order of their sorted position.
    let group = WORKGROUP_SIZE as usize;
    let groups = tiles.len().div_ceil(group);
    let bits = groups.next_power_of_two().trailing_zeros();
    tiles.clear();
    for k in 0..groups.next_power_of_two() {
        let g = if bits == 0 {
            k
        } else {
            k.reverse_bits() >> (usize::BITS - bits)
        };
        if g < groups {
            tiles.extend_from_slice(&sorted[g * group..((g + 1) * group).min(sorted.len())]);
        }
    }
}

/// Draws with the per-triangle pass everything it can: every 2D triangle
/// and every 3D triangle. Lines go through the compute line pass and 2D
/// polygons of more than three points through the scanline pass, in the
/// same frame (scene ids keep the order).
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "per-triangle",
        about: "compute, one invocation per triangle (per tile of its bounding box) with integer edge functions, 3D by atomicMin of depth|id; lines by the compute line pass, polygons of more than 3 points by the scanline pass",
        draws: Draws::EVERYTHING,
        runs: Runs::Device,
    },
    make: |gpu| super::compute::with_routing(gpu, Routing::PER_TRIANGLE),
};

#[cfg(test)]
mod tests {
    use super::*;

    const F: i32 = crate::constants::FIXED_ONE;

    #[test]
    fn tiles_cover_the_bounding_box_once_within_the_rect() {
        // a triangle from (0.5, 0.5) to (100.5, 70.5): centres 0..100, 0..70
        let p = [
            [F / 2, F / 2],
            [100 * F + F / 2, F / 2],
            [F / 2, 70 * F + F / 2],
        ];
        let mut tiles = Vec::new();
        push_tiles(&mut tiles, 7, &p, [0, 0, 90, 200], (32, 64));
        let mut seen = vec![0u8; 90 * 70];
        for t in &tiles {
            assert_eq!(t[0], 7);
            let (x0, x1, y0, y1) = (t[1] & 0xffff, t[1] >> 16, t[2] & 0xffff, t[2] >> 16);
            assert!(x1 - x0 <= 64 && y1 - y0 <= 32);
            for y in y0..y1 {
                for x in x0..x1 {
                    seen[(y * 90 + x) as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        // zero area: no items
        let flat = [[0, 0], [10 * F, 10 * F], [20 * F, 20 * F]];
        let before = tiles.len();
        push_tiles(&mut tiles, 0, &flat, [0, 0, 90, 200], (32, 64));
        assert_eq!(tiles.len(), before);
    }

    #[test]
    fn every_tile_stays_within_the_loop_budget() {
        let (r, c) = tile_shape(LOOP_BUDGET);
        assert!(tile_iterations(u64::from(r), u64::from(c)) <= LOOP_BUDGET);
        let (r, c) = tile_shape(100);
        assert!(tile_iterations(u64::from(r), u64::from(c)) <= 100 || r == 1);
    }

    #[test]
    fn orders_are_permutations_and_balanced_halves_match() {
        let mut tiles: Vec<[u32; 4]> = (0..1000u32)
            .map(|i| {
                let w = if i % 10 == 0 { 64 } else { 1 };
                [i, w << 16, 1 << 16, 0]
            })
            .collect();
        let cost = |t: &[[u32; 4]]| -> u64 {
            t.iter()
                .map(|t| tile_iterations(1, u64::from(t[1] >> 16)))
                .sum()
        };
        for order in [Order::Scene, Order::Sorted, Order::Balanced] {
            let mut t = tiles.clone();
            order_tiles(&mut t, order);
            let mut ids: Vec<u32> = t.iter().map(|t| t[0]).collect();
            ids.sort_unstable();
            assert_eq!(ids, (0..1000).collect::<Vec<_>>(), "{order:?}");
        }
        order_tiles(&mut tiles, Order::Balanced);
        // halves by whole workgroups, as lavapipe splits them
        let half = 8 * WORKGROUP_SIZE as usize;
        let (a, b) = (cost(&tiles[..half]), cost(&tiles[half..]));
        assert!(a.abs_diff(b) * 5 < a + b, "halves cost {a} and {b}");
    }
}
