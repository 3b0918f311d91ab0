//! The hybrid strategy: each triangle goes to the compute pass that is
//! fastest for its screen area, in one frame.
//!
//! Small triangles go to the per-triangle pass (`per_triangle`), whose cost
//! is a few edge tests per pixel of the bounding box; large ones to the
//! scanline band fill (`compute`), whose per-row set-up pays off once rows
//! are long. Both write the same id / visibility buffer, with the same
//! exact coverage and keys, so routing changes the time and never a pixel.
//!
//! The threshold is where the two passes cost the same per triangle on
//! lavapipe: see `SMALL_BELOW_PX2`.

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
