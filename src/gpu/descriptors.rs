//! Descriptor sets for storage buffers and storage images.
//!
//! A strategy keeps one [`FramePool`] and allocates each frame's sets from
//! it; the pool is reset (not recreated) at the start of the next frame and
//! only replaced when a frame needs more sets than it holds.

use ash::vk;

use super::buffer::Buffer;
use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};

/// What one binding points at.
pub enum Resource<'a> {
    Buffer(&'a Buffer),
    StorageImage(vk::ImageView),
}

pub fn set_layout(
    gpu: &Gpu,
    kinds: &[vk::DescriptorType],
    stages: vk::ShaderStageFlags,
) -> GpuResult<vk::DescriptorSetLayout> {
    let bindings: Vec<_> = kinds
        .iter()
        .enumerate()
        .map(|(i, kind)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(i as u32)
                .descriptor_type(*kind)
                .descriptor_count(1)
                .stage_flags(stages)
        })
        .collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: valid device and create info.
    unsafe { gpu.device.create_descriptor_set_layout(&info, None) }
        .vk("vkCreateDescriptorSetLayout")
}

/// A pool that lives for one render.
pub struct DescriptorPool {
    raw: vk::DescriptorPool,
}

impl DescriptorPool {
    pub fn new(gpu: &Gpu, max_sets: u32) -> GpuResult<DescriptorPool> {
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: max_sets * 8,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_IMAGE,
                descriptor_count: max_sets * 2,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(max_sets)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        let raw = unsafe { gpu.device.create_descriptor_pool(&info, None) }
            .vk("vkCreateDescriptorPool")?;
        Ok(DescriptorPool { raw })
    }

    /// Allocates a set of `layout` and points binding i at `resources[i]`.
    pub fn set(
        &self,
        gpu: &Gpu,
        layout: vk::DescriptorSetLayout,
        resources: &[Resource],
    ) -> GpuResult<vk::DescriptorSet> {
        // A binding past maxStorageBufferRange would read past its end (or
        // not at all): refuse it, naming the buffer, rather than draw wrong.
        let range = u64::from(gpu.info.max_storage_buffer_range);
        for r in resources {
            if let Resource::Buffer(b) = r {
                if b.size > range {
                    return Err(GpuError::Limit(format!(
                        "{}: {} MiB exceed one storage-buffer binding ({} MiB, the device's maxStorageBufferRange); the scene is too large for this path",
                        b.name,
                        b.size.div_ceil(1 << 20),
                        range >> 20
                    )));
                }
            }
        }
        let layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.raw)
            .set_layouts(&layouts);
        // SAFETY: pool and layout belong to this device.
        let set = unsafe { gpu.device.allocate_descriptor_sets(&info) }
            .vk("vkAllocateDescriptorSets")?[0];
        let buffers: Vec<[vk::DescriptorBufferInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::Buffer(b) => [vk::DescriptorBufferInfo {
                    buffer: b.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }],
                Resource::StorageImage(_) => [vk::DescriptorBufferInfo::default()],
            })
            .collect();
        let images: Vec<[vk::DescriptorImageInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::StorageImage(view) => [vk::DescriptorImageInfo::default()
                    .image_view(*view)
                    .image_layout(vk::ImageLayout::GENERAL)],
                Resource::Buffer(_) => [vk::DescriptorImageInfo::default()],
            })
            .collect();
        let writes: Vec<_> = resources
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32);
                match r {
                    Resource::Buffer(_) => w
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(&buffers[i]),
                    Resource::StorageImage(_) => w
                        .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                        .image_info(&images[i]),
                }
            })
            .collect();
        // SAFETY: the writes reference live buffers/views and this set.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }

    pub fn destroy(self, gpu: &Gpu) {
        // SAFETY: the submission using these sets has completed.
        unsafe { gpu.device.destroy_descriptor_pool(self.raw, None) };
    }
}

/// A descriptor pool kept across frames.
#[derive(Default)]
pub struct FramePool {
    pool: Option<(DescriptorPool, u32)>,
}

impl FramePool {
    /// The pool, emptied, with room for `max_sets`: the previous frame's
    /// sets are freed (its submission has completed).
    pub fn begin(&mut self, gpu: &Gpu, max_sets: u32) -> GpuResult<&DescriptorPool> {
        let max_sets = max_sets.max(1);
        match &self.pool {
            Some((pool, capacity)) if *capacity >= max_sets => {
                // SAFETY: no pending submission uses the pool's sets.
                unsafe {
                    gpu.device
                        .reset_descriptor_pool(pool.raw, vk::DescriptorPoolResetFlags::empty())
                }
                .vk("vkResetDescriptorPool")?;
            }
            _ => {
                if let Some((old, _)) = self.pool.take() {
                    old.destroy(gpu);
                }
                let capacity = max_sets.next_power_of_two();
                self.pool = Some((DescriptorPool::new(gpu, capacity)?, capacity));
            }
        }
        Ok(&self.pool.as_ref().expect("made above").0)
    }

    /// The pool `begin` made ready for this frame.
    pub fn current(&self) -> &DescriptorPool {
        &self.pool.as_ref().expect("FramePool::begin comes first").0
    }

    pub fn destroy(self, gpu: &Gpu) {
        if let Some((pool, _)) = self.pool {
            pool.destroy(gpu);
        }
    }
}
