//! Compute and graphics pipelines, each with its own layout.
//!
//! Graphics pipelines use dynamic rendering (no render pass objects) and
//! take viewport and scissor as dynamic state. All pipelines go through the
//! device's pipeline cache.

use ash::vk;

use super::context::Gpu;
use super::descriptors::set_layout;
use super::error::{GpuResult, VkContext};
use super::shader::{create_module, spirv};
use super::target::{COLOR_FORMAT, DEPTH_FORMAT, ID_FORMAT};

pub struct Pipeline {
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set_layout: vk::DescriptorSetLayout,
    pub bind_point: vk::PipelineBindPoint,
}

impl Pipeline {
    pub fn destroy(self, gpu: &Gpu) {
        // SAFETY: the caller guarantees no pending work uses the pipeline.
        unsafe {
            gpu.device.destroy_pipeline(self.raw, None);
            gpu.device.destroy_pipeline_layout(self.layout, None);
            gpu.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }

    pub fn bind(&self, gpu: &Gpu, cmd: vk::CommandBuffer, set: Option<vk::DescriptorSet>) {
        // SAFETY: recording state; the set matches `set_layout`.
        unsafe {
            gpu.device.cmd_bind_pipeline(cmd, self.bind_point, self.raw);
            if let Some(set) = set {
                gpu.device.cmd_bind_descriptor_sets(
                    cmd,
                    self.bind_point,
                    self.layout,
                    0,
                    &[set],
                    &[],
                );
            }
        }
    }

    pub fn push<T: bytemuck::Pod>(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        stages: vk::ShaderStageFlags,
        value: &T,
    ) {
        // SAFETY: recording state; the layout declares `size_of::<T>()` bytes.
        unsafe {
            gpu.device
                .cmd_push_constants(cmd, self.layout, stages, 0, bytemuck::bytes_of(value))
        };
    }
}

pub(crate) fn layout(
    gpu: &Gpu,
    bindings: &[vk::DescriptorType],
    stages: vk::ShaderStageFlags,
    push_size: u32,
) -> GpuResult<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let set_layout = set_layout(gpu, bindings, stages)?;
    let ranges = [vk::PushConstantRange {
        stage_flags: stages,
        offset: 0,
        size: push_size,
    }];
    let layouts = [set_layout];
    let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts);
    if push_size > 0 {
        info = info.push_constant_ranges(&ranges);
    }
    // SAFETY: valid device and create info.
    match unsafe { gpu.device.create_pipeline_layout(&info, None) }.vk("vkCreatePipelineLayout") {
        Ok(l) => Ok((set_layout, l)),
        Err(e) => {
            // SAFETY: unused.
            unsafe { gpu.device.destroy_descriptor_set_layout(set_layout, None) };
            Err(e)
        }
    }
}

fn destroy_layout(gpu: &Gpu, set_layout: vk::DescriptorSetLayout, layout: vk::PipelineLayout) {
    // SAFETY: unused.
    unsafe {
        gpu.device.destroy_pipeline_layout(layout, None);
        gpu.device.destroy_descriptor_set_layout(set_layout, None);
    }
}

/// The compute pipelines of `specs` (built-in shader name, bindings, push
/// size), all or none: on an error those already made are destroyed.
pub fn compute_all(
    gpu: &Gpu,
    specs: &[(&str, &[vk::DescriptorType], u32)],
) -> GpuResult<Vec<Pipeline>> {
    let mut made = Vec::with_capacity(specs.len());
    for &(name, bindings, push) in specs {
        match spirv(name).and_then(|code| compute(gpu, &code, bindings, push)) {
            Ok(p) => made.push(p),
            Err(e) => {
                for p in made {
                    p.destroy(gpu);
                }
                return Err(e);
            }
        }
    }
    Ok(made)
}

/// A compute pipeline from SPIR-V. It may be dispatched with a base group
/// (`vkCmdDispatchBase`) to split work past the group-count limit.
pub fn compute(
    gpu: &Gpu,
    spirv: &[u32],
    bindings: &[vk::DescriptorType],
    push_size: u32,
) -> GpuResult<Pipeline> {
    let (set_layout, pipeline_layout) =
        layout(gpu, bindings, vk::ShaderStageFlags::COMPUTE, push_size)?;
    let module = match create_module(gpu, spirv) {
        Ok(m) => m,
        Err(e) => {
            destroy_layout(gpu, set_layout, pipeline_layout);
            return Err(e);
        }
    };
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main");
    let info = vk::ComputePipelineCreateInfo::default()
        .stage(stage)
        .layout(pipeline_layout)
        .flags(vk::PipelineCreateFlags::DISPATCH_BASE);
    // SAFETY: valid module and layout.
    let result = unsafe {
        gpu.device
            .create_compute_pipelines(gpu.pipeline_cache, &[info], None)
    };
    // SAFETY: the module is no longer needed once the pipeline exists.
    unsafe { gpu.device.destroy_shader_module(module, None) };
    match result {
        Ok(p) => Ok(Pipeline {
            raw: p[0],
            layout: pipeline_layout,
            set_layout,
            bind_point: vk::PipelineBindPoint::COMPUTE,
        }),
        Err((_, e)) => {
            destroy_layout(gpu, set_layout, pipeline_layout);
            Err(e).vk("vkCreateComputePipelines")
        }
    }
}

/// How a graphics pipeline uses the stencil buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilMode {
    /// No stencil test; colour is written.
    Off,
    /// Colour off; every covered sample inverts the stencil (even-odd parity).
    Invert,
    /// Colour off; front faces increment, back faces decrement (winding).
    Winding,
    /// Colour where stencil != 0, which is reset to 0 as it is drawn.
    Cover,
}

/// Fixed-function state of a graphics pipeline.
pub struct GraphicsDesc<'a> {
    pub vert: &'a [u32],
    pub frag: &'a [u32],
    pub topology: vk::PrimitiveTopology,
    /// Vertex attributes of binding 0: (format, offset), and the stride.
    pub attributes: &'a [(vk::Format, u32)],
    pub stride: u32,
    pub stencil: StencilMode,
    /// Storage buffers of set 0, seen by both stages.
    pub bindings: &'a [vk::DescriptorType],
    /// Reversed-Z depth test (GREATER; the target clears depth to 0).
    pub depth_test: bool,
    /// A second colour attachment (the target's ids, R32 uint) written at
    /// location 1.
    pub write_ids: bool,
    pub cull_back: bool,
    pub push_size: u32,
    /// Rasterization samples: `TYPE_1`, or the MSAA count of the
    /// multisampled attachments it draws into.
    pub samples: vk::SampleCountFlags,
}

pub fn graphics(gpu: &Gpu, desc: &GraphicsDesc) -> GpuResult<Pipeline> {
    let stages_flags = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let (set_layout, pipeline_layout) = layout(gpu, desc.bindings, stages_flags, desc.push_size)?;
    let vert = create_module(gpu, desc.vert);
    let frag = create_module(gpu, desc.frag);
    let result = match (&vert, &frag) {
        (Ok(v), Ok(f)) => build_graphics(gpu, desc, pipeline_layout, *v, *f),
        (Err(e), _) | (_, Err(e)) => Err(crate::gpu::GpuError::Shader {
            name: "graphics pipeline".into(),
            message: e.to_string(),
        }),
    };
    for m in [vert, frag].into_iter().flatten() {
        // SAFETY: modules are not needed after pipeline creation.
        unsafe { gpu.device.destroy_shader_module(m, None) };
    }
    match result {
        Ok(raw) => Ok(Pipeline {
            raw,
            layout: pipeline_layout,
            set_layout,
            bind_point: vk::PipelineBindPoint::GRAPHICS,
        }),
        Err(e) => {
            destroy_layout(gpu, set_layout, pipeline_layout);
            Err(e)
        }
    }
}

fn build_graphics(
    gpu: &Gpu,
    desc: &GraphicsDesc,
    layout: vk::PipelineLayout,
    vert: vk::ShaderModule,
    frag: vk::ShaderModule,
) -> GpuResult<vk::Pipeline> {
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main"),
    ];
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: desc.stride,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes: Vec<_> = desc
        .attributes
        .iter()
        .enumerate()
        .map(
            |(i, (format, offset))| vk::VertexInputAttributeDescription {
                location: i as u32,
                binding: 0,
                format: *format,
                offset: *offset,
            },
        )
        .collect();
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(desc.topology);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let is_line = desc.topology == vk::PrimitiveTopology::LINE_LIST;
    let mut line = vk::PipelineRasterizationLineStateCreateInfoEXT::default()
        .line_rasterization_mode(vk::LineRasterizationModeEXT::BRESENHAM);
    let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(if desc.cull_back {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        })
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    if is_line {
        raster = raster.push_next(&mut line);
    }
    // No sample shading: one fragment per pixel, written to the samples it
    // covers (and, with a stencil test, whose stencil passes).
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(desc.samples);
    let op = |pass: vk::StencilOp, compare: vk::CompareOp| vk::StencilOpState {
        fail_op: vk::StencilOp::KEEP,
        pass_op: pass,
        depth_fail_op: vk::StencilOp::KEEP,
        compare_op: compare,
        compare_mask: 0xff,
        write_mask: 0xff,
        reference: 0,
    };
    let (front, back) = match desc.stencil {
        StencilMode::Off => (
            op(vk::StencilOp::KEEP, vk::CompareOp::ALWAYS),
            op(vk::StencilOp::KEEP, vk::CompareOp::ALWAYS),
        ),
        StencilMode::Invert => (
            op(vk::StencilOp::INVERT, vk::CompareOp::ALWAYS),
            op(vk::StencilOp::INVERT, vk::CompareOp::ALWAYS),
        ),
        StencilMode::Winding => (
            op(vk::StencilOp::INCREMENT_AND_WRAP, vk::CompareOp::ALWAYS),
            op(vk::StencilOp::DECREMENT_AND_WRAP, vk::CompareOp::ALWAYS),
        ),
        StencilMode::Cover => (
            op(vk::StencilOp::ZERO, vk::CompareOp::NOT_EQUAL),
            op(vk::StencilOp::ZERO, vk::CompareOp::NOT_EQUAL),
        ),
    };
    let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(desc.depth_test)
        .depth_write_enable(desc.depth_test)
        .depth_compare_op(vk::CompareOp::GREATER)
        .stencil_test_enable(desc.stencil != StencilMode::Off)
        .front(front)
        .back(back);
    let color_mask = match desc.stencil {
        StencilMode::Invert | StencilMode::Winding => vk::ColorComponentFlags::empty(),
        _ => vk::ColorComponentFlags::RGBA,
    };
    // Identical states (no independentBlend needed); the id attachment has
    // only R.
    let blend_attachments =
        [vk::PipelineColorBlendAttachmentState::default().color_write_mask(color_mask); 2];
    let attachments = if desc.write_ids { 2 } else { 1 };
    let blend = vk::PipelineColorBlendStateCreateInfo::default()
        .attachments(&blend_attachments[..attachments]);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let color_formats = [COLOR_FORMAT, ID_FORMAT];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&color_formats[..attachments])
        .depth_attachment_format(DEPTH_FORMAT)
        .stencil_attachment_format(DEPTH_FORMAT);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth_stencil)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every pointer in `info` outlives the call.
    let result = unsafe {
        gpu.device
            .create_graphics_pipelines(gpu.pipeline_cache, &[info], None)
    };
    result
        .map(|p| p[0])
        .map_err(|(_, e)| e)
        .vk("vkCreateGraphicsPipelines")
}
