//! Transparent layers on the GPU: exact front-to-back depth peeling over
//! the opaque pass, shared by the compute strategies and the pipeline.
//!
//! The opaque pass draws `triangles[..split]` as for any scene. Then, per
//! layer, each pixel's nearest transparent fragment not yet folded is found
//! with the visibility key of the compute path, (~depth bits << 32 |
//! triangle), restricted to fragments strictly nearer than the opaque
//! surface and with keys greater than the previous layer's:
//!
//! - compute: `raster_mesh.comp` built with `PEEL`, the same scanline
//!   fill and lavapipe depth arithmetic as the opaque pass;
//! - graphics: the pipeline rasterizes the transparent triangles against
//!   the opaque depth (GREATER, read-only, early tests) and `peel.frag`
//!   takes the minimum key by 64-bit atomics (the fixed-function test
//!   cannot also compare against the previous layer's key).
//!
//! `shade_layer.comp` then lights that layer with `light_point` and folds it
//! into per-pixel sums (`shade::transparency`); after the bound
//! (`Scene3D::transparency_layers`) one more find pass counts the pixels
//! that still have a layer, and `resolve_layers.comp` writes
//! `clamp(acc + T I_opaque)`. Both paths fold with the same shaders, so
//! they differ only where their keys do. Pixels without transparent
//! fragments are left exactly as the opaque pass drew them.

use std::collections::HashMap;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute::{dispatch_1d, push_items, rows_per_item, GpuPolygon, Push};
use super::mesh::{push_vertices, GpuVertex};
use super::strategy::Context;
use crate::constants::{LOOP_BUDGET, RULE_NON_ZERO, WORKGROUP_SIZE};
use crate::geom::stage::ScreenTriangle;
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::Timer;
use crate::gpu::descriptors::{FramePool, Resource};
use crate::gpu::error::VkContext;
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::sync::{barrier, memory_barrier, Access};
use crate::gpu::target::DEPTH_FORMAT;
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::space::Scene3D;
use crate::shade::{transparency, Effects};

/// What the layer passes found in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LayerStats {
    /// Layers resolved per pixel (the scene's bound).
    pub bound: u32,
    /// Transparent triangles peeled.
    pub triangles: u32,
    /// Pixels with more transparent fragments than the bound: their
    /// farther layers are not drawn.
    pub overflowed: u64,
}

/// Buffer accesses of the fragment stage (the graphics find pass).
const FRAGMENT_RW_BUFFER: Access = Access {
    stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};

/// Push constants of `peel.vert`/`peel.frag`: `graphics::Push` plus the
/// target width.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct PeelPush {
    pub center_fixed: [f32; 2],
    pub inv_half_fixed: f32,
    pub width: u32,
}

/// The descriptor sets and counts of the frame being recorded.
#[derive(Clone, Copy)]
struct FrameSets {
    find: vk::DescriptorSet,
    shade: vk::DescriptorSet,
    resolve: vk::DescriptorSet,
    split: u32,
    count: u32,
    items: u32,
    layers: u32,
    rows: u32,
    flags: u32,
}

pub(super) struct Peel {
    /// The compute find pass (`raster_mesh.comp` with PEEL).
    find: Option<Pipeline>,
    /// The graphics find pass (`peel.vert`, `peel.frag`).
    draw: Option<Pipeline>,
    /// `shade_layer.comp` by effect variant.
    shade: HashMap<Effects, Pipeline>,
    resolve: Option<Pipeline>,
    /// Per-material (e, t); the transparent triangles' vertices, polygons,
    /// points, scanline items and depth planes.
    inputs: [Resident; 6],
    /// Per pixel of a slice: previous layer's key, this layer's key, the
    /// folded colour, the transmittance.
    state: [Scratch; 4],
    overflow: Option<Buffer>,
    completion: Option<Completion>,
    pool: FramePool,
    frame: Option<FrameSets>,
}

impl Default for Peel {
    fn default() -> Peel {
        let sb = vk::BufferUsageFlags::STORAGE_BUFFER;
        let filled = sb | vk::BufferUsageFlags::TRANSFER_DST;
        Peel {
            find: None,
            draw: None,
            shade: HashMap::new(),
            resolve: None,
            inputs: [
                Resident::new("transparency factors", sb),
                Resident::new("transparent vertices", sb),
                Resident::new("transparent polygons", sb),
                Resident::new("transparent points", sb),
                Resident::new("transparent items", sb),
                Resident::new("transparent depth planes", sb),
            ],
            state: [
                Scratch::new("previous layer", filled),
                Scratch::new("layer", filled),
                Scratch::new("layer colour", filled),
                Scratch::new("layer transmittance", filled),
            ],
            overflow: None,
            completion: None,
            pool: FramePool::default(),
            frame: None,
        }
    }
}

/// Bytes of per-pixel state the layer passes keep (the slice size of a
/// compute frame with transparency).
pub(super) const STATE_BYTES_PER_PIXEL: u64 = 16;

/// Where the inputs of the find and shade passes come from.
pub(super) enum Finder<'a> {
    /// The compute find pass, against this opaque visibility buffer.
    Compute { opaque: &'a Buffer },
    /// The pipeline's (its own pipeline, made here).
    Graphics,
}

impl Peel {
    pub fn destroy(self, gpu: &Gpu) {
        for r in self.inputs {
            r.destroy(gpu);
        }
        for s in self.state {
            s.destroy(gpu);
        }
        if let Some(b) = self.overflow {
            b.destroy(gpu);
        }
        if let Some(c) = self.completion {
            c.destroy(gpu);
        }
        self.pool.destroy(gpu);
        for p in [self.find, self.draw, self.resolve].into_iter().flatten() {
            p.destroy(gpu);
        }
        for (_, p) in self.shade {
            p.destroy(gpu);
        }
    }

    /// Uploads the transparent triangles (`triangles[split..]`) and makes
    /// the frame's descriptor sets, for slices of `rows` rows. `lights`
    /// and `materials` are the opaque pass's buffers.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        cx: &mut Context,
        scene: &Scene3D,
        triangles: &[ScreenTriangle],
        split: usize,
        effects: Effects,
        rows: u32,
        finder: Finder,
        [lights, materials]: [&Buffer; 2],
    ) -> GpuResult<()> {
        let gpu = cx.gpu;
        let transparent = &triangles[split..];
        let (w, h) = (scene.width, scene.height);
        let range = u64::from(gpu.info.max_storage_buffer_range);
        let band = rows_per_item(3, LOOP_BUDGET);
        let mut vertices: Vec<GpuVertex> = Vec::with_capacity(3 * transparent.len());
        let mut polygons = Vec::new();
        let mut points: Vec<[i32; 2]> = Vec::new();
        let mut items = Vec::new();
        let mut planes: Vec<[f32; 4]> = Vec::new();
        let compute = matches!(finder, Finder::Compute { .. });
        for (local, t) in transparent.iter().enumerate() {
            push_vertices(&mut vertices, t);
            if compute {
                let pts = t.v.map(|v| v.fixed);
                polygons.push(GpuPolygon {
                    first_point: 3 * local as u32,
                    point_count: 3,
                    rule: RULE_NON_ZERO,
                    id: local as u32,
                });
                points.extend_from_slice(&pts);
                push_items(&mut items, local as u32, &pts, band, w, h);
                planes.push([t.plane.dzdx, t.plane.dzdy, t.plane.a0, 0.0]);
            }
        }
        let vertex_bytes = std::mem::size_of_val(vertices.as_slice()) as u64;
        if vertex_bytes > range || 16 * items.len() as u64 > range {
            return Err(GpuError::Limit(format!(
                "{} transparent triangles do not fit one storage buffer binding ({range} bytes)",
                transparent.len()
            )));
        }
        let pixels = u64::from(rows) * u64::from(w);
        if pixels * STATE_BYTES_PER_PIXEL > range {
            return Err(GpuError::Limit(format!(
                "the transparency layers of a {w}x{rows} slice do not fit one storage buffer binding ({range} bytes)"
            )));
        }
        let [factors, verts, polys, pts, its, pls] = &mut self.inputs;
        cx.hold(factors, bytemuck::cast_slice(&transparency::pack(scene)))?;
        cx.hold(verts, bytemuck::cast_slice(&vertices))?;
        if compute {
            cx.hold(polys, bytemuck::cast_slice(&polygons))?;
            cx.hold(pts, bytemuck::cast_slice(&points))?;
            cx.hold(its, bytemuck::cast_slice(&items))?;
            cx.hold(pls, bytemuck::cast_slice(&planes))?;
        }
        for (s, bytes) in self.state.iter_mut().zip([8, 8, 16, 16]) {
            s.ensure(gpu, pixels * bytes)?;
        }
        if self.overflow.is_none() {
            self.overflow = Some(Buffer::with_data(
                gpu,
                "transparency overflow counter",
                &[0; 4],
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?);
        }
        let overflow = self.overflow.as_mut().expect("made above");
        overflow.mapped_mut()[..4].fill(0);
        self.make_pipelines(gpu, cx.compiler, effects, compute)?;
        let completion = Completion::reuse(
            &mut self.completion,
            gpu,
            &["transparent layers"],
            SENTINEL_PASSES,
        )?;
        let pool = self.pool.begin(gpu, 3)?;
        let [previous, layer, acc, through] = self.state.each_ref().map(Scratch::buffer);
        let find = match finder {
            Finder::Compute { opaque } => pool.set(
                gpu,
                self.find.as_ref().expect("made").set_layout,
                &[
                    Resource::Buffer(self.inputs[2].buffer()),
                    Resource::Buffer(self.inputs[3].buffer()),
                    Resource::Buffer(self.inputs[4].buffer()),
                    Resource::Buffer(layer),
                    Resource::Buffer(self.inputs[5].buffer()),
                    completion.resource(),
                    Resource::Buffer(opaque),
                    Resource::Buffer(previous),
                ],
            )?,
            Finder::Graphics => pool.set(
                gpu,
                self.draw.as_ref().expect("made").set_layout,
                &[Resource::Buffer(layer), Resource::Buffer(previous)],
            )?,
        };
        let shade = pool.set(
            gpu,
            self.shade[&effects].set_layout,
            &[
                Resource::Buffer(lights),
                Resource::Buffer(materials),
                Resource::Buffer(layer),
                Resource::Buffer(self.inputs[1].buffer()),
                Resource::Buffer(self.inputs[0].buffer()),
                Resource::Buffer(previous),
                Resource::Buffer(acc),
                Resource::Buffer(through),
            ],
        )?;
        let resolve = pool.set(
            gpu,
            self.resolve.as_ref().expect("made").set_layout,
            &[
                Resource::Buffer(acc),
                Resource::Buffer(through),
                Resource::Buffer(layer),
                Resource::Buffer(self.overflow.as_ref().expect("made")),
                Resource::StorageImage(cx.target.color.view),
            ],
        )?;
        let flags = if crate::geom::depth::host_fuses() {
            crate::constants::DEPTH_FLAG_FUSED
        } else {
            0
        };
        self.frame = Some(FrameSets {
            find,
            shade,
            resolve,
            split: split as u32,
            count: transparent.len() as u32,
            items: items.len() as u32,
            layers: scene.transparency_layers,
            rows,
            flags,
        });
        Ok(())
    }

    fn make_pipelines(
        &mut self,
        gpu: &Gpu,
        compiler: &mut crate::gpu::shader::ShaderCompiler,
        effects: Effects,
        compute: bool,
    ) -> GpuResult<()> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<Push>() as u32;
        if compute && self.find.is_none() {
            let code = compiler
                .compile("raster_mesh.comp", &[("PEEL", None)])?
                .to_vec();
            self.find = Some(pipeline::compute(gpu, &code, &[sb; 8], push)?);
        }
        if !compute && self.draw.is_none() {
            self.draw = Some(peel_pipeline(gpu, compiler)?);
        }
        if let std::collections::hash_map::Entry::Vacant(slot) = self.shade.entry(effects) {
            let code = effects.spirv(compiler, "shade_layer.comp")?;
            slot.insert(pipeline::compute(gpu, &code, &[sb; 8], push)?);
        }
        if self.resolve.is_none() {
            let code = compiler.compile("resolve_layers.comp", &[])?.to_vec();
            self.resolve = Some(pipeline::compute(
                gpu,
                &code,
                &[sb, sb, sb, sb, vk::DescriptorType::STORAGE_IMAGE],
                push,
            )?);
        }
        Ok(())
    }

    fn push(&self, f: &FrameSets, scene: &Scene3D, count: u32, row0: u32) -> Push {
        Push {
            width: scene.width,
            height: scene.height,
            count,
            slice_row0: row0,
            slice_rows: f.rows.min(scene.height - row0),
            background: 0,
            clip_min: 0,
            clip_max: scene.width | scene.height << 16,
            id_base: f.split,
            id_count: f.count,
            flags: f.flags,
            pad: 0,
        }
    }

    /// Clears the per-pixel sums of a slice (previous key 0: nothing
    /// folded; colour 0; transmittance 1).
    fn record_clear(&self, gpu: &Gpu, cmd: vk::CommandBuffer, next: Access) {
        let d = &gpu.device;
        let [previous, _, acc, through] = self.state.each_ref().map(Scratch::buffer);
        // SAFETY: recording state; transfer destinations, ordered after
        // earlier reads by the caller's barrier.
        unsafe {
            d.cmd_fill_buffer(cmd, previous.raw, 0, vk::WHOLE_SIZE, 0);
            d.cmd_fill_buffer(cmd, acc.raw, 0, vk::WHOLE_SIZE, 0);
            d.cmd_fill_buffer(cmd, through.raw, 0, vk::WHOLE_SIZE, 1.0f32.to_bits());
        }
        barrier(
            d,
            cmd,
            &[memory_barrier(Access::TRANSFER_WRITE_BUFFER, next)],
            &[],
        );
    }

    /// Resets this layer's keys to "none".
    fn record_layer_reset(&self, gpu: &Gpu, cmd: vk::CommandBuffer, prev: Access, next: Access) {
        let d = &gpu.device;
        barrier(
            d,
            cmd,
            &[memory_barrier(prev, Access::TRANSFER_WRITE_BUFFER)],
            &[],
        );
        // SAFETY: recording state; a transfer destination, ordered by the
        // barriers around it.
        unsafe { d.cmd_fill_buffer(cmd, self.state[1].buffer().raw, 0, vk::WHOLE_SIZE, u32::MAX) };
        barrier(
            d,
            cmd,
            &[memory_barrier(Access::TRANSFER_WRITE_BUFFER, next)],
            &[],
        );
    }

    fn record_shade(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        f: &FrameSets,
        p: &Push,
        effects: Effects,
    ) {
        let shade = &self.shade[&effects];
        shade.bind(gpu, cmd, Some(f.shade));
        shade.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, p);
        // SAFETY: recording state; bound compute pipeline and set.
        unsafe {
            gpu.device
                .cmd_dispatch(cmd, p.width.div_ceil(8), p.slice_rows.div_ceil(8), 1)
        };
    }

    fn record_resolve(&self, gpu: &Gpu, cmd: vk::CommandBuffer, f: &FrameSets, p: &Push) {
        let resolve = self.resolve.as_ref().expect("made");
        resolve.bind(gpu, cmd, Some(f.resolve));
        resolve.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, p);
        // SAFETY: recording state; bound compute pipeline and set.
        unsafe {
            gpu.device
                .cmd_dispatch(cmd, p.width.div_ceil(8), p.slice_rows.div_ceil(8), 1)
        };
    }

    /// Records the layers of the compute slice from `row0`, after its
    /// opaque shading (which the caller orders before with a compute
    /// barrier): the target's colour is in GENERAL layout.
    pub fn record_compute_slice(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        timer: &mut Timer,
        scene: &Scene3D,
        effects: Effects,
        row0: u32,
    ) -> GpuResult<()> {
        let f = self.frame.as_ref().expect("prepared");
        let find = self.find.as_ref().expect("made");
        let compute = Access::COMPUTE_RW_BUFFER;
        let d = &gpu.device;
        barrier(
            d,
            cmd,
            &[memory_barrier(compute, Access::TRANSFER_WRITE_BUFFER)],
            &[],
        );
        self.record_clear(gpu, cmd, compute);
        let max_groups = gpu.info.max_compute_work_group_count[0];
        // The bound's layers, then one more find pass to count the rest.
        for k in 0..=f.layers {
            self.record_layer_reset(gpu, cmd, compute, compute);
            find.bind(gpu, cmd, Some(f.find));
            find.push(
                gpu,
                cmd,
                vk::ShaderStageFlags::COMPUTE,
                &self.push(f, scene, f.items, row0),
            );
            dispatch_1d(gpu, cmd, f.items.div_ceil(WORKGROUP_SIZE), max_groups);
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            if k < f.layers {
                self.record_shade(gpu, cmd, f, &self.push(f, scene, 0, row0), effects);
            }
        }
        timer.mark(gpu, cmd, "transparent layers")?;
        barrier(
            d,
            cmd,
            &[memory_barrier(Access::COMPUTE_RW, Access::COMPUTE_RW)],
            &[],
        );
        self.record_resolve(gpu, cmd, f, &self.push(f, scene, 0, row0));
        timer.mark(gpu, cmd, "resolve layers")?;
        Ok(())
    }

    /// Records the pipeline's layers over the whole target, after the
    /// opaque rendering ended (its depth stored, in attachment layout).
    /// Leaves the target's colour in GENERAL layout for compute.
    #[allow(clippy::too_many_arguments)]
    pub fn record_graphics(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        timer: &mut Timer,
        scene: &Scene3D,
        effects: Effects,
        target: &crate::gpu::target::Target,
        viewport: vk::Viewport,
        push: PeelPush,
        vertex_buffer: vk::Buffer,
    ) -> GpuResult<()> {
        let f = self.frame.as_ref().expect("prepared");
        let draw = self.draw.as_ref().expect("made");
        let d = &gpu.device;
        let compute = Access::COMPUTE_RW_BUFFER;
        // The opaque depth, written by the opaque pass, read by the tests.
        let ds = vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL;
        barrier(
            d,
            cmd,
            &[],
            &[crate::gpu::sync::image_barrier(
                target.depth.raw,
                ds,
                Access::DEPTH_STENCIL_ATTACHMENT,
                Access::DEPTH_STENCIL_ATTACHMENT,
            )],
        );
        self.record_clear(gpu, cmd, FRAGMENT_RW_BUFFER);
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(target.depth.view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE);
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: target.depth.extent,
        };
        let info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .depth_attachment(&depth)
            .stencil_attachment(&depth);
        let first = 3 * f.split;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        for k in 0..=f.layers {
            // The previous layer's shading read and wrote what this reads.
            self.record_layer_reset(
                gpu,
                cmd,
                if k == 0 { FRAGMENT_RW_BUFFER } else { compute },
                FRAGMENT_RW_BUFFER,
            );
            if k > 0 {
                barrier(d, cmd, &[memory_barrier(compute, FRAGMENT_RW_BUFFER)], &[]);
            }
            // SAFETY: recording state; the depth image is in the layout
            // named in `info`; the draw reads the transparent suffix of
            // the bound vertex buffer.
            unsafe {
                d.cmd_begin_rendering(cmd, &info);
                d.cmd_set_viewport(cmd, 0, &[viewport]);
                d.cmd_set_scissor(cmd, 0, &[area]);
                draw.bind(gpu, cmd, Some(f.find));
                draw.push(gpu, cmd, stages, &push);
                d.cmd_bind_vertex_buffers(cmd, 0, &[vertex_buffer], &[0]);
                d.cmd_draw(cmd, 3 * f.count, 1, first, 0);
                d.cmd_end_rendering(cmd);
            }
            barrier(d, cmd, &[memory_barrier(FRAGMENT_RW_BUFFER, compute)], &[]);
            if k < f.layers {
                self.record_shade(gpu, cmd, f, &self.push(f, scene, 0, 0), effects);
                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            }
        }
        timer.mark(gpu, cmd, "transparent layers")?;
        barrier(
            d,
            cmd,
            &[],
            &[crate::gpu::sync::image_barrier(
                target.color.raw,
                vk::ImageAspectFlags::COLOR,
                Access::COLOR_ATTACHMENT,
                Access::COMPUTE_RW,
            )],
        );
        self.record_resolve(gpu, cmd, f, &self.push(f, scene, 0, 0));
        timer.mark(gpu, cmd, "resolve layers")?;
        Ok(())
    }

    /// After the submission: checks the compute find passes ran all their
    /// work and reads the overflow count.
    pub fn finish(&self, scene: &Scene3D, slices: u64) -> GpuResult<LayerStats> {
        let f = self.frame.as_ref().expect("prepared");
        if f.items > 0 {
            let c = self.completion.as_ref().expect("made");
            c.check(&[slices * u64::from(f.layers + 1) * u64::from(f.items)])?;
        }
        let overflow = self.overflow.as_ref().expect("made");
        let overflowed = u64::from(u32::from_le_bytes(
            overflow.mapped()[..4].try_into().expect("4 bytes"),
        ));
        if overflowed > 0 {
            log::warn!(
                "{overflowed} pixels have more than {} transparent layers (transparency_layers); their farther layers are not drawn",
                scene.transparency_layers
            );
        }
        Ok(LayerStats {
            bound: f.layers,
            triangles: f.count,
            overflowed,
        })
    }
}

/// The graphics find pass: the transparent triangles, depth-tested
/// (GREATER, no writes, early) against the opaque depth, no colour
/// attachments; `peel.frag` keeps the minimum key.
fn peel_pipeline(
    gpu: &Gpu,
    compiler: &mut crate::gpu::shader::ShaderCompiler,
) -> GpuResult<Pipeline> {
    if !gpu.info.fragment_stores_and_atomics {
        return Err(GpuError::MissingFeature {
            device: gpu.info.name.clone(),
            what: "fragmentStoresAndAtomics, which the pipeline's transparency layers use".into(),
        });
    }
    let vert = compiler.compile("peel.vert", &[])?.to_vec();
    let frag = compiler.compile("peel.frag", &[])?.to_vec();
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    let stages_flags = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let (set_layout, layout) = pipeline::layout(
        gpu,
        &[sb, sb],
        stages_flags,
        std::mem::size_of::<PeelPush>() as u32,
    )?;
    let raw = build(gpu, layout, &vert, &frag);
    match raw {
        Ok(raw) => Ok(Pipeline {
            raw,
            layout,
            set_layout,
            bind_point: vk::PipelineBindPoint::GRAPHICS,
        }),
        Err(e) => {
            // SAFETY: unused objects made above.
            unsafe {
                gpu.device.destroy_pipeline_layout(layout, None);
                gpu.device.destroy_descriptor_set_layout(set_layout, None);
            }
            Err(e)
        }
    }
}

fn build(
    gpu: &Gpu,
    layout: vk::PipelineLayout,
    vert: &[u32],
    frag: &[u32],
) -> GpuResult<vk::Pipeline> {
    let v = crate::gpu::shader::create_module(gpu, vert)?;
    let f = match crate::gpu::shader::create_module(gpu, frag) {
        Ok(f) => f,
        Err(e) => {
            // SAFETY: unused module made above.
            unsafe { gpu.device.destroy_shader_module(v, None) };
            return Err(e);
        }
    };
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(v)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(f)
            .name(c"main"),
    ];
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<GpuVertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = [vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 0,
    }];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(false)
        .depth_compare_op(vk::CompareOp::GREATER);
    let blend = vk::PipelineColorBlendStateCreateInfo::default();
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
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
    // SAFETY: modules are not needed after pipeline creation.
    unsafe {
        gpu.device.destroy_shader_module(v, None);
        gpu.device.destroy_shader_module(f, None);
    }
    result
        .map(|p| p[0])
        .map_err(|(_, e)| e)
        .vk("vkCreateGraphicsPipelines")
}

/// Whether a job's partitioned triangles have a transparent suffix, and
/// where it starts.
pub(super) fn transparent_split(scene: &Scene3D, triangles: &[ScreenTriangle]) -> Option<usize> {
    let s = transparency::split(scene, triangles);
    (s < triangles.len()).then_some(s)
}
