//! trazo: an explicit, headless Vulkan renderer.
//!
//! Data flows one way: scene file -> [`scene::Scene2D`] -> raster strategy
//! ([`raster`]) -> offscreen target ([`gpu::target`]) -> `image::RgbaImage`.
//! The CPU strategy is the oracle the two GPU strategies are tested against.

pub mod compare;
pub mod constants;
pub mod gpu;
pub mod raster;
pub mod render;
pub mod scene;
mod shader_compile;
