//! The compute strategy for 3D scenes: a visibility buffer, then shading.
//!
//! Pass 1 (`raster_mesh.comp`) rasterizes every triangle with the 2D
//! scanline fill and keeps, per pixel, the 64-bit minimum of
//! (depth bits << 32 | triangle index) with `atomicMin` in a storage buffer
//! (lavapipe has 64-bit buffer atomics but no 64-bit image atomics). Flat
//! and Gouraud scenes light their vertices once (`light_vertices.comp`);
//! pass 2 (`shade_mesh.comp`) shades each pixel's winning triangle, so every
//! pixel is lit exactly once however deep the scene is.

use std::collections::HashMap;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute::{
    dispatch_1d, merge_by_pass, push_items, rows_per_item, slice_rows, GpuPolygon, Push,
};
use super::mesh::{vertices, GpuVertex, MeshJob};
use super::{Frame, PassTime};
use crate::constants::{LOOP_BUDGET, RULE_NON_ZERO, WORKGROUP_SIZE};
use crate::geom::stage::ScreenTriangle;
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::shader::{spirv, ShaderCompiler};
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::space::{Scene3D, ShadingModel};
use crate::shade::{pack, Effects};

/// The two lighting pipelines of one variant.
struct Variant {
    light: Pipeline,
    shade: Pipeline,
}

pub struct ComputeMesh {
    /// None on a device without 64-bit buffer atomics: 3D scenes then fail
    /// on this path with an error, while everything else still works.
    raster: Option<Pipeline>,
    variants: HashMap<Effects, Variant>,
    /// Passes of the completion sentinel (SENTINEL_PASSES; others only to
    /// test that truncation is detected).
    pub(crate) sentinel_passes: u32,
}

/// What the raster pass reads.
struct Batch {
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    items: Vec<[u32; 4]>,
    planes: Vec<[f32; 4]>,
    vertices: Vec<GpuVertex>,
}

fn batch(triangles: &[ScreenTriangle], width: u32, height: u32) -> Batch {
    let band = rows_per_item(3, LOOP_BUDGET);
    let mut b = Batch {
        polygons: Vec::with_capacity(triangles.len()),
        points: Vec::with_capacity(triangles.len() * 3),
        items: Vec::new(),
        planes: Vec::with_capacity(triangles.len()),
        vertices: vertices(triangles),
    };
    for (index, t) in triangles.iter().enumerate() {
        let index = index as u32;
        let pts = t.v.map(|v| v.fixed);
        b.polygons.push(GpuPolygon {
            first_point: 3 * index,
            point_count: 3,
            rule: RULE_NON_ZERO,
            id: index,
        });
        b.points.extend_from_slice(&pts);
        b.planes.push([t.plane[0], t.plane[1], 0.0, t.plane[2]]);
        push_items(&mut b.items, index, &pts, band, width, height);
    }
    b
}

fn pack_rgba(c: [u8; 4]) -> u32 {
    u32::from_le_bytes(c)
}

impl ComputeMesh {
    pub fn new(gpu: &Gpu) -> GpuResult<ComputeMesh> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<Push>() as u32;
        let raster = if gpu.info.shader_buffer_int64_atomics {
            Some(pipeline::compute(
                gpu,
                &spirv("raster_mesh.comp")?,
                &[sb, sb, sb, sb, sb, sb],
                push,
            )?)
        } else {
            None
        };
        Ok(ComputeMesh {
            raster,
            variants: HashMap::new(),
            sentinel_passes: SENTINEL_PASSES,
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        if let Some(r) = self.raster {
            r.destroy(gpu);
        }
        for (_, v) in self.variants {
            v.light.destroy(gpu);
            v.shade.destroy(gpu);
        }
    }

    /// Renders the job's geometry-stage triangles with its variant.
    pub fn render(&mut self, job: MeshJob) -> GpuResult<Frame> {
        let MeshJob {
            gpu,
            compiler,
            submitter,
            timer,
            target,
            scene,
            triangles,
            effects,
        } = job;
        let Some(raster) = &self.raster else {
            return Err(GpuError::Limit(
                "the compute path's 3D visibility buffer needs shaderBufferInt64Atomics, which this device lacks (the graphics path works)".into(),
            ));
        };
        if let std::collections::hash_map::Entry::Vacant(slot) = self.variants.entry(effects) {
            slot.insert(make_variant(gpu, compiler, effects)?);
        }
        let variant = &self.variants[&effects];
        let b = batch(triangles, scene.width, scene.height);
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut buffers: Vec<Buffer> = Vec::new();
        let lights = pack::lights(scene);
        let materials = pack::materials(scene);
        let completion = Completion::new(gpu, &["visibility"], self.sentinel_passes)?;
        let result = (|| {
            for (name, bytes) in [
                ("mesh lights", lights.as_slice()),
                ("mesh materials", bytemuck::cast_slice(&materials)),
                ("mesh polygons", bytemuck::cast_slice(&b.polygons)),
                ("mesh points", bytemuck::cast_slice(&b.points)),
                ("mesh items", bytemuck::cast_slice(&b.items)),
                ("mesh depth planes", bytemuck::cast_slice(&b.planes)),
                ("mesh vertices", bytemuck::cast_slice(&b.vertices)),
            ] {
                buffers.push(Buffer::with_data(gpu, name, bytes, usage)?);
            }
            buffers.push(Buffer::new(
                gpu,
                "mesh vertex colours",
                (b.vertices.len() as u64).max(1) * 16,
                usage,
                MemoryLocation::GpuOnly,
            )?);
            let rows = slice_rows(gpu, scene.width, scene.height, 8);
            buffers.push(Buffer::new(
                gpu,
                "mesh visibility buffer",
                u64::from(rows) * u64::from(scene.width) * 8,
                usage | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?);
            let pool = DescriptorPool::new(gpu, 3)?;
            let r = record_and_run(
                gpu,
                raster,
                variant,
                submitter,
                timer,
                target,
                scene,
                &b,
                &buffers,
                &completion,
                &pool,
            );
            pool.destroy(gpu);
            r
        })();
        for buffer in buffers {
            buffer.destroy(gpu);
        }
        completion.destroy(gpu);
        let passes = result?;
        Ok(Frame::new(target.read_image(), passes))
    }
}

/// Compiles and builds the lighting pipelines of one variant.
fn make_variant(gpu: &Gpu, compiler: &mut ShaderCompiler, effects: Effects) -> GpuResult<Variant> {
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    let push = std::mem::size_of::<Push>() as u32;
    let light_spv = effects.spirv(compiler, "light_vertices.comp")?;
    let shade_spv = effects.spirv(compiler, "shade_mesh.comp")?;
    let light = pipeline::compute(gpu, &light_spv, &[sb, sb, sb, sb], push)?;
    let shade = match pipeline::compute(
        gpu,
        &shade_spv,
        &[sb, sb, sb, sb, sb, vk::DescriptorType::STORAGE_IMAGE],
        push,
    ) {
        Ok(p) => p,
        Err(e) => {
            light.destroy(gpu);
            return Err(e);
        }
    };
    Ok(Variant { light, shade })
}

#[allow(clippy::too_many_arguments)]
fn record_and_run(
    gpu: &Gpu,
    raster: &Pipeline,
    variant: &Variant,
    submitter: &mut Submitter,
    timer: &mut Timer,
    target: &Target,
    scene: &Scene3D,
    b: &Batch,
    buffers: &[Buffer],
    completion: &Completion,
    pool: &DescriptorPool,
) -> GpuResult<Vec<PassTime>> {
    let [lights, materials, polygons, points, items, planes, verts, colors, vis] = buffers else {
        unreachable!("nine buffers")
    };
    let raster_set = pool.set(
        gpu,
        raster.set_layout,
        &[
            Resource::Buffer(polygons),
            Resource::Buffer(points),
            Resource::Buffer(items),
            Resource::Buffer(vis),
            Resource::Buffer(planes),
            completion.resource(),
        ],
    )?;
    let light_set = pool.set(
        gpu,
        variant.light.set_layout,
        &[
            Resource::Buffer(lights),
            Resource::Buffer(materials),
            Resource::Buffer(verts),
            Resource::Buffer(colors),
        ],
    )?;
    let shade_set = pool.set(
        gpu,
        variant.shade.set_layout,
        &[
            Resource::Buffer(lights),
            Resource::Buffer(materials),
            Resource::Buffer(vis),
            Resource::Buffer(verts),
            Resource::Buffer(colors),
            Resource::StorageImage(target.color.view),
        ],
    )?;
    let (w, h) = (scene.width, scene.height);
    let rows = slice_rows(gpu, w, h, 8);
    timer.ensure_capacity(gpu, 3 + 3 * h.div_ceil(rows))?;
    let d = &gpu.device;
    let stage = vk::ShaderStageFlags::COMPUTE;
    let transfer = Access {
        layout: vk::ImageLayout::UNDEFINED,
        ..Access::TRANSFER_WRITE
    };
    let compute = Access {
        layout: vk::ImageLayout::UNDEFINED,
        ..Access::COMPUTE_RW
    };
    let max_groups = gpu.info.max_compute_work_group_count[0];
    let per_vertex = scene.shading != ShadingModel::Phong;
    let background = pack_rgba(scene.background);
    submitter.run(gpu, |cmd| {
        timer.reset(gpu, cmd);
        timer.mark(gpu, cmd, "start")?;
        barrier(
            d,
            cmd,
            &[],
            &[image_barrier(
                target.color.raw,
                vk::ImageAspectFlags::COLOR,
                Access::NONE,
                Access::COMPUTE_RW,
            )],
        );
        let push = |count, row0: u32| Push {
            width: w,
            height: h,
            count,
            slice_row0: row0,
            slice_rows: rows.min(h - row0),
            background,
            clip_min: 0,
            clip_max: w | h << 16,
        };
        if per_vertex {
            let n = b.vertices.len() as u32;
            variant.light.bind(gpu, cmd, Some(light_set));
            variant.light.push(gpu, cmd, stage, &push(n, 0));
            dispatch_1d(gpu, cmd, n.div_ceil(WORKGROUP_SIZE), max_groups);
            timer.mark(gpu, cmd, "light vertices")?;
        }
        let mut row0 = 0;
        while row0 < h {
            // SAFETY: recording state; `vis` is a transfer destination and
            // the previous slice's shading is ordered before by the barrier.
            unsafe { d.cmd_fill_buffer(cmd, vis.raw, 0, vk::WHOLE_SIZE, u32::MAX) };
            barrier(d, cmd, &[memory_barrier(transfer, compute)], &[]);
            timer.mark(gpu, cmd, "clear")?;
            let n = b.items.len() as u32;
            raster.bind(gpu, cmd, Some(raster_set));
            raster.push(gpu, cmd, stage, &push(n, row0));
            dispatch_1d(gpu, cmd, n.div_ceil(WORKGROUP_SIZE), max_groups);
            timer.mark(gpu, cmd, "visibility")?;
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            let p = push(0, row0);
            variant.shade.bind(gpu, cmd, Some(shade_set));
            variant.shade.push(gpu, cmd, stage, &p);
            // SAFETY: recording state; bound compute pipeline and set.
            unsafe { d.cmd_dispatch(cmd, w.div_ceil(8), p.slice_rows.div_ceil(8), 1) };
            timer.mark(gpu, cmd, "shade")?;
            row0 += rows;
            if row0 < h {
                barrier(d, cmd, &[memory_barrier(compute, transfer)], &[]);
            }
        }
        target.record_readback(gpu, cmd, Access::COMPUTE_RW);
        completion.record_host_read(gpu, cmd);
        timer.mark(gpu, cmd, "readback")?;
        Ok(())
    })?;
    completion.check(&[u64::from(h.div_ceil(rows)) * b.items.len() as u64])?;
    Ok(merge_by_pass(timer.passes(gpu)?))
}
