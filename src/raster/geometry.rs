//! The geometry stage on the GPU: `geom::stage::run` as seven compute passes.
//!
//! Design note: the stage lives here, beside the strategies, rather than in
//! `geom/`, because its output is the raster input itself: the `GpuVertex`
//! soup (`mesh.rs`) both GPU paths read, lavapipe's depth planes, and a
//! `VkDrawIndirectCommand` the graphics path draws with, all left in device
//! buffers. `geom/` stays pure Rust, and the CPU stage there stays the
//! oracle this one is tested against.
//!
//! One invocation runs one input triangle through the whole stage in f64
//! with `precise` operations in glam's operand order
//! (`shaders/include/geometry.glsl`), so every output bit equals the CPU
//! stage's; the tests check it on every example and on random meshes. A
//! triangle may leave as 0 to 8 triangles (clipping, culling, vanishing)
//! and ties go to the earlier one, so the output keeps the CPU order:
//! each triangle's outputs are counted first, prefix sums give every one a
//! slot, and the stage runs again to write them there. That costs one more
//! transform of the survivors but no 8-slot scratch per input triangle
//! (1.6 GB for a million).
//!
//! The passes are shaped by how lavapipe runs a shader: it executes every
//! branch for every SIMD vector of 8 invocations, masked, so a rare path
//! costs as much as a common one. Rare work therefore gets passes of its
//! own, dispatched indirectly over lists: `count` (every triangle, without
//! the clipper; crossing triangles are listed), `args`, `clip` (the
//! crossing ones), `prefix` (offsets within each workgroup, block totals,
//! the lists of triangles that output any), `scan` (block offsets, the
//! draw command and the emit dispatches), `emit` (listed triangles inside
//! every plane) and `emit clipped` (listed crossing ones). On the 1M
//! sphere of `benches/geometry.rs` this took the stage from about 8 times
//! the single-threaded CPU stage's time to about as long.
//!
//! [`Precision::F32`] compiles the same shaders with every real in f32 (an
//! accuracy knob: its output differs; [`snap_moves`] measures by how much).
//! The f64 stage needs `shaderFloat64`; without it [`GpuGeometry::new`]
//! fails with `GpuError::MissingFeature` and callers keep the CPU stage.

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4};
use gpu_allocator::MemoryLocation;

use super::compute::dispatch_1d;
use super::mesh::GpuVertex;
use super::PassTime;
use crate::constants::{
    CULL_CAMERA, CULL_NONE, CULL_SCREEN, GEOMETRY_ERROR_CLIP, GEOMETRY_ERROR_RECOUNT,
    GEOMETRY_ERROR_SUBGROUPS, GEOMETRY_OBJECT_VEC4S, GEOMETRY_PARAM_VEC4S, LOOP_BUDGET,
    SHADING_FLAT, SHADING_GOURAUD, SHADING_PHONG, VIEWER_DIRECTION, VIEWER_POINT, WORKGROUP_SIZE,
};
use crate::geom::camera::Viewer;
use crate::geom::clip::W_MIN;
use crate::geom::stage::GeometryStats;
use crate::geom::transform::normal_matrix;
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::Uploads;
use crate::gpu::shader::{spirv, ShaderCompiler};
use crate::gpu::sync::{barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::space::{Culling, Scene3D, ShadingModel};

/// Where a renderer runs the 3D geometry stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GeometryStage {
    /// `geom::stage::run` on the host (the oracle; every strategy).
    #[default]
    Cpu,
    /// These compute passes, in f64; strategies that take their output
    /// (`RasterStrategy::takes_device_geometry`) draw it where it lies, the
    /// others get the CPU stage's triangles, which are bit-identical.
    Gpu,
}

/// The arithmetic of the stage's reals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// f64, bit-identical to the CPU stage (needs `shaderFloat64`).
    F64,
    /// f32 throughout: the accuracy knob.
    F32,
}

/// Mirrors `GeometryPush` in `shaders/include/geometry_io.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct GeometryPush {
    triangle_count: u32,
    capacity: u32,
    viewer_kind: u32,
    culling: u32,
    shading: u32,
    block_count: u32,
    pad: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<GeometryPush>() == 32);

/// Mirrors `Object` in `geometry_io.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct GpuObject {
    position_base: u32,
    normal_base: u32,
    normal_count: u32,
    material_base: u32,
    material_count: u32,
    material: u32,
    mirrored: u32,
    pad: u32,
}
const _: () = assert!(std::mem::size_of::<GpuObject>() == 32);

/// Mirrors `InTriangle` in `geometry_io.glsl`: object-local indices.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct GpuInTriangle {
    positions: [u32; 3],
    normals: [u32; 3],
    material: u32,
    object: u32,
}
const _: () = assert!(std::mem::size_of::<GpuInTriangle>() == 32);

/// Mirrors the `Header` buffer in `geometry_io.glsl`; its first 16 bytes
/// are a `VkDrawIndirectCommand`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq, Eq)]
pub struct GpuGeometryHeader {
    /// vertexCount, instanceCount, firstVertex, firstInstance.
    pub draw: [u32; 4],
    /// Triangles out, also past the capacity.
    pub total: u32,
    /// Triangles written: min(total, capacity).
    pub written: u32,
    pad2: [u32; 2],
    /// Lengths of the lists: the triangles inside every clip plane that
    /// output any, those that cross a clip plane, and those of the latter
    /// that output any; one unused.
    pub list_counts: [u32; 4],
    /// input, degenerate, culled, outside, clipped, vanished, output, then
    /// the error bits (`GEOMETRY_ERROR_*`).
    pub stats: [u32; 8],
    /// The emit pass's `VkDispatchIndirectCommand`.
    pub emit_groups: [u32; 3],
    pad0: u32,
    /// The clip pass's `VkDispatchIndirectCommand`.
    pub clip_groups: [u32; 3],
    pad1: u32,
    /// The clipping emit pass's `VkDispatchIndirectCommand`.
    pub emit_clipped_groups: [u32; 3],
    pad3: u32,
}
const _: () = assert!(std::mem::size_of::<GpuGeometryHeader>() == 128);
/// Byte offsets of the passes' `VkDispatchIndirectCommand`s.
const EMIT_DISPATCH_OFFSET: u64 = 80;
const CLIP_DISPATCH_OFFSET: u64 = 96;
const EMIT_CLIPPED_DISPATCH_OFFSET: u64 = 112;
const HEADER_BYTES: usize = std::mem::size_of::<GpuGeometryHeader>();

/// Byte offset of the `VkDrawIndirectCommand` in [`GeometryBuffers::header`].
pub const DRAW_INDIRECT_OFFSET: u64 = 0;

impl GpuGeometryHeader {
    pub fn stats(&self) -> GeometryStats {
        let s = self.stats.map(|v| v as usize);
        GeometryStats {
            input: s[0],
            degenerate: s[1],
            culled: s[2],
            outside: s[3],
            clipped: s[4],
            vanished: s[5],
            output: s[6],
        }
    }
}

/// Bindings of the one descriptor set all the passes share.
const BINDINGS: usize = 16;
/// Of those, the inputs (uploaded), before the outputs (device-made).
const INPUT_BUFFERS: usize = 7;
/// Bytes of one output triangle's vertices.
const TRIANGLE_BYTES: u64 = 3 * std::mem::size_of::<GpuVertex>() as u64;

/// The pipelines of the passes of one precision, in the order they run
/// (see `PASSES`).
pub struct GpuGeometry {
    pipelines: Vec<Pipeline>,
    pub precision: Precision,
}

/// The shaders of the passes and their timestamp labels, in order.
const PASSES: [(&str, &str); 7] = [
    ("geometry_count.comp", "geometry count"),
    ("geometry_args.comp", "geometry args"),
    ("geometry_clip.comp", "geometry clip"),
    ("geometry_prefix.comp", "geometry prefix"),
    ("geometry_scan.comp", "geometry scan"),
    ("geometry_emit.comp", "geometry emit"),
    ("geometry_emit_clipped.comp", "geometry emit clipped"),
];

impl GpuGeometry {
    /// Builds the passes; `Precision::F64` needs `shaderFloat64`.
    pub fn new(
        gpu: &Gpu,
        compiler: &mut ShaderCompiler,
        precision: Precision,
    ) -> GpuResult<GpuGeometry> {
        if precision == Precision::F64 && !gpu.info.shader_float64 {
            return Err(GpuError::MissingFeature {
                device: gpu.info.name.clone(),
                what: "shaderFloat64, which the GPU geometry stage needs to match the CPU stage bit for bit (use the CPU stage)".into(),
            });
        }
        if !subgroup_arithmetic_in_compute(gpu) {
            return Err(GpuError::MissingFeature {
                device: gpu.info.name.clone(),
                what: "subgroup arithmetic and ballot operations in compute shaders, which the GPU geometry stage's prefix sums use".into(),
            });
        }
        let defines: &[(&str, Option<&str>)] = match precision {
            Precision::F64 => &[],
            Precision::F32 => &[("GEOMETRY_F32", None)],
        };
        let sb = [vk::DescriptorType::STORAGE_BUFFER; BINDINGS];
        let push = std::mem::size_of::<GeometryPush>() as u32;
        let mut make = |name: &str| -> GpuResult<Pipeline> {
            let words = match precision {
                Precision::F64 => spirv(name)?,
                Precision::F32 => compiler.compile(name, defines)?.to_vec(),
            };
            pipeline::compute(gpu, &words, &sb, push)
        };
        let mut pipelines = Vec::with_capacity(PASSES.len());
        for (name, _) in PASSES {
            match make(name) {
                Ok(p) => pipelines.push(p),
                Err(e) => {
                    for p in pipelines.into_iter().rev() {
                        p.destroy(gpu);
                    }
                    return Err(e);
                }
            }
        }
        Ok(GpuGeometry {
            pipelines,
            precision,
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        for p in self.pipelines.into_iter().rev() {
            p.destroy(gpu);
        }
    }

    /// Uploads `scene`'s meshes and allocates outputs for `capacity`
    /// triangles (None: as many as the scene has input triangles, within
    /// one storage-buffer binding).
    pub fn prepare(
        &self,
        gpu: &Gpu,
        scene: &Scene3D,
        capacity: Option<u32>,
    ) -> GpuResult<GeometryBuffers> {
        self.prepare_packed(gpu, scene, &self.pack(scene), capacity)
    }

    /// What `prepare` would upload for `scene`, packed, with the
    /// fingerprints of its meshes and of its view.
    pub fn pack(&self, scene: &Scene3D) -> PackedScene {
        let inputs = pack(scene, self.precision);
        let digest = |parts: &[&[u8]], extra: &[u8]| {
            let mut h = xxhash_rust::xxh3::Xxh3::new();
            for bytes in parts {
                h.update(&(bytes.len() as u64).to_le_bytes());
                h.update(bytes);
            }
            h.update(extra);
            h.digest128()
        };
        let mesh_key = digest(
            &[
                bytemuck::cast_slice(&inputs.objects),
                bytemuck::cast_slice(&inputs.triangles),
                inputs.positions.as_slice(),
                inputs.normals.as_slice(),
                bytemuck::cast_slice(&inputs.materials),
            ],
            &[
                inputs.viewer_kind as u8,
                scene.culling as u8,
                scene.shading as u8,
            ],
        );
        let view_key = digest(
            &[inputs.params.as_slice(), inputs.object_reals.as_slice()],
            &[],
        );
        PackedScene {
            mesh_key,
            view_key,
            inputs,
        }
    }

    fn prepare_packed(
        &self,
        gpu: &Gpu,
        scene: &Scene3D,
        packed: &PackedScene,
        capacity: Option<u32>,
    ) -> GpuResult<GeometryBuffers> {
        let inputs = &packed.inputs;
        let n = inputs.triangles.len();
        let triangle_count = u32::try_from(n)
            .map_err(|_| GpuError::Limit(format!("{n} triangles exceed the GPU geometry stage")))?;
        let block_count = triangle_count.div_ceil(WORKGROUP_SIZE).max(1);
        // The scan's invocations each loop twice over their chunk of blocks.
        if 2 * u64::from(block_count.div_ceil(WORKGROUP_SIZE)) > LOOP_BUDGET {
            return Err(GpuError::Limit(format!(
                "{n} triangles are more than the GPU geometry stage's scan can sum within lavapipe's loop limit"
            )));
        }
        // The emit pass is one indirect dispatch, without a base group.
        let max_groups = gpu.info.max_compute_work_group_count[0];
        if block_count > max_groups {
            return Err(GpuError::Limit(format!(
                "{n} triangles need more than the device's {max_groups} workgroups in one dispatch of the GPU geometry stage"
            )));
        }
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut made: Vec<Buffer> = Vec::with_capacity(BINDINGS);
        let uploaded = (|| {
            for (name, bytes) in [
                ("geometry params", inputs.params.as_slice()),
                ("geometry object reals", inputs.object_reals.as_slice()),
                ("geometry objects", bytemuck::cast_slice(&inputs.objects)),
                (
                    "geometry triangles",
                    bytemuck::cast_slice(&inputs.triangles),
                ),
                ("geometry positions", inputs.positions.as_slice()),
                ("geometry normals", inputs.normals.as_slice()),
                (
                    "geometry materials",
                    bytemuck::cast_slice(&inputs.materials),
                ),
            ] {
                made.push(Buffer::with_data(gpu, name, bytes, usage)?);
            }
            debug_assert_eq!(made.len(), INPUT_BUFFERS);
            Ok(())
        })();
        if let Err(e) = uploaded {
            for b in made {
                b.destroy(gpu);
            }
            return Err(e);
        }
        let push = GeometryPush {
            triangle_count,
            capacity: 0,
            viewer_kind: inputs.viewer_kind,
            culling: match scene.culling {
                Culling::None => CULL_NONE,
                Culling::Camera => CULL_CAMERA,
                Culling::Screen => CULL_SCREEN,
            },
            shading: match scene.shading {
                ShadingModel::Flat => SHADING_FLAT,
                ShadingModel::Gouraud => SHADING_GOURAUD,
                ShadingModel::Phong => SHADING_PHONG,
            },
            block_count,
            pad: [0; 2],
        };
        let capacity = capacity.unwrap_or(triangle_count);
        self.with_outputs(
            gpu,
            made,
            push,
            (packed.mesh_key, packed.view_key, inputs.bytes()),
            capacity,
        )
    }

    /// The buffers from `inputs` (the seven input buffers, kept as they
    /// are) and new outputs for `capacity` triangles (within one
    /// storage-buffer binding), with the descriptor set over them all. On
    /// failure every buffer is destroyed, the inputs too.
    fn with_outputs(
        &self,
        gpu: &Gpu,
        inputs: Vec<Buffer>,
        mut push: GeometryPush,
        (mesh_key, view_key, uploaded): (u128, u128, u64),
        capacity: u32,
    ) -> GpuResult<GeometryBuffers> {
        let (triangle_count, block_count) = (push.triangle_count, push.block_count);
        let capacity = capacity.clamp(1, max_capacity(gpu).max(1));
        let out_usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
        let mut made = inputs;
        let result = (|| {
            let cap = u64::from(capacity);
            for (name, size, extra) in [
                (
                    "geometry counts",
                    4 * u64::from(triangle_count),
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry blocks",
                    4 * u64::from(block_count),
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry header",
                    std::mem::size_of::<GpuGeometryHeader>() as u64,
                    vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::INDIRECT_BUFFER,
                ),
                (
                    "geometry vertices",
                    cap * TRIANGLE_BYTES,
                    vk::BufferUsageFlags::VERTEX_BUFFER,
                ),
                (
                    "geometry depth planes",
                    cap * 16,
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry plane terms",
                    cap * 8,
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry emit list",
                    4 * u64::from(triangle_count),
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry clip list",
                    4 * u64::from(triangle_count),
                    vk::BufferUsageFlags::empty(),
                ),
                (
                    "geometry emit clipped list",
                    4 * u64::from(triangle_count),
                    vk::BufferUsageFlags::empty(),
                ),
            ] {
                made.push(Buffer::new(
                    gpu,
                    name,
                    size,
                    out_usage | extra,
                    MemoryLocation::GpuOnly,
                )?);
            }
            let pool = DescriptorPool::new(gpu, 2)?;
            let resources: Vec<Resource> = made.iter().map(Resource::Buffer).collect();
            match pool.set(gpu, self.pipelines[0].set_layout, &resources) {
                Ok(set) => Ok((pool, set)),
                Err(e) => {
                    pool.destroy(gpu);
                    Err(e)
                }
            }
        })();
        let (pool, set) = match result {
            Ok(v) => v,
            Err(e) => {
                for b in made {
                    b.destroy(gpu);
                }
                return Err(e);
            }
        };
        push.capacity = capacity;
        Ok(GeometryBuffers {
            buffers: made,
            pool,
            set,
            push,
            mesh_key,
            view_key,
            uploaded,
        })
    }

    /// `held` with outputs for `capacity` triangles: the inputs stay (no
    /// upload), the outputs and the descriptor set are made anew.
    fn regrow(
        &self,
        gpu: &Gpu,
        held: GeometryBuffers,
        capacity: u32,
    ) -> GpuResult<GeometryBuffers> {
        let GeometryBuffers {
            mut buffers,
            pool,
            push,
            mesh_key,
            view_key,
            uploaded,
            ..
        } = held;
        pool.destroy(gpu);
        for b in buffers.drain(INPUT_BUFFERS..).rev() {
            b.destroy(gpu);
        }
        self.with_outputs(gpu, buffers, push, (mesh_key, view_key, uploaded), capacity)
    }

    /// Records the passes into `cmd`, a timestamp after each when a timer
    /// is given (labelled as in `PASSES`: "geometry count" and so on),
    /// and a barrier that makes the outputs visible to vertex input,
    /// indirect draws, compute shaders and transfers.
    pub fn record(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        buffers: &GeometryBuffers,
        mut timer: Option<&mut Timer>,
    ) -> GpuResult<()> {
        let d = &gpu.device;
        let stage = vk::ShaderStageFlags::COMPUTE;
        let push = &buffers.push;
        let max_groups = gpu.info.max_compute_work_group_count[0];
        let compute = Access::COMPUTE_RW;
        let header = buffers.header();
        // SAFETY: recording state; the header is a transfer destination.
        unsafe { d.cmd_fill_buffer(cmd, header.raw, 0, vk::WHOLE_SIZE, 0) };
        barrier(
            d,
            cmd,
            &[memory_barrier(Access::TRANSFER_WRITE, compute)],
            &[],
        );
        // The passes share one descriptor set (their layouts are alike).
        for (k, (p, (_, label))) in self.pipelines.iter().zip(PASSES).enumerate() {
            if k > 0 {
                barrier(
                    d,
                    cmd,
                    &[memory_barrier(compute, COMPUTE_AND_INDIRECT)],
                    &[],
                );
            }
            p.bind(gpu, cmd, Some(buffers.set));
            p.push(gpu, cmd, stage, push);
            match label {
                "geometry count" | "geometry prefix" => {
                    dispatch_1d(gpu, cmd, push.block_count, max_groups)
                }
                // SAFETY: recording state; bound compute pipeline and set.
                "geometry args" | "geometry scan" => unsafe { d.cmd_dispatch(cmd, 1, 1, 1) },
                // SAFETY: as above; the header holds the dispatch the args
                // or scan pass wrote, visible to indirect reads by the
                // barrier above.
                "geometry clip" => unsafe {
                    d.cmd_dispatch_indirect(cmd, header.raw, CLIP_DISPATCH_OFFSET)
                },
                "geometry emit" => unsafe {
                    d.cmd_dispatch_indirect(cmd, header.raw, EMIT_DISPATCH_OFFSET)
                },
                _ => unsafe {
                    d.cmd_dispatch_indirect(cmd, header.raw, EMIT_CLIPPED_DISPATCH_OFFSET)
                },
            }
            if let Some(t) = timer.as_deref_mut() {
                t.mark(gpu, cmd, label)?;
            }
        }
        barrier(d, cmd, &[memory_barrier(compute, CONSUMERS)], &[]);
        Ok(())
    }
}

/// The emit pass: its shader and its indirect dispatch.
const COMPUTE_AND_INDIRECT: Access = Access {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw(),
    ),
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
            | vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};

/// Whether compute shaders may use subgroup arithmetic and ballots.
fn subgroup_arithmetic_in_compute(gpu: &Gpu) -> bool {
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
    // SAFETY: a physical device of this instance; the chain is valid.
    unsafe {
        gpu.instance
            .get_physical_device_properties2(gpu.physical, &mut props)
    };
    let ops = vk::SubgroupFeatureFlags::BASIC
        | vk::SubgroupFeatureFlags::ARITHMETIC
        | vk::SubgroupFeatureFlags::BALLOT;
    subgroup
        .supported_stages
        .contains(vk::ShaderStageFlags::COMPUTE)
        && subgroup.supported_operations.contains(ops)
}

/// Everything that reads the stage's output.
const CONSUMERS: Access = Access {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT.as_raw()
            | vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::ALL_TRANSFER.as_raw(),
    ),
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::VERTEX_ATTRIBUTE_READ.as_raw()
            | vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::TRANSFER_READ.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};

/// The most output triangles one storage-buffer binding of vertices holds.
pub fn max_capacity(gpu: &Gpu) -> u32 {
    (u64::from(gpu.info.max_storage_buffer_range) / TRIANGLE_BYTES).min(u64::from(u32::MAX)) as u32
}

/// One scene's inputs and outputs on the device, and the descriptor set.
pub struct GeometryBuffers {
    /// In binding order (see `geometry_io.glsl`).
    buffers: Vec<Buffer>,
    pool: DescriptorPool,
    set: vk::DescriptorSet,
    push: GeometryPush,
    /// The fingerprint of the meshes the inputs hold (objects, triangles,
    /// positions, normals, materials, and the push constants).
    mesh_key: u128,
    /// The fingerprint of the view they hold: the camera (clip matrix,
    /// viewer, viewport) and the objects' camera-relative matrices.
    view_key: u128,
    /// Bytes of input uploaded to make them.
    uploaded: u64,
}

/// A scene packed for the stage, and the fingerprints that tell whether
/// buffers made for it can be used again: as they are (both equal), with
/// the view rewritten (the meshes equal: a moved camera or object), or
/// not at all.
pub struct PackedScene {
    inputs: Inputs,
    pub mesh_key: u128,
    pub view_key: u128,
}

impl GeometryBuffers {
    /// Rewrites the view inputs (camera parameters and object matrices,
    /// host-visible buffers) for `packed`, whose meshes these buffers hold.
    /// Only between frames: every submission is waited for. Returns the
    /// bytes written, or None when the sizes differ (then they cannot be).
    fn rewrite_view(&mut self, packed: &PackedScene) -> Option<u64> {
        debug_assert_eq!(self.mesh_key, packed.mesh_key);
        let views = [
            packed.inputs.params.as_slice(),
            packed.inputs.object_reals.as_slice(),
        ];
        if views
            .iter()
            .zip(&self.buffers)
            .any(|(v, b)| v.len() as u64 > b.size)
        {
            return None;
        }
        for (bytes, buffer) in views.iter().zip(&mut self.buffers) {
            buffer.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
        }
        self.view_key = packed.view_key;
        Some(views.iter().map(|v| v.len() as u64).sum())
    }

    /// Output triangles the buffers hold.
    pub fn capacity(&self) -> u32 {
        self.push.capacity
    }

    /// Input mesh triangles.
    pub fn input_triangles(&self) -> u32 {
        self.push.triangle_count
    }

    /// Per input triangle: the offset of its first output triangle within
    /// its workgroup's, << 4, | how many it output.
    pub fn counts(&self) -> &Buffer {
        &self.buffers[7]
    }

    /// `GpuGeometryHeader`: the indirect draw command, totals and stats.
    pub fn header(&self) -> &Buffer {
        &self.buffers[9]
    }

    /// The `GpuVertex` soup, three per triangle, in the CPU stage's order.
    pub fn vertices(&self) -> &Buffer {
        &self.buffers[10]
    }

    /// Per triangle, lavapipe's depth plane (dzdx, dzdy, a0, 0).
    pub fn planes(&self) -> &Buffer {
        &self.buffers[11]
    }

    /// Per triangle, the plane's (dzdx_terms, dzdy_terms).
    pub fn plane_terms(&self) -> &Buffer {
        &self.buffers[12]
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.pool.destroy(gpu);
        for b in self.buffers {
            b.destroy(gpu);
        }
    }

    /// Copies the header back (a submission of its own; waits for it).
    pub fn read_header(
        &self,
        gpu: &Gpu,
        submitter: &mut Submitter,
    ) -> GpuResult<GpuGeometryHeader> {
        read_back(gpu, submitter, &[self.header()], |staging| {
            Ok(bytemuck::pod_read_unaligned(
                &staging[0].mapped()[..HEADER_BYTES],
            ))
        })
    }

    /// Copies the outputs back (a submission of its own; waits for it).
    pub fn read(&self, gpu: &Gpu, submitter: &mut Submitter) -> GpuResult<GpuGeometryOutput> {
        let sources = [
            self.header(),
            self.counts(),
            self.vertices(),
            self.planes(),
            self.plane_terms(),
        ];
        read_back(gpu, submitter, &sources, |staging| {
            let header: GpuGeometryHeader =
                bytemuck::pod_read_unaligned(&staging[0].mapped()[..HEADER_BYTES]);
            let n = header.written as usize;
            let counts = self.push.triangle_count as usize;
            Ok(GpuGeometryOutput {
                header,
                counts: bytemuck::pod_collect_to_vec::<u8, u32>(&staging[1].mapped()[..4 * counts])
                    .into_iter()
                    .map(|c| c & 15)
                    .collect(),
                vertices: bytemuck::pod_collect_to_vec(
                    &staging[2].mapped()[..n * TRIANGLE_BYTES as usize],
                ),
                planes: bytemuck::pod_collect_to_vec(&staging[3].mapped()[..16 * n]),
                plane_terms: bytemuck::pod_collect_to_vec(&staging[4].mapped()[..8 * n]),
            })
        })
    }
}

/// Copies `sources` into host-visible buffers, waits, and hands those to
/// `decode`; they are freed afterwards whatever happens.
fn read_back<T>(
    gpu: &Gpu,
    submitter: &mut Submitter,
    sources: &[&Buffer],
    decode: impl FnOnce(&[Buffer]) -> GpuResult<T>,
) -> GpuResult<T> {
    let mut staging: Vec<Buffer> = Vec::new();
    let result = (|| {
        for s in sources {
            staging.push(Buffer::new(
                gpu,
                &format!("{} readback", s.name),
                s.size,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?);
        }
        submitter.run(gpu, |cmd| {
            for (s, t) in sources.iter().zip(&staging) {
                let region = [vk::BufferCopy {
                    src_offset: 0,
                    dst_offset: 0,
                    size: s.size,
                }];
                // SAFETY: recording state; both buffers are live and
                // `size` fits both.
                unsafe { gpu.device.cmd_copy_buffer(cmd, s.raw, t.raw, &region) };
            }
            barrier(
                &gpu.device,
                cmd,
                &[memory_barrier(Access::TRANSFER_WRITE, Access::HOST_READ)],
                &[],
            );
            Ok(())
        })?;
        decode(&staging)
    })();
    for b in staging {
        b.destroy(gpu);
    }
    result
}

/// The stage's outputs, read back.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuGeometryOutput {
    pub header: GpuGeometryHeader,
    /// Output triangles of each input triangle.
    pub counts: Vec<u32>,
    pub vertices: Vec<GpuVertex>,
    /// dzdx, dzdy, a0, 0.
    pub planes: Vec<[f32; 4]>,
    /// dzdx_terms, dzdy_terms.
    pub plane_terms: Vec<[f32; 2]>,
}

impl GpuGeometryOutput {
    pub fn stats(&self) -> GeometryStats {
        self.header.stats()
    }
}

/// Runs the stage on `scene` into `held` and waits; only the 80-byte
/// header is read back, to see that every triangle fitted. The inputs are
/// uploaded only when `held` holds none for this scene's meshes (their
/// packed bytes' fingerprint differs; `uploads` counts each upload); when
/// only the view changed (a moved camera or object), just the camera
/// parameters and object matrices are rewritten, counted as per-frame
/// data. When the output outgrows the capacity the buffers grow (inputs
/// uploaded again) and it runs again; past one storage-buffer binding it
/// fails with `GpuError::Limit`, as it does on a GPU error bit.
pub fn run_on_device(
    gpu: &Gpu,
    stage: &GpuGeometry,
    submitter: &mut Submitter,
    timer: &mut Timer,
    scene: &Scene3D,
    held: &mut Option<GeometryBuffers>,
    uploads: &mut Uploads,
) -> GpuResult<(GpuGeometryHeader, Vec<PassTime>)> {
    let packed = stage.pack(scene);
    let mut capacity = held
        .as_ref()
        .filter(|b| b.mesh_key == packed.mesh_key)
        .map(GeometryBuffers::capacity);
    loop {
        // The same meshes: outputs grown where too small, the view
        // rewritten where it moved; anything else is made anew.
        if let (Some(b), Some(cap)) = (held.as_ref(), capacity) {
            if b.mesh_key == packed.mesh_key && b.capacity() != cap {
                let b = held.take().expect("just seen");
                *held = Some(stage.regrow(gpu, b, cap)?);
                uploads.allocations += 1;
            }
        }
        let reused = match held.as_mut() {
            Some(b) if b.mesh_key == packed.mesh_key => {
                if b.view_key == packed.view_key {
                    true
                } else if let Some(bytes) = b.rewrite_view(&packed) {
                    uploads.count_upload(bytes, true);
                    true
                } else {
                    false
                }
            }
            _ => false,
        };
        if !reused {
            if let Some(old) = held.take() {
                old.destroy(gpu);
            }
            let made = stage.prepare_packed(gpu, scene, &packed, capacity)?;
            uploads.count_upload(made.uploaded, false);
            uploads.allocations += 1;
            *held = Some(made);
        }
        let buffers = held.as_ref().expect("made above");
        let result = (|| {
            timer.ensure_capacity(gpu, 1 + PASSES.len() as u32)?;
            submitter.run(gpu, |cmd| {
                timer.reset(gpu, cmd);
                timer.mark(gpu, cmd, "start")?;
                stage.record(gpu, cmd, buffers, Some(timer))
            })?;
            let passes = timer.passes(gpu)?;
            let header = buffers.read_header(gpu, submitter)?;
            check(&header)?;
            Ok((header, passes))
        })();
        let (header, passes) = match result {
            Ok(r) => r,
            Err(e) => {
                if let Some(b) = held.take() {
                    b.destroy(gpu);
                }
                return Err(e);
            }
        };
        if header.total <= header.written {
            return Ok((header, passes));
        }
        let needed = header.total;
        if needed > max_capacity(gpu) {
            if let Some(b) = held.take() {
                b.destroy(gpu);
            }
            return Err(GpuError::Limit(format!(
                "the GPU geometry stage output {needed} triangles, more than one storage-buffer binding holds ({})",
                max_capacity(gpu)
            )));
        }
        capacity = Some(needed);
    }
}

/// [`run_on_device`], then the whole output read back (for tests).
pub fn run_and_read(
    gpu: &Gpu,
    stage: &GpuGeometry,
    submitter: &mut Submitter,
    timer: &mut Timer,
    scene: &Scene3D,
) -> GpuResult<(GpuGeometryOutput, Vec<PassTime>)> {
    let mut held = None;
    let (_, passes) = run_on_device(
        gpu,
        stage,
        submitter,
        timer,
        scene,
        &mut held,
        &mut Uploads::default(),
    )?;
    let buffers = held.expect("run_on_device leaves its buffers");
    let out = buffers.read(gpu, submitter);
    buffers.destroy(gpu);
    Ok((out?, passes))
}

/// Err when the GPU reported an error bit.
fn check(header: &GpuGeometryHeader) -> GpuResult<()> {
    let bits = header.stats[7];
    if bits & GEOMETRY_ERROR_CLIP != 0 {
        return Err(GpuError::Limit(
            "GPU geometry stage: a clipped polygon had more vertices than a convex one can".into(),
        ));
    }
    if bits & GEOMETRY_ERROR_SUBGROUPS != 0 {
        return Err(GpuError::Limit(
            "GPU geometry stage: this device's subgroups do not hold consecutive invocations, which its prefix sums assume".into(),
        ));
    }
    if bits & GEOMETRY_ERROR_RECOUNT != 0 {
        return Err(GpuError::Limit(
            "GPU geometry stage: the emit pass disagreed with the count pass".into(),
        ));
    }
    Ok(())
}

/// How far the f32 variant's snapped vertices stray from the f64 (CPU) ones.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SnapReport {
    /// Input triangles whose output count is the same in both.
    pub compared_triangles: usize,
    /// Input triangles whose output count differs (culled, clipped or
    /// vanished differently).
    pub changed_triangles: usize,
    /// Output vertices compared (of the triangles with equal counts).
    pub vertices: usize,
    /// Of those, vertices whose snapped position differs.
    pub moved: usize,
    /// The largest move of one coordinate, in 1/256 pixel.
    pub max_move: u32,
}

/// Compares two runs of the stage (e.g. f32 against f64) vertex by vertex,
/// input triangle by input triangle.
pub fn snap_moves(reference: &GpuGeometryOutput, other: &GpuGeometryOutput) -> SnapReport {
    let mut r = SnapReport::default();
    let (mut a, mut b) = (0usize, 0usize);
    for (&ca, &cb) in reference.counts.iter().zip(&other.counts) {
        let (ca, cb) = (ca as usize, cb as usize);
        if ca == cb {
            r.compared_triangles += 1;
            for k in 0..3 * ca {
                let (Some(va), Some(vb)) = (
                    reference.vertices.get(3 * a + k),
                    other.vertices.get(3 * b + k),
                ) else {
                    break;
                };
                r.vertices += 1;
                let dx = (va.pos[0] - vb.pos[0]).abs();
                let dy = (va.pos[1] - vb.pos[1]).abs();
                if dx != 0.0 || dy != 0.0 {
                    r.moved += 1;
                    r.max_move = r.max_move.max(dx.max(dy) as u32);
                }
            }
        } else {
            r.changed_triangles += 1;
        }
        a += ca;
        b += cb;
    }
    r
}

/// The stage's inputs, flattened: reals as raw f64 or f32 bytes.
struct Inputs {
    params: Vec<u8>,
    object_reals: Vec<u8>,
    objects: Vec<GpuObject>,
    triangles: Vec<GpuInTriangle>,
    positions: Vec<u8>,
    normals: Vec<u8>,
    materials: Vec<u32>,
    viewer_kind: u32,
}

impl Inputs {
    fn bytes(&self) -> u64 {
        (self.params.len()
            + self.object_reals.len()
            + std::mem::size_of_val(self.objects.as_slice())
            + std::mem::size_of_val(self.triangles.as_slice())
            + self.positions.len()
            + self.normals.len()
            + std::mem::size_of_val(self.materials.as_slice())) as u64
    }
}

/// Appends reals in the stage's precision.
fn push_reals(out: &mut Vec<u8>, values: &[f64], precision: Precision) {
    for &v in values {
        match precision {
            Precision::F64 => out.extend_from_slice(&v.to_le_bytes()),
            Precision::F32 => out.extend_from_slice(&(v as f32).to_le_bytes()),
        }
    }
}

fn pack(scene: &Scene3D, precision: Precision) -> Inputs {
    let camera = &scene.camera;
    let mut params = Vec::new();
    push_reals(
        &mut params,
        &camera.clip_from_relative().to_cols_array(),
        precision,
    );
    let (viewer_kind, viewer) = match camera.relative_viewer {
        Viewer::Point(p) => (VIEWER_POINT, p),
        Viewer::Direction(d) => (VIEWER_DIRECTION, d),
    };
    push_reals(&mut params, &[viewer.x, viewer.y, viewer.z, 0.0], precision);
    let vp = scene.viewport;
    push_reals(&mut params, &[vp.x, vp.y, vp.width, vp.height], precision);
    push_reals(&mut params, &[W_MIN, 0.0, 0.0, 0.0], precision);
    let real = match precision {
        Precision::F64 => 8,
        Precision::F32 => 4,
    };
    assert_eq!(params.len(), GEOMETRY_PARAM_VEC4S as usize * 4 * real);
    let mut inputs = Inputs {
        params,
        object_reals: Vec::new(),
        objects: Vec::new(),
        triangles: Vec::with_capacity(scene.objects.iter().map(|o| o.mesh.triangles.len()).sum()),
        positions: Vec::with_capacity(
            4 * real
                * scene
                    .objects
                    .iter()
                    .map(|o| o.mesh.positions.len())
                    .sum::<usize>(),
        ),
        normals: Vec::with_capacity(
            4 * real
                * scene
                    .objects
                    .iter()
                    .map(|o| o.mesh.normals.len())
                    .sum::<usize>(),
        ),
        materials: Vec::new(),
        viewer_kind,
    };
    for (index, object) in scene.objects.iter().enumerate() {
        let m: DMat4 = camera.relative_from(&object.transform);
        let normals = normal_matrix(&m).unwrap_or(DMat3::ZERO);
        push_reals(&mut inputs.object_reals, &m.to_cols_array(), precision);
        for c in normals.to_cols_array_2d() {
            push_reals(
                &mut inputs.object_reals,
                &[c[0], c[1], c[2], 0.0],
                precision,
            );
        }
        let mesh = &object.mesh;
        inputs.objects.push(GpuObject {
            position_base: (inputs.positions.len() / (4 * real)) as u32,
            normal_base: (inputs.normals.len() / (4 * real)) as u32,
            normal_count: mesh.normals.len() as u32,
            material_base: inputs.materials.len() as u32,
            material_count: object.materials.len() as u32,
            material: object.material,
            mirrored: u32::from(m.determinant() < 0.0),
            pad: 0,
        });
        inputs.materials.extend_from_slice(&object.materials);
        for p in &mesh.positions {
            push_reals(&mut inputs.positions, &p.extend(0.0).to_array(), precision);
        }
        for n in &mesh.normals {
            push_reals(&mut inputs.normals, &n.extend(0.0).to_array(), precision);
        }
        inputs
            .triangles
            .extend(mesh.triangles.iter().map(|t| GpuInTriangle {
                positions: t.positions,
                normals: t.normals,
                material: t.material,
                object: index as u32,
            }));
    }
    assert_eq!(
        inputs.object_reals.len(),
        scene.objects.len() * GEOMETRY_OBJECT_VEC4S as usize * 4 * real
    );
    inputs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn output(counts: &[u32], xs: &[f32]) -> GpuGeometryOutput {
        GpuGeometryOutput {
            header: GpuGeometryHeader::default(),
            counts: counts.to_vec(),
            vertices: xs
                .iter()
                .map(|&x| GpuVertex {
                    pos: [x, 2.0 * x, 0.5, 1.0],
                    world: [0.0; 4],
                    normal: [0.0; 4],
                    face: [0.0; 4],
                })
                .collect(),
            planes: Vec::new(),
            plane_terms: Vec::new(),
        }
    }

    #[test]
    fn snap_moves_pairs_vertices_by_input_triangle() {
        // Triangle 0 outputs one triangle in both; triangle 1 two in the
        // reference but one in the other (skipped, yet its vertices still
        // advance both cursors); triangle 2 one in both, two vertices moved
        // (by 3 in x, 6 in y, and by 1, 2).
        let a = output(
            &[1, 2, 1],
            &[0., 1., 2., 10., 11., 12., 13., 14., 15., 20., 21., 22.],
        );
        let b = output(&[1, 1, 1], &[0., 1., 2., 10., 11., 12., 23., 21., 23.]);
        let r = snap_moves(&a, &b);
        assert_eq!(
            r,
            SnapReport {
                compared_triangles: 2,
                changed_triangles: 1,
                vertices: 6,
                moved: 2,
                max_move: 6,
            }
        );
    }
}
