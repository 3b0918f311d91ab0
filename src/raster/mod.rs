//! Raster strategies behind one seam ([`strategy`]).
//!
//! `cpu` is the plain-Rust oracle; `compute` rasterizes with compute shaders
//! and integer arithmetic; `graphics` uses the Vulkan graphics pipeline.
//! Every strategy takes the same scene and must produce the same pixels;
//! [`strategy::BUILTIN`] lists them.

pub mod binned;
pub mod completion;
pub mod compute;
pub mod compute_mesh;
pub mod cpu;
pub mod geometry;
pub mod graphics;
pub mod graphics_mesh;
pub mod hybrid;
pub mod line_spans;
pub mod mesh;
pub mod partitions;
pub mod peel;
pub mod per_triangle;
pub mod rays;
pub mod strategy;
pub mod textures;
pub mod voxels;
pub mod zcsg;

use image::RgbaImage;

pub use crate::gpu::commands::PassTime;

/// A rendered image plus how long it took.
#[derive(Clone, Debug)]
pub struct Frame {
    pub image: RgbaImage,
    /// GPU passes timed with timestamp queries (empty for the CPU path).
    pub passes: Vec<PassTime>,
    /// Raster time (readback excluded): GPU timestamps for the GPU paths,
    /// wall clock for the CPU path.
    pub total_ms: f64,
    /// 3D frames with transparent layers: what the layer passes found.
    pub layers: Option<peel::LayerStats>,
}

impl Frame {
    /// A CPU frame: one pass, `ms` of wall clock.
    pub fn wall_clock(image: RgbaImage, ms: f64) -> Frame {
        Frame {
            image,
            passes: vec![PassTime {
                pass: "cpu".into(),
                ms,
            }],
            total_ms: ms,
            layers: None,
        }
    }

    /// A frame whose total is the sum of the passes that draw, leaving out
    /// the copy back to the host.
    pub fn new(image: RgbaImage, passes: Vec<PassTime>) -> Frame {
        let total_ms = passes
            .iter()
            .filter(|p| p.pass != "readback")
            .map(|p| p.ms)
            .sum();
        Frame {
            image,
            passes,
            total_ms,
            layers: None,
        }
    }
}
