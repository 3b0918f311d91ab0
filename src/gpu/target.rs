//! The offscreen target: RGBA8 colour, the visible triangle's id (R32
//! uint, written by both 3D paths so visibility can be compared), and
//! depth/stencil; plus their readback, and for MSAA frames the
//! multisampled images resolved into them ([`Multisampled`]).
//!
//! The readback buffer's rows are padded to the device's preferred copy
//! pitch; [`Target::read_image`] honours that pitch instead of assuming rows
//! are tightly packed.

use ash::vk;
use gpu_allocator::MemoryLocation;
use image::RgbaImage;

use super::buffer::Buffer;
use super::context::Gpu;
use super::error::{GpuError, GpuResult};
use super::image::Image;
use super::multisample::Multisampled;
use super::sync::{barrier, image_barrier, memory_barrier, Access};

pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// D32 depth; the stencil bits serve the graphics path's polygon fill.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT_S8_UINT;
/// Per-pixel visible triangle ids.
pub const ID_FORMAT: vk::Format = vk::Format::R32_UINT;

pub struct Target {
    pub color: Image,
    pub ids: Image,
    pub depth: Image,
    pub width: u32,
    pub height: u32,
    readback: Buffer,
    /// Made on first use: only renders that report visibility read ids.
    id_readback: Option<Buffer>,
    /// Made on first use by an MSAA frame.
    multisampled: Option<Multisampled>,
    row_pitch: u64,
}

impl Target {
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> GpuResult<Target> {
        let max = gpu.info.max_image_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(GpuError::Limit(format!(
                "width/height: target {width}x{height} is outside 1..={max} (the device's maxImageDimension2D)"
            )));
        }
        let extent = vk::Extent2D { width, height };
        // At least 256 bytes, as many drivers prefer, so the pitch-honouring
        // readback is exercised even where the driver asks for none (lavapipe).
        let align = gpu.info.buffer_copy_row_pitch_alignment.max(256);
        let row_pitch = (u64::from(width) * 4).div_ceil(align) * align;
        let color = Image::new(
            gpu,
            "target colour",
            extent,
            COLOR_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST,
            vk::ImageAspectFlags::COLOR,
        )?;
        let mut made: Vec<Image> = vec![color];
        let mut buffers: Vec<Buffer> = Vec::new();
        let result = (|| {
            made.push(Image::new(
                gpu,
                "target ids",
                extent,
                ID_FORMAT,
                vk::ImageUsageFlags::COLOR_ATTACHMENT
                    | vk::ImageUsageFlags::STORAGE
                    | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
            )?);
            made.push(Image::new(
                gpu,
                "target depth/stencil",
                extent,
                DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL,
            )?);
            buffers.push(readback_buffer(gpu, "target readback", row_pitch, height)?);
            Ok(())
        })();
        if let Err(e) = result {
            for b in buffers {
                b.destroy(gpu);
            }
            for i in made {
                i.destroy(gpu);
            }
            return Err(e);
        }
        let mut images = made.into_iter();
        let mut buffers = buffers.into_iter();
        Ok(Target {
            color: images.next().expect("colour"),
            ids: images.next().expect("ids"),
            depth: images.next().expect("depth"),
            width,
            height,
            readback: buffers.next().expect("readback"),
            id_readback: None,
            multisampled: None,
            row_pitch,
        })
    }

    /// Makes the id readback buffer, if it is not there yet: call before
    /// recording [`Target::record_id_readback`].
    pub fn ensure_id_readback(&mut self, gpu: &Gpu) -> GpuResult<()> {
        if self.id_readback.is_none() {
            let name = "target id readback";
            self.id_readback = Some(readback_buffer(gpu, name, self.row_pitch, self.height)?);
        }
        Ok(())
    }

    /// Makes the multisampled images for `samples` per pixel, if they are
    /// not there yet: call before recording an MSAA frame. Fails with
    /// `GpuError::MissingFeature` where the device does not offer that count.
    pub fn ensure_multisampled(&mut self, gpu: &Gpu, samples: u32) -> GpuResult<()> {
        if matches!(&self.multisampled, Some(m) if m.samples != samples) {
            gpu.wait_idle()?;
            if let Some(old) = self.multisampled.take() {
                old.destroy(gpu);
            }
        }
        if self.multisampled.is_none() {
            let extent = self.color.extent;
            self.multisampled = Some(Multisampled::new(gpu, extent, samples)?);
        }
        Ok(())
    }

    /// The multisampled images, once an MSAA frame has made them.
    pub fn multisampled(&self) -> Option<&Multisampled> {
        self.multisampled.as_ref()
    }

    /// Records the copy of the colour image (last used as `from`) into the
    /// readback buffer, made visible to the host.
    pub fn record_readback(&self, gpu: &Gpu, cmd: vk::CommandBuffer, from: Access) {
        self.record_copy(gpu, cmd, &self.color, &self.readback, from);
    }

    /// Records the copy of the id image (last used as `from`), like
    /// [`Target::record_readback`]; for 3D renders, after
    /// [`Target::ensure_id_readback`] (without it, nothing is copied).
    pub fn record_id_readback(&self, gpu: &Gpu, cmd: vk::CommandBuffer, from: Access) {
        if let Some(buffer) = &self.id_readback {
            self.record_copy(gpu, cmd, &self.ids, buffer, from);
        }
    }

    /// Copies a 4-byte-per-pixel image into `buffer` with the target's
    /// row pitch, made visible to the host.
    fn record_copy(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        image: &Image,
        buffer: &Buffer,
        from: Access,
    ) {
        let to_src = image_barrier(
            image.raw,
            vk::ImageAspectFlags::COLOR,
            from,
            Access::TRANSFER_READ,
        );
        barrier(&gpu.device, cmd, &[], &[to_src]);
        let region = vk::BufferImageCopy::default()
            .buffer_offset(0)
            .buffer_row_length((self.row_pitch / 4) as u32)
            .buffer_image_height(self.height)
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width: self.width,
                height: self.height,
                depth: 1,
            });
        // SAFETY: recording state; the image is in TRANSFER_SRC_OPTIMAL.
        unsafe {
            gpu.device.cmd_copy_image_to_buffer(
                cmd,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &[region],
            )
        };
        let transfer_write = Access {
            layout: vk::ImageLayout::UNDEFINED,
            ..Access::TRANSFER_WRITE
        };
        barrier(
            &gpu.device,
            cmd,
            &[memory_barrier(transfer_write, Access::HOST_READ)],
            &[],
        );
    }

    /// The image last read back, row pitch removed.
    pub fn read_image(&self) -> RgbaImage {
        let out = self.unpitched(&self.readback);
        RgbaImage::from_raw(self.width, self.height, out).expect("buffer size matches the target")
    }

    /// The ids last read back, row-major.
    pub fn read_ids(&self) -> Vec<u32> {
        let Some(buffer) = &self.id_readback else {
            return Vec::new();
        };
        let bytes = self.unpitched(buffer);
        bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }

    fn unpitched(&self, buffer: &Buffer) -> Vec<u8> {
        let bytes = buffer.mapped();
        let row = self.width as usize * 4;
        let mut out = Vec::with_capacity(row * self.height as usize);
        for y in 0..self.height as usize {
            let start = y * self.row_pitch as usize;
            out.extend_from_slice(&bytes[start..start + row]);
        }
        out
    }

    pub fn destroy(self, gpu: &Gpu) {
        if let Some(m) = self.multisampled {
            m.destroy(gpu);
        }
        if let Some(b) = self.id_readback {
            b.destroy(gpu);
        }
        self.readback.destroy(gpu);
        self.depth.destroy(gpu);
        self.ids.destroy(gpu);
        self.color.destroy(gpu);
    }
}

/// A host-visible buffer for `height` rows of `row_pitch` bytes.
fn readback_buffer(gpu: &Gpu, name: &str, row_pitch: u64, height: u32) -> GpuResult<Buffer> {
    Buffer::new(
        gpu,
        name,
        row_pitch * u64::from(height),
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )
}
