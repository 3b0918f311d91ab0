//! 2D images with one view, in named gpu-allocator memory.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};

/// A device-local optimal-tiling image and a view of all of it.
pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub aspect: vk::ImageAspectFlags,
    pub extent: vk::Extent2D,
    pub samples: vk::SampleCountFlags,
    allocation: Option<Allocation>,
}

impl Image {
    /// A single-sample image.
    pub fn new(
        gpu: &Gpu,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> GpuResult<Image> {
        let one = vk::SampleCountFlags::TYPE_1;
        Image::multisampled(gpu, name, extent, format, usage, aspect, one)
    }

    /// An image with `samples` samples per pixel (an attachment to resolve).
    pub fn multisampled(
        gpu: &Gpu,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        samples: vk::SampleCountFlags,
    ) -> GpuResult<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let raw = unsafe { gpu.device.create_image(&info, None) }.vk("vkCreateImage")?;
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            format,
            aspect,
            extent,
            samples,
            allocation: None,
        };
        if let Err(e) = image.bind_and_view(gpu, name) {
            image.destroy(gpu);
            return Err(e);
        }
        Ok(image)
    }

    fn bind_and_view(&mut self, gpu: &Gpu, name: &str) -> GpuResult<()> {
        // SAFETY: `raw` was created on this device.
        let requirements = unsafe { gpu.device.get_image_memory_requirements(self.raw) };
        let allocation = gpu
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| GpuError::Allocation {
                name: name.into(),
                source,
            })?;
        // SAFETY: memory satisfies `requirements`.
        let bound = unsafe {
            gpu.device
                .bind_image_memory(self.raw, allocation.memory(), allocation.offset())
        };
        self.allocation = Some(allocation);
        bound.vk("vkBindImageMemory")?;
        let info = vk::ImageViewCreateInfo::default()
            .image(self.raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(self.format)
            .subresource_range(
                vk::ImageSubresourceRange::default()
                    .aspect_mask(self.aspect)
                    .level_count(1)
                    .layer_count(1),
            );
        // SAFETY: a bound image of this device.
        self.view = unsafe { gpu.device.create_image_view(&info, None) }.vk("vkCreateImageView")?;
        Ok(())
    }

    /// Bytes of device memory bound to it.
    pub fn bytes(&self) -> u64 {
        self.allocation.as_ref().map_or(0, |a| a.size())
    }

    pub fn destroy(mut self, gpu: &Gpu) {
        // SAFETY: the caller guarantees the GPU no longer uses the image.
        unsafe {
            if self.view != vk::ImageView::null() {
                gpu.device.destroy_image_view(self.view, None);
            }
            gpu.device.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            if let Err(e) = gpu.allocator().free(a) {
                log::error!("freeing image memory: {e}");
            }
        }
    }
}
