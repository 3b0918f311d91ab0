//! The compute strategy for 3D scenes: a visibility buffer, then shading.
//!
//! Pass 1 (`raster_mesh.comp`) rasterizes every triangle with the 2D
//! scanline fill and keeps, per pixel, the 64-bit minimum of
//! (inverted depth bits << 32 | triangle index) with `atomicMin` in a
//! storage buffer (lavapipe has 64-bit buffer atomics but no 64-bit image
//! atomics). Its depths are lavapipe's own f32 arithmetic (`geom::depth`),
//! so it picks the pipeline's visible triangle at every pixel. Flat and
//! Gouraud scenes light their vertices once (`light_vertices.comp`); pass 2
//! (`shade_mesh.comp`) shades each pixel's winning triangle and writes its
//! id, so every pixel is lit exactly once however deep the scene is.
//!
//! Triangles go in batches whose buffers each fit one storage-buffer
//! binding (maxStorageBufferRange), so any number of triangles draws.
//! A [`Routing`] sends some of them to the per-triangle visibility pass
//! (`raster_mesh_triangles.comp`, see `per_triangle`) instead: same
//! buffers, same depth, same keys, so only the coverage loop differs.

use std::collections::HashMap;

use ash::vk;

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute::{
    dispatch_1d, merge_by_pass, push_items, rows_per_item, slice_rows, GpuPolygon, Push,
};
use super::mesh::{push_vertices, GpuVertex};
use super::peel::{transparent_split, Finder, Peel, STATE_BYTES_PER_PIXEL};
use super::per_triangle::{check_target, order_tiles, push_tiles, tile_shape, Routing};
use super::strategy::{Context, MeshJob, TargetUse};
use super::textures::TextureBuffers;
use super::PassTime;
use crate::constants::{
    DEPTH_FLAG_FUSED, FLAG_WRITE_IDS, LOOP_BUDGET, RULE_NON_ZERO, WORKGROUP_SIZE,
};
use crate::geom::depth::host_fuses;
use crate::geom::stage::ScreenTriangle;
use crate::gpu::buffer::Buffer;
use crate::gpu::descriptors::{DescriptorPool, FramePool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::shader::{spirv, ShaderCompiler};
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::space::{Scene3D, ShadingModel};
use crate::shade::{pack, Effects};

/// The two lighting pipelines of one variant.
pub(super) struct Variant {
    pub(super) light: Pipeline,
    pub(super) shade: Pipeline,
    /// The shade pass binds the texture buffers (7, 8).
    pub(super) textures: bool,
}

/// What one batch's lighting passes read, besides the variant.
pub(super) struct LightInputs<'a> {
    /// Lights, materials, the visibility buffer.
    pub(super) shared: [&'a Buffer; 3],
    pub(super) vertices: &'a Buffer,
    /// The lit vertex colours, written by the light pass.
    pub(super) colors: &'a Buffer,
    /// The texture table and texels, for a variant that samples textures.
    pub(super) textures: Option<[&'a Buffer; 2]>,
    /// The shadow maps and their lookup data (`shadow::pack`).
    pub(super) shadows: &'a Buffer,
}

impl Variant {
    /// One batch's light and shade descriptor sets; shared by the binned
    /// strategy, whose visibility buffer has the same keys.
    pub(super) fn sets(
        &self,
        gpu: &Gpu,
        pool: &DescriptorPool,
        target: &Target,
        inputs: LightInputs,
    ) -> GpuResult<(vk::DescriptorSet, vk::DescriptorSet)> {
        let [lights, materials, vis] = inputs.shared;
        let light = pool.set(
            gpu,
            self.light.set_layout,
            &[
                Resource::Buffer(lights),
                Resource::Buffer(materials),
                Resource::Buffer(inputs.vertices),
                Resource::Buffer(inputs.colors),
            ],
        )?;
        let mut resources = vec![
            Resource::Buffer(lights),
            Resource::Buffer(materials),
            Resource::Buffer(vis),
            Resource::Buffer(inputs.vertices),
            Resource::Buffer(inputs.colors),
            Resource::StorageImage(target.color.view),
            Resource::StorageImage(target.ids.view),
            Resource::Buffer(inputs.shadows),
        ];
        if self.textures {
            let [info, texels] = inputs
                .textures
                .ok_or_else(|| GpuError::Limit("the texture buffers were not held".into()))?;
            resources.extend([Resource::Buffer(info), Resource::Buffer(texels)]);
        }
        let shade = pool.set(gpu, self.shade.set_layout, &resources)?;
        Ok((light, shade))
    }

    /// Lights each batch's `push.count` vertices once (flat and Gouraud).
    pub(super) fn record_light(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        runs: impl IntoIterator<Item = (vk::DescriptorSet, Push)>,
    ) {
        let max_groups = gpu.info.max_compute_work_group_count[0];
        for (set, p) in runs {
            self.light.bind(gpu, cmd, Some(set));
            self.light.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &p);
            dispatch_1d(gpu, cmd, p.count.div_ceil(WORKGROUP_SIZE), max_groups);
        }
    }

    /// Shades one slice: each batch the pixels its triangles won, the
    /// first also the background.
    pub(super) fn record_shade(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        runs: impl IntoIterator<Item = (vk::DescriptorSet, Push)>,
    ) {
        for (set, p) in runs {
            self.shade.bind(gpu, cmd, Some(set));
            self.shade.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &p);
            // SAFETY: recording state; bound compute pipeline and set.
            unsafe {
                gpu.device
                    .cmd_dispatch(cmd, p.width.div_ceil(8), p.slice_rows.div_ceil(8), 1)
            };
        }
    }
}

pub struct ComputeMesh {
    /// None on a device without 64-bit buffer atomics or f64: 3D scenes then fail
    /// on this path with an error, while everything else still works.
    raster: Option<Pipeline>,
    /// The per-triangle visibility pass, when the routing uses it (and the
    /// device can run `raster`).
    triangles: Option<Pipeline>,
    routing: Routing,
    variants: HashMap<Effects, Variant>,
    /// Lights, materials; the visibility buffer.
    shared: [Resident; 2],
    textures: TextureBuffers,
    /// The shadow maps and their lookup data (per frame: camera-relative).
    shadows: Resident,
    vis: Scratch,
    per_batch: Vec<BatchBuffers>,
    completion: Option<Completion>,
    pool: FramePool,
    /// Passes of the completion sentinel (SENTINEL_PASSES; others only to
    /// test that truncation is detected).
    pub(crate) sentinel_passes: u32,
    /// The transparent layers, for scenes that have them.
    peel: Peel,
}

/// One batch of consecutive triangles, small enough that every buffer it
/// binds stays within maxStorageBufferRange: a scene of any size is drawn
/// batch by batch (ids stay global through `Push::id_base`), as the
/// visibility buffer is drawn slice by slice.
struct Batch {
    first: u32,
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    items: Vec<[u32; 4]>,
    /// Work items of the per-triangle pass.
    tiles: Vec<[u32; 4]>,
    planes: Vec<[f32; 4]>,
    vertices: Vec<GpuVertex>,
}

impl Batch {
    fn count(&self) -> u32 {
        self.polygons.len() as u32
    }
}

/// Bytes one triangle adds to its batch's largest per-triangle buffer (the
/// vertices, three `GpuVertex`).
const VERTEX_BYTES: u64 = 3 * std::mem::size_of::<GpuVertex>() as u64;
const ITEM_BYTES: u64 = 16;

fn batches(
    triangles: &[ScreenTriangle],
    width: u32,
    height: u32,
    range: u64,
    routing: &Routing,
) -> Vec<Batch> {
    let band = rows_per_item(3, LOOP_BUDGET);
    let tile = tile_shape(LOOP_BUDGET);
    let max_triangles = (range / VERTEX_BYTES).max(1);
    let max_items = (range / ITEM_BYTES).max(1) as usize;
    let mut out: Vec<Batch> = Vec::new();
    let mut scratch = Vec::new();
    for (index, t) in triangles.iter().enumerate() {
        let pts = t.v.map(|v| v.fixed);
        scratch.clear();
        let per_triangle = routing.per_triangle(&pts);
        if per_triangle {
            push_tiles(&mut scratch, 0, &pts, [0, 0, width, height], tile);
        } else {
            push_items(&mut scratch, 0, &pts, band, width, height);
        }
        let fits = out.last().is_some_and(|b| {
            u64::from(b.count()) < max_triangles
                && b.items.len().max(b.tiles.len()) + scratch.len() <= max_items
        });
        if !fits {
            out.push(Batch {
                first: index as u32,
                polygons: Vec::new(),
                points: Vec::new(),
                items: Vec::new(),
                tiles: Vec::new(),
                planes: Vec::new(),
                vertices: Vec::new(),
            });
        }
        let b = out.last_mut().expect("just pushed");
        let local = b.count();
        b.polygons.push(GpuPolygon {
            first_point: 3 * local,
            point_count: 3,
            rule: RULE_NON_ZERO,
            id: local,
        });
        b.points.extend_from_slice(&pts);
        b.planes.push([t.plane.dzdx, t.plane.dzdy, t.plane.a0, 0.0]);
        let to = if per_triangle {
            &mut b.tiles
        } else {
            &mut b.items
        };
        to.extend(scratch.iter().map(|&[_, a, b, c]| [local, a, b, c]));
        push_vertices(&mut b.vertices, t);
    }
    for b in &mut out {
        order_tiles(&mut b.tiles, routing.order);
    }
    if out.is_empty() {
        // No triangles: one empty batch still shades the background.
        out.push(Batch {
            first: 0,
            polygons: Vec::new(),
            points: Vec::new(),
            items: Vec::new(),
            tiles: Vec::new(),
            planes: Vec::new(),
            vertices: Vec::new(),
        });
    }
    out
}

/// A batch's buffers on the device, in binding order of the passes: the
/// packed triangles stay resident while the scene is unchanged.
struct BatchBuffers {
    polygons: Resident,
    points: Resident,
    items: Resident,
    tiles: Resident,
    planes: Resident,
    vertices: Resident,
    colors: Scratch,
}

impl BatchBuffers {
    fn new() -> BatchBuffers {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        BatchBuffers {
            polygons: Resident::new("mesh polygons", usage),
            points: Resident::new("mesh points", usage),
            items: Resident::new("mesh items", usage),
            tiles: Resident::new("mesh triangle tiles", usage),
            planes: Resident::new("mesh depth planes", usage),
            vertices: Resident::new("mesh vertices", usage),
            colors: Scratch::new("mesh vertex colours", usage),
        }
    }

    fn hold(&mut self, cx: &mut Context, b: &Batch) -> GpuResult<()> {
        cx.hold(&mut self.polygons, bytemuck::cast_slice(&b.polygons))?;
        cx.hold(&mut self.points, bytemuck::cast_slice(&b.points))?;
        cx.hold(&mut self.items, bytemuck::cast_slice(&b.items))?;
        cx.hold(&mut self.tiles, bytemuck::cast_slice(&b.tiles))?;
        cx.hold(&mut self.planes, bytemuck::cast_slice(&b.planes))?;
        cx.hold(&mut self.vertices, bytemuck::cast_slice(&b.vertices))?;
        self.colors
            .ensure(cx.gpu, (b.vertices.len() as u64).max(1) * 16)?;
        Ok(())
    }

    fn destroy(self, gpu: &Gpu) {
        for b in [
            self.polygons,
            self.points,
            self.items,
            self.tiles,
            self.planes,
            self.vertices,
        ] {
            b.destroy(gpu);
        }
        self.colors.destroy(gpu);
    }
}

pub(super) fn pack_rgba(c: [u8; 4]) -> u32 {
    u32::from_le_bytes(c)
}

impl ComputeMesh {
    pub fn new(gpu: &Gpu, routing: Routing) -> GpuResult<ComputeMesh> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<Push>() as u32;
        let capable = gpu.info.shader_buffer_int64_atomics && gpu.info.shader_float64;
        let bindings = [sb, sb, sb, sb, sb, sb];
        let raster = if capable {
            Some(pipeline::compute(
                gpu,
                &spirv("raster_mesh.comp")?,
                &bindings,
                push,
            )?)
        } else {
            None
        };
        let triangles = if capable && routing.uses_triangle_pass() {
            match spirv("raster_mesh_triangles.comp")
                .and_then(|code| pipeline::compute(gpu, &code, &bindings, push))
            {
                Ok(p) => Some(p),
                Err(e) => {
                    if let Some(r) = raster {
                        r.destroy(gpu);
                    }
                    return Err(e);
                }
            }
        } else {
            None
        };
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        Ok(ComputeMesh {
            raster,
            triangles,
            routing,
            variants: HashMap::new(),
            shared: [
                Resident::per_frame("mesh lights", usage),
                Resident::new("mesh materials", usage),
            ],
            textures: TextureBuffers::default(),
            shadows: Resident::per_frame("mesh shadows", usage),
            vis: Scratch::new(
                "mesh visibility buffer",
                usage | vk::BufferUsageFlags::TRANSFER_DST,
            ),
            per_batch: Vec::new(),
            completion: None,
            pool: FramePool::default(),
            sentinel_passes: SENTINEL_PASSES,
            peel: Peel::default(),
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        for r in self.shared {
            r.destroy(gpu);
        }
        self.textures.destroy(gpu);
        self.shadows.destroy(gpu);
        self.vis.destroy(gpu);
        for b in self.per_batch {
            b.destroy(gpu);
        }
        if let Some(c) = self.completion {
            c.destroy(gpu);
        }
        self.pool.destroy(gpu);
        self.peel.destroy(gpu);
        if let Some(r) = self.raster {
            r.destroy(gpu);
        }
        if let Some(t) = self.triangles {
            t.destroy(gpu);
        }
        for (_, v) in self.variants {
            v.light.destroy(gpu);
            v.shade.destroy(gpu);
        }
    }

    /// Draws the job's geometry-stage triangles with its variant.
    pub fn render(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let MeshJob {
            scene,
            triangles,
            effects,
            ids,
            ..
        } = *job;
        let Some(raster) = &self.raster else {
            return Err(GpuError::Limit(
                "the compute path's 3D visibility buffer needs shaderBufferInt64Atomics and shaderFloat64, which this device lacks (the graphics path works)".into(),
            ));
        };
        if let std::collections::hash_map::Entry::Vacant(slot) = self.variants.entry(effects) {
            slot.insert(make_variant(gpu, cx.compiler, effects)?);
        }
        let variant = &self.variants[&effects];
        let range = u64::from(gpu.info.max_storage_buffer_range);
        if self.routing.uses_triangle_pass() {
            check_target(scene.width, scene.height)?;
        }
        // Transparent triangles (a partitioned suffix) are peeled after the
        // opaque ones are drawn.
        let split = transparent_split(scene, triangles);
        let opaque = &triangles[..split.unwrap_or(triangles.len())];
        let batches = batches(opaque, scene.width, scene.height, range, &self.routing);
        let lights = pack::lights(scene);
        let materials = pack::materials(scene);
        cx.hold(&mut self.shared[0], &lights)?;
        cx.hold(&mut self.shared[1], bytemuck::cast_slice(&materials))?;
        let shadows = cx.shadows;
        cx.hold(&mut self.shadows, shadows)?;
        if variant.textures {
            self.textures.hold(cx, scene)?;
        }
        let per_pixel = if split.is_some() {
            STATE_BYTES_PER_PIXEL
        } else {
            8
        };
        let rows = slice_rows(gpu, scene.width, scene.height, per_pixel);
        self.vis
            .ensure(gpu, u64::from(rows) * u64::from(scene.width) * 8)?;
        while self.per_batch.len() < batches.len() {
            self.per_batch.push(BatchBuffers::new());
        }
        for (bb, b) in self.per_batch.iter_mut().zip(&batches) {
            bb.hold(cx, b)?;
        }
        let completion = Completion::reuse(
            &mut self.completion,
            gpu,
            &["visibility", "triangles"],
            self.sentinel_passes,
        )?;
        if let Some(split) = split {
            self.peel.prepare(
                cx,
                scene,
                triangles,
                split,
                effects,
                rows,
                Finder::Compute {
                    opaque: self.vis.buffer(),
                },
                [self.shared[0].buffer(), self.shared[1].buffer()],
            )?;
        }
        let pool = self.pool.begin(gpu, 4 * batches.len() as u32)?;
        let peel = split.map(|_| &self.peel);
        let passes = record_and_run(
            cx,
            (raster, self.triangles.as_ref()),
            variant,
            Run {
                ids,
                scene,
                batches: &batches,
                shared: [
                    self.shared[0].buffer(),
                    self.shared[1].buffer(),
                    self.vis.buffer(),
                ],
                shadows: self.shadows.buffer(),
                per_batch: &self.per_batch[..batches.len()],
                textures: variant.textures.then(|| self.textures.buffers()),
                completion,
                pool,
                peel: peel.map(|p| (p, effects)),
            },
        )?;
        if let Some(p) = peel {
            let slices = u64::from(scene.height.div_ceil(rows));
            cx.layers = Some(p.finish(scene, slices)?);
        }
        Ok(passes)
    }
}

/// Compiles and builds the lighting pipelines of one variant.
pub(super) fn make_variant(
    gpu: &Gpu,
    compiler: &mut ShaderCompiler,
    effects: Effects,
) -> GpuResult<Variant> {
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    let push = std::mem::size_of::<Push>() as u32;
    let light_spv = effects.spirv(compiler, "light_vertices.comp")?;
    let shade_spv = effects.spirv(compiler, "shade_mesh.comp")?;
    let light = pipeline::compute(gpu, &light_spv, &[sb, sb, sb, sb], push)?;
    let image = vk::DescriptorType::STORAGE_IMAGE;
    let textures = effects.samples_textures();
    let mut bindings = vec![sb, sb, sb, sb, sb, image, image, sb];
    if textures {
        bindings.extend([sb, sb]);
    }
    let shade = match pipeline::compute(gpu, &shade_spv, &bindings, push) {
        Ok(p) => p,
        Err(e) => {
            light.destroy(gpu);
            return Err(e);
        }
    };
    Ok(Variant {
        light,
        shade,
        textures,
    })
}

/// What one frame's recording reads.
struct Run<'a> {
    /// Write each pixel's visible triangle.
    ids: bool,
    scene: &'a Scene3D,
    batches: &'a [Batch],
    /// Lights, materials, the visibility buffer.
    shared: [&'a Buffer; 3],
    shadows: &'a Buffer,
    per_batch: &'a [BatchBuffers],
    textures: Option<[&'a Buffer; 2]>,
    completion: &'a Completion,
    pool: &'a DescriptorPool,
    /// The transparent layers and the variant that shades them.
    peel: Option<(&'a Peel, Effects)>,
}

/// The descriptor sets of one batch: raster (scanline and per-triangle),
/// per-vertex light, shade.
struct BatchSets {
    raster: vk::DescriptorSet,
    triangles: Option<vk::DescriptorSet>,
    light: vk::DescriptorSet,
    shade: vk::DescriptorSet,
}

/// The visibility passes: the scanline one and, when the routing uses it,
/// the per-triangle one.
fn record_and_run(
    cx: &mut Context,
    (raster, triangles): (&Pipeline, Option<&Pipeline>),
    variant: &Variant,
    run: Run,
) -> GpuResult<Vec<PassTime>> {
    let gpu = cx.gpu;
    let target = cx.target;
    let Run {
        ids,
        scene,
        batches,
        shared,
        shadows,
        per_batch,
        textures,
        completion,
        pool,
        peel,
    } = run;
    let vis = shared[2];
    let mut sets = Vec::with_capacity(per_batch.len());
    for bb in per_batch {
        let inputs = LightInputs {
            shared,
            vertices: bb.vertices.buffer(),
            colors: bb.colors.buffer(),
            textures,
            shadows,
        };
        let (light, shade) = variant.sets(gpu, pool, target, inputs)?;
        let triangles = match triangles {
            Some(t) => Some(pool.set(
                gpu,
                t.set_layout,
                &[
                    Resource::Buffer(bb.polygons.buffer()),
                    Resource::Buffer(bb.points.buffer()),
                    Resource::Buffer(bb.tiles.buffer()),
                    Resource::Buffer(vis),
                    Resource::Buffer(bb.planes.buffer()),
                    completion.resource(),
                ],
            )?),
            None => None,
        };
        sets.push(BatchSets {
            triangles,
            raster: pool.set(
                gpu,
                raster.set_layout,
                &[
                    Resource::Buffer(bb.polygons.buffer()),
                    Resource::Buffer(bb.points.buffer()),
                    Resource::Buffer(bb.items.buffer()),
                    Resource::Buffer(vis),
                    Resource::Buffer(bb.planes.buffer()),
                    completion.resource(),
                ],
            )?,
            light,
            shade,
        });
    }
    let (w, h) = (scene.width, scene.height);
    let rows = slice_rows(gpu, w, h, 8);
    let per_slice = if peel.is_some() { 5 } else { 3 };
    cx.timer
        .ensure_capacity(gpu, 4 + per_slice * h.div_ceil(rows))?;
    let d = &gpu.device;
    let stage = vk::ShaderStageFlags::COMPUTE;
    let (transfer, compute) = (Access::TRANSFER_WRITE_BUFFER, Access::COMPUTE_RW_BUFFER);
    let max_groups = gpu.info.max_compute_work_group_count[0];
    let per_vertex = scene.shading != ShadingModel::Phong;
    let background = pack_rgba(scene.background);
    let flags =
        if host_fuses() { DEPTH_FLAG_FUSED } else { 0 } | if ids { FLAG_WRITE_IDS } else { 0 };
    cx.submit(|cmd, timer| {
        timer.reset(gpu, cmd);
        timer.mark(gpu, cmd, "start")?;
        barrier(
            d,
            cmd,
            &[],
            &[
                image_barrier(
                    target.color.raw,
                    vk::ImageAspectFlags::COLOR,
                    Access::NONE,
                    Access::COMPUTE_RW,
                ),
                image_barrier(
                    target.ids.raw,
                    vk::ImageAspectFlags::COLOR,
                    Access::NONE,
                    Access::COMPUTE_RW,
                ),
            ],
        );
        let push = |count, row0: u32, batch: Option<&Batch>| Push {
            width: w,
            height: h,
            count,
            slice_row0: row0,
            slice_rows: rows.min(h - row0),
            background,
            clip_min: 0,
            clip_max: w | h << 16,
            id_base: batch.map_or(0, |b| b.first),
            id_count: batch.map_or(0, Batch::count),
            flags,
            pad: 0,
        };
        if per_vertex {
            let runs = batches.iter().zip(&sets);
            variant.record_light(
                gpu,
                cmd,
                runs.map(|(b, set)| (set.light, push(b.vertices.len() as u32, 0, Some(b)))),
            );
            timer.mark(gpu, cmd, "light vertices")?;
        }
        let mut row0 = 0;
        while row0 < h {
            // SAFETY: recording state; `vis` is a transfer destination and
            // the previous slice's shading is ordered before by the barrier.
            unsafe { d.cmd_fill_buffer(cmd, vis.raw, 0, vk::WHOLE_SIZE, u32::MAX) };
            barrier(d, cmd, &[memory_barrier(transfer, compute)], &[]);
            timer.mark(gpu, cmd, "clear")?;
            for (b, set) in batches.iter().zip(&sets) {
                let n = b.items.len() as u32;
                raster.bind(gpu, cmd, Some(set.raster));
                raster.push(gpu, cmd, stage, &push(n, row0, Some(b)));
                dispatch_1d(gpu, cmd, n.div_ceil(WORKGROUP_SIZE), max_groups);
                if let Some((t, tset)) = triangles.zip(set.triangles) {
                    let n = b.tiles.len() as u32;
                    t.bind(gpu, cmd, Some(tset));
                    t.push(gpu, cmd, stage, &push(n, row0, Some(b)));
                    dispatch_1d(gpu, cmd, n.div_ceil(WORKGROUP_SIZE), max_groups);
                }
                // Atomics of one batch need no ordering against the next.
            }
            timer.mark(gpu, cmd, "visibility")?;
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            // Each batch shades the pixels its triangles won; the first also
            // writes the background.
            let runs = batches.iter().zip(&sets);
            variant.record_shade(
                gpu,
                cmd,
                runs.map(|(b, set)| (set.shade, push(0, row0, Some(b)))),
            );
            timer.mark(gpu, cmd, "shade")?;
            if let Some((p, effects)) = peel {
                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                p.record_compute_slice(gpu, cmd, timer, scene, effects, row0)?;
            }
            row0 += rows;
            if row0 < h {
                barrier(d, cmd, &[memory_barrier(compute, transfer)], &[]);
            }
        }
        completion.record_host_read(gpu, cmd);
        Ok(TargetUse {
            color: Access::COMPUTE_RW,
            ids: ids.then_some(Access::COMPUTE_RW),
        })
    })?;
    // Every slice runs every batch's items.
    let items: u64 = batches.iter().map(|b| b.items.len() as u64).sum();
    let tiles: u64 = batches.iter().map(|b| b.tiles.len() as u64).sum();
    let slices = u64::from(h.div_ceil(rows));
    completion.check(&[slices * items, slices * tiles])?;
    Ok(merge_by_pass(cx.timer.passes(gpu)?))
}
