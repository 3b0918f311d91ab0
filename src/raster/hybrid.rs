//! The hybrid strategy: each triangle goes to the compute pass that is
//! fastest for its screen area, in one frame.
//!
//! Small triangles go to the per-triangle pass (`per_triangle`), whose cost
//! is a few edge tests per pixel of the bounding box; large ones to the
//! scanline band fill (`compute`), whose per-row set-up pays off once rows
//! are long. Both write the same id / visibility buffer, with the same
//! exact coverage and keys, so routing changes the time and never a pixel.
//!
//! The threshold is where the two passes cost the same on lavapipe. The
//! sweep (`cargo run --release --example triangle_sweep`, 512x512, the
//! bench workloads: 20 000 triangles up to 20 px², then 400 000 px² of
//! triangles in all) timed both strategies with GPU timestamps after
//! warm-up: per-triangle / compute in the same run, of medians of 11, 11
//! and 21 frames and of the fastest of 21 (the first run before the
//! per-subgroup completion count)
//! (llvmpipe, Mesa 22.3.6, LLVM 15, 2 cores shared with other work: load
//! average 6-8, so single figures vary by ±30%; the ratios are steadier):
//!
//! | area px² | 2D, four runs | 3D, four runs |
//! |---|---|---|
//! | 0.5 | 0.19, 0.27 | 0.68, 0.84 |
//! | 8 | 0.24, 0.39 | 0.79, 1.04 |
//! | 64 | 0.52, 0.42, 0.74, 0.68 | 0.82, 1.10, 0.96, 1.02 |
//! | 128 | 0.60, 0.61, 0.59, 0.70 | 0.75, 1.08, 0.89, 0.78 |
//! | 256 | 1.02, 0.74, 0.97, 0.87 | 1.04, 1.03, 0.87, 0.94 |
//! | 512 | 0.82, 0.74, 0.98, 0.99 | 1.22, 1.03, 1.02, 1.04 |
//! | 1024 | 0.99, 1.00, 1.19, 0.93 | 1.47, 1.12, 1.07, 1.16 |
//! | 2048 | 1.24, 1.26, 1.13, 1.50 | 1.22, 1.14, 1.07, 1.11 |
//! | 262144 | 1.55, 1.47 | 1.72, 1.63 |
//!
//! (3D totals include the light and shade passes, which are the same for
//! both, so its ratios lean towards 1.) Both cross 1 at 256-1024 px², 3D
//! nearer 512 from below and 2D nearer 512-1024: `SMALL_BELOW_PX2` is 512.

use super::per_triangle::{Order, Routing};
use super::strategy::{Draws, Registration, Runs, StrategyInfo};

/// Triangles of less screen area than this (px²) go to the per-triangle
/// pass, the others to the scanline pass: where the two cost the same on
/// lavapipe in the sweep of the module docs, in 2D and in 3D.
pub const SMALL_BELOW_PX2: f64 = 512.0;

/// The hybrid routing.
pub const ROUTING: Routing = Routing {
    below_px2: SMALL_BELOW_PX2,
    order: Order::Balanced,
};

pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "hybrid",
        about: "compute, each triangle by its screen area: small ones per triangle (edge functions over the bounding box), large ones by the scanline band fill; lines by the compute line pass, polygons of more than 3 points by the scanline pass",
        draws: Draws::EVERYTHING,
        runs: Runs::Device,
    },
    make: |gpu| super::compute::with_routing(gpu, ROUTING),
};
