//! Synchronization2 barriers through three helpers, so access masks are
//! written in one place instead of scattered over the renderers.

use ash::vk;

/// A stage and the accesses made in it: one side of a barrier.
#[derive(Clone, Copy, Debug)]
pub struct Access {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

impl Access {
    pub const NONE: Access = Access {
        stage: vk::PipelineStageFlags2::NONE,
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::UNDEFINED,
    };
    pub const TRANSFER_WRITE: Access = Access {
        stage: vk::PipelineStageFlags2::ALL_TRANSFER,
        access: vk::AccessFlags2::TRANSFER_WRITE,
        layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
    };
    pub const TRANSFER_READ: Access = Access {
        stage: vk::PipelineStageFlags2::ALL_TRANSFER,
        access: vk::AccessFlags2::TRANSFER_READ,
        layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    };
    pub const COMPUTE_RW: Access = Access {
        stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
        access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
                | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
        ),
        layout: vk::ImageLayout::GENERAL,
    };
    pub const COLOR_ATTACHMENT: Access = Access {
        stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::COLOR_ATTACHMENT_READ.as_raw()
                | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw(),
        ),
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    };
    pub const DEPTH_STENCIL_ATTACHMENT: Access = Access {
        stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
        ),
        access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw()
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
        ),
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    /// [`Access::TRANSFER_WRITE`] on buffers only (no layout to change).
    pub const TRANSFER_WRITE_BUFFER: Access = Access {
        layout: vk::ImageLayout::UNDEFINED,
        ..Access::TRANSFER_WRITE
    };
    /// [`Access::COMPUTE_RW`] on buffers only (no layout to change).
    pub const COMPUTE_RW_BUFFER: Access = Access {
        layout: vk::ImageLayout::UNDEFINED,
        ..Access::COMPUTE_RW
    };
    pub const HOST_READ: Access = Access {
        stage: vk::PipelineStageFlags2::HOST,
        access: vk::AccessFlags2::HOST_READ,
        layout: vk::ImageLayout::UNDEFINED,
    };
}

/// A layout transition plus dependency for the whole of `image`.
pub fn image_barrier(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    src: Access,
    dst: Access,
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .image(image)
        .src_stage_mask(src.stage)
        .src_access_mask(src.access)
        .old_layout(src.layout)
        .dst_stage_mask(dst.stage)
        .dst_access_mask(dst.access)
        .new_layout(dst.layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .subresource_range(
            vk::ImageSubresourceRange::default()
                .aspect_mask(aspect)
                .level_count(1)
                .layer_count(1),
        )
}

/// A global memory dependency (buffers; no layouts).
pub fn memory_barrier(src: Access, dst: Access) -> vk::MemoryBarrier2<'static> {
    vk::MemoryBarrier2::default()
        .src_stage_mask(src.stage)
        .src_access_mask(src.access)
        .dst_stage_mask(dst.stage)
        .dst_access_mask(dst.access)
}

/// Records one `vkCmdPipelineBarrier2` with the given barriers.
pub fn barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    memory: &[vk::MemoryBarrier2],
    images: &[vk::ImageMemoryBarrier2],
) {
    let dep = vk::DependencyInfo::default()
        .memory_barriers(memory)
        .image_memory_barriers(images);
    // SAFETY: `cmd` is in the recording state (callers only pass such).
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}
