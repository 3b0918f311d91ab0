//! The Vulkan backend: one module per Vulkan concept.
//!
//! Objects are created through [`context::Gpu`] and destroyed explicitly by
//! their owners, in reverse order of creation, after the GPU is known to be
//! idle (the timeline semaphore in [`commands`] is the one "done" signal).

pub mod buffer;
pub mod commands;
pub mod context;
pub mod descriptors;
pub mod error;
pub mod image;
pub mod multisample;
pub mod pipeline;
pub mod resident;
pub mod shader;
pub mod sync;
pub mod target;

pub use context::{Gpu, GpuOptions};
pub use error::{GpuError, GpuResult};
