//! Buffers with named gpu-allocator memory.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};

/// A `VkBuffer` and its memory. Destroy with [`Buffer::destroy`] once the GPU
/// is done with it; there is deliberately no `Drop` that could free memory a
/// pending command buffer still reads.
pub struct Buffer {
    pub raw: vk::Buffer,
    pub size: u64,
    /// The allocation's name, for errors about this buffer.
    pub name: String,
    allocation: Option<Allocation>,
}

impl Buffer {
    pub fn new(
        gpu: &Gpu,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> GpuResult<Buffer> {
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { gpu.device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { gpu.device.get_buffer_memory_requirements(raw) };
        let allocation = gpu.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: unbound and unused.
                unsafe { gpu.device.destroy_buffer(raw, None) };
                return Err(GpuError::Allocation {
                    name: name.into(),
                    source,
                });
            }
        };
        let buffer = Buffer {
            raw,
            size,
            name: name.into(),
            allocation: Some(allocation),
        };
        let a = buffer.allocation.as_ref().expect("just set");
        // SAFETY: memory from the allocator satisfies `requirements`.
        let bound = unsafe { gpu.device.bind_buffer_memory(raw, a.memory(), a.offset()) };
        if let Err(e) = bound.vk("vkBindBufferMemory") {
            buffer.destroy(gpu);
            return Err(e);
        }
        Ok(buffer)
    }

    /// A host-visible storage buffer filled with `data`.
    pub fn with_data(
        gpu: &Gpu,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<Buffer> {
        let mut buffer = Buffer::new(
            gpu,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        buffer.mapped_mut()[..data.len()].copy_from_slice(data);
        Ok(buffer)
    }

    /// The mapped bytes (host-visible buffers only).
    pub fn mapped(&self) -> &[u8] {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .expect("buffer is not host-visible")
    }

    pub fn mapped_mut(&mut self) -> &mut [u8] {
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .expect("buffer is not host-visible")
    }

    pub fn destroy(mut self, gpu: &Gpu) {
        // SAFETY: the caller guarantees the GPU no longer uses the buffer.
        unsafe { gpu.device.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = gpu.allocator().free(a) {
                log::error!("freeing buffer memory: {e}");
            }
        }
    }
}
