//! Device-local buffers that stay resident across frames.
//!
//! A [`Resident`] buffer remembers a 128-bit fingerprint (XXH3) of what it
//! holds and uploads through a staging buffer only when asked to hold
//! different bytes, so rendering an unchanged scene again costs no copy.
//! Both it and the staging buffer grow to the next power of two and never
//! shrink. [`Uploads`] counts what was copied, which is how tests prove an
//! unchanged scene is uploaded once (a counter, not a timing). It counts
//! per-frame data apart: what a moving camera changes (the camera, the
//! camera-relative object matrices and lights), a few hundred bytes that an
//! engine rewrites every frame, against the meshes it must not re-upload.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::commands::Submitter;
use super::context::Gpu;
use super::error::GpuResult;
use super::sync::{barrier, memory_barrier, Access};

/// The staging buffer and what went through it.
#[derive(Default)]
pub struct Uploads {
    staging: Option<Buffer>,
    /// Uploads made (one per `Resident::hold` that copied).
    pub count: u64,
    /// Bytes copied in those uploads.
    pub bytes: u64,
    /// Device buffers (re)allocated to grow.
    pub allocations: u64,
    /// Of `count`, updates of per-frame data ([`Resident::per_frame`]).
    pub per_frame: u64,
    /// Of `bytes`, the bytes of those updates.
    pub per_frame_bytes: u64,
}

impl Uploads {
    /// Counts an upload of `bytes`, per-frame data or not.
    pub fn count_upload(&mut self, bytes: u64, per_frame: bool) {
        self.count += 1;
        self.bytes += bytes;
        if per_frame {
            self.per_frame += 1;
            self.per_frame_bytes += bytes;
        }
    }
}

impl Uploads {
    pub fn destroy(self, gpu: &Gpu) {
        if let Some(s) = self.staging {
            s.destroy(gpu);
        }
    }

    fn staging(&mut self, gpu: &Gpu, len: u64) -> GpuResult<&mut Buffer> {
        if self.staging.as_ref().is_none_or(|s| s.size < len) {
            if let Some(old) = self.staging.take() {
                old.destroy(gpu);
            }
            self.staging = Some(Buffer::new(
                gpu,
                "staging",
                len.next_power_of_two(),
                vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::CpuToGpu,
            )?);
        }
        Ok(self.staging.as_mut().expect("just made"))
    }
}

/// A device-local buffer and the fingerprint of what it holds.
pub struct Resident {
    name: &'static str,
    usage: vk::BufferUsageFlags,
    buffer: Option<Buffer>,
    held: Option<(u128, usize)>,
    /// Bumped whenever the buffer is replaced, so descriptor sets that
    /// point at it know to be rewritten.
    generation: u64,
    /// Its uploads count as per-frame data.
    per_frame: bool,
}

impl Resident {
    pub fn new(name: &'static str, usage: vk::BufferUsageFlags) -> Resident {
        Resident {
            name,
            usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
            buffer: None,
            held: None,
            generation: 0,
            per_frame: false,
        }
    }

    /// A buffer of per-frame data (what the camera changes, e.g.
    /// camera-relative lights): held the same way, counted apart.
    pub fn per_frame(name: &'static str, usage: vk::BufferUsageFlags) -> Resident {
        Resident {
            per_frame: true,
            ..Resident::new(name, usage)
        }
    }

    /// Makes the buffer hold `bytes` (at least 4 bytes are allocated):
    /// copies them through staging only when they differ from what it
    /// holds. Waits for the device before replacing anything a pending
    /// frame may read (every submission is waited for today).
    pub fn hold(
        &mut self,
        gpu: &Gpu,
        submitter: &mut Submitter,
        uploads: &mut Uploads,
        bytes: &[u8],
    ) -> GpuResult<()> {
        let key = (xxhash_rust::xxh3::xxh3_128(bytes), bytes.len());
        if self.held == Some(key) {
            return Ok(());
        }
        self.held = None;
        let len = (bytes.len() as u64).max(4);
        let range = u64::from(gpu.info.max_storage_buffer_range);
        if self
            .buffer
            .as_ref()
            .is_none_or(|b| too_small_or_unbindable(b, len, range))
        {
            if let Some(old) = self.buffer.take() {
                old.destroy(gpu);
            }
            // Grown to a power of two, but never past one storage-buffer
            // binding unless the bytes themselves are larger.
            self.buffer = Some(Buffer::new(
                gpu,
                self.name,
                len.next_power_of_two().min(range.max(len)),
                self.usage,
                MemoryLocation::GpuOnly,
            )?);
            self.generation += 1;
            uploads.allocations += 1;
        }
        if !bytes.is_empty() {
            let staging = uploads.staging(gpu, len)?;
            staging.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
            let (src, dst) = (staging.raw, self.buffer.as_ref().expect("made above").raw);
            submitter.run(gpu, |cmd| {
                copy(gpu, cmd, src, dst, bytes.len() as u64);
                Ok(())
            })?;
            uploads.count_upload(bytes.len() as u64, self.per_frame);
        }
        self.held = Some(key);
        Ok(())
    }

    /// The buffer; only after a successful `hold`.
    pub fn buffer(&self) -> &Buffer {
        self.buffer.as_ref().expect("Resident::hold comes first")
    }

    /// Changes whenever `buffer()` is a different `VkBuffer`.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn destroy(self, gpu: &Gpu) {
        if let Some(b) = self.buffer {
            b.destroy(gpu);
        }
    }
}

/// Whether `b` must be replaced to hold `len` bytes: too small, or grown
/// past one storage-buffer binding (`range`) by an earlier, larger scene
/// while `len` itself would fit one. (A binding covers the whole buffer.)
fn too_small_or_unbindable(b: &Buffer, len: u64, range: u64) -> bool {
    b.size < len || (b.size > range && len <= range)
}

/// Records a whole-range copy and makes it visible to every later use.
fn copy(gpu: &Gpu, cmd: vk::CommandBuffer, src: vk::Buffer, dst: vk::Buffer, size: u64) {
    let region = vk::BufferCopy::default().size(size);
    // SAFETY: recording state; both buffers hold at least `size` bytes.
    unsafe { gpu.device.cmd_copy_buffer(cmd, src, dst, &[region]) };
    let transfer = Access {
        layout: vk::ImageLayout::UNDEFINED,
        ..Access::TRANSFER_WRITE
    };
    let any = Access {
        stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        access: vk::AccessFlags2::MEMORY_READ,
        layout: vk::ImageLayout::UNDEFINED,
    };
    barrier(&gpu.device, cmd, &[memory_barrier(transfer, any)], &[]);
}

/// A device-only working buffer (an id or visibility buffer) kept across
/// frames and grown, never shrunk, when a frame needs more.
pub struct Scratch {
    name: &'static str,
    usage: vk::BufferUsageFlags,
    buffer: Option<Buffer>,
}

impl Scratch {
    pub fn new(name: &'static str, usage: vk::BufferUsageFlags) -> Scratch {
        Scratch {
            name,
            usage,
            buffer: None,
        }
    }

    /// At least `size` bytes; the device must be idle when it grows (every
    /// submission is waited for today). The contents are undefined.
    pub fn ensure(&mut self, gpu: &Gpu, size: u64) -> GpuResult<&Buffer> {
        let range = u64::from(gpu.info.max_storage_buffer_range);
        if self
            .buffer
            .as_ref()
            .is_none_or(|b| too_small_or_unbindable(b, size, range))
        {
            if let Some(old) = self.buffer.take() {
                old.destroy(gpu);
            }
            self.buffer = Some(Buffer::new(
                gpu,
                self.name,
                size,
                self.usage,
                MemoryLocation::GpuOnly,
            )?);
        }
        Ok(self.buffer.as_ref().expect("just made"))
    }

    /// The buffer; only after `ensure`.
    pub fn buffer(&self) -> &Buffer {
        self.buffer.as_ref().expect("Scratch::ensure comes first")
    }

    pub fn destroy(self, gpu: &Gpu) {
        if let Some(b) = self.buffer {
            b.destroy(gpu);
        }
    }
}
