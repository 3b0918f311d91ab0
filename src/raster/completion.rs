//! Completion counters: proof that a compute raster pass did all its work.
//!
//! lavapipe silently cuts every loop of an invocation after 65535 iterations
//! (shared by the 8 lanes of a SIMD vector); the host sizes work items to
//! stay below that, and this checks it. Each invocation with work ends with
//! `record_completion()` (`shaders/include/completion.glsl`), which counts
//! its item only if a sentinel loop still reaches its natural end, which it
//! cannot once any earlier loop of the invocation was cut. After the
//! submission the host compares each pass's count with its number of work
//! items and turns a shortfall into `GpuError::Incomplete`, so a truncated
//! render is an error, never a wrong image.

use ash::vk;

use crate::gpu::buffer::Buffer;
use crate::gpu::descriptors::Resource;
use crate::gpu::sync::{barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};

/// Passes the sentinel loop must run: any number >= 2 detects a cut (a cut
/// leaves every later loop one pass); larger ones only to test detection.
pub(crate) const SENTINEL_PASSES: u32 = 2;

/// One counter per pass of a render, in a host-visible storage buffer laid
/// out as `completion.glsl` declares it: the sentinel's pass count, then the
/// counters.
pub(crate) struct Completion {
    buffer: Buffer,
    passes: &'static [&'static str],
}

impl Completion {
    /// Counters for `passes` (slot i counts pass i), all zero.
    pub(crate) fn new(
        gpu: &Gpu,
        passes: &'static [&'static str],
        sentinel_passes: u32,
    ) -> GpuResult<Completion> {
        let mut words = vec![0u32; 1 + passes.len()];
        words[0] = sentinel_passes;
        let buffer = Buffer::with_data(
            gpu,
            "completion counters",
            bytemuck::cast_slice(&words),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        Ok(Completion { buffer, passes })
    }

    /// The counters in `slot`, made on first use and zeroed afterwards, so
    /// a strategy keeps one buffer across frames (the previous frame's
    /// submission has completed).
    pub(crate) fn reuse<'a>(
        slot: &'a mut Option<Completion>,
        gpu: &Gpu,
        passes: &'static [&'static str],
        sentinel_passes: u32,
    ) -> GpuResult<&'a Completion> {
        match slot {
            Some(c) => {
                let words: &mut [u32] =
                    bytemuck::cast_slice_mut(&mut c.buffer.mapped_mut()[..4 * (1 + passes.len())]);
                words.fill(0);
                words[0] = sentinel_passes;
            }
            None => *slot = Some(Completion::new(gpu, passes, sentinel_passes)?),
        }
        Ok(slot.as_ref().expect("made above"))
    }

    pub(crate) fn resource(&self) -> Resource<'_> {
        Resource::Buffer(&self.buffer)
    }

    /// Makes the counters visible to the host; record after the last pass.
    pub(crate) fn record_host_read(&self, gpu: &Gpu, cmd: vk::CommandBuffer) {
        barrier(
            &gpu.device,
            cmd,
            &[memory_barrier(Access::COMPUTE_RW, Access::HOST_READ)],
            &[],
        );
    }

    /// After the submission has completed: every pass finished as many
    /// work items as it was given (`expected[i]` for pass i)?
    pub(crate) fn check(&self, expected: &[u64]) -> GpuResult<()> {
        let words: &[u32] =
            bytemuck::cast_slice(&self.buffer.mapped()[..4 * (1 + self.passes.len())]);
        for ((&pass, &finished), &expected) in self.passes.iter().zip(&words[1..]).zip(expected) {
            let finished = u64::from(finished);
            if finished != expected {
                return Err(GpuError::Incomplete {
                    pass,
                    finished,
                    expected,
                });
            }
        }
        Ok(())
    }

    pub(crate) fn destroy(self, gpu: &Gpu) {
        self.buffer.destroy(gpu);
    }
}
