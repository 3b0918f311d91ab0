//! Spatial partitions traversed on the GPU: brute force, the uniform grid,
//! the octree and the kd-trees of `ray::partition`, each flattened into
//! buffers and walked by a compute shader in f64 (`partition_*.comp`) with
//! the same watertight test and tie rule as the host, so every first hit
//! (t bits and triangle index) and every work counter equals the host's.
//!
//! Not a raster strategy: it answers first-hit queries for a batch of rays,
//! which is what the partitions bench times and what a ray tracer's mesh
//! pass needs. The triangles and the structure stay resident; each cast
//! uploads its rays and is timed with timestamp queries.
//!
//! lavapipe ends an invocation's loops after 65 535 iterations, so a ray is
//! resumable: each pass runs it for at most a budget of loop steps, then it
//! saves its progress (best hit, counters, kd stack or DDA state) and counts
//! itself unfinished; passes repeat until no ray is. On a GPU without the
//! limit nearly every ray ends in the first pass.

use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;

use crate::constants::{
    LOOP_BUDGET, PARTITION_COST_TEST, PARTITION_KD_STACK, PARTITION_LIST_CHUNKS,
    PARTITION_NODE_CHUNKS,
};
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::sync::{barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::ray::partition::{Flat, FlatKind, Hit, Triangles, Work};
use crate::ray::Ray;

/// Stack entries of the kd traversal (`partition_common.glsl`'s KD_STACK).
pub const KD_STACK: usize = PARTITION_KD_STACK as usize;
/// Rays per batch (sizes the per-ray progress and stack buffers).
pub const BATCH: usize = 32_768;
/// Loop steps one invocation may run in one pass.
const BUDGET: u32 = (LOOP_BUDGET - 1000) as u32;
/// The smallest budget that still makes progress after restoring a full
/// kd stack.
const MIN_BUDGET: u32 = 2 * KD_STACK as u32 + 4 * COST_TEST;
/// Loop steps charged per triangle test (`partition_common.glsl`'s COST_TEST).
const COST_TEST: u32 = PARTITION_COST_TEST;
/// Storage-buffer bindings the index lists may span.
pub const LIST_CHUNKS: usize = PARTITION_LIST_CHUNKS as usize;
/// Storage-buffer bindings a tree's node records may span.
pub const NODE_CHUNKS: usize = PARTITION_NODE_CHUNKS as usize;
/// Most entries of one chunk: 2^30, within u32 indexing of any binding.
const MAX_CHUNK_SHIFT: u32 = 30;
/// Bytes of a list entry (u32) and of a node record (uvec4).
const LIST_ENTRY: u64 = 4;
const NODE_RECORD: u64 = 16;
/// Pass counters per submission (one u32 each).
const PASSES_PER_SUBMIT: u32 = 256;
/// More passes than this means something is wrong, not slow.
const MAX_PASSES: u32 = 1 << 16;
const WORKGROUP: u32 = 64;
const STATUS_DONE: u32 = 2;
const STATUS_OVERFLOW: u32 = 3;
const NO_HIT: u32 = u32::MAX;
/// Header, node chunks (the grid: cell offsets, then a pad), list chunks.
const STRUCTURE_BUFFERS: usize = 1 + NODE_CHUNKS + LIST_CHUNKS;
const BINDINGS: usize = 7 + STRUCTURE_BUFFERS;

/// `partition_common.glsl`'s PartitionRay.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuRay {
    origin: [f64; 4],
    dir: [f64; 4],
}

/// `partition_common.glsl`'s Progress.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Progress {
    t: f64,
    tri: u32,
    status: u32,
    steps: u32,
    tests: u32,
    sp: u32,
    cursor: u32,
}

/// `partition_common.glsl`'s Structure.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuStructure {
    lo: [f64; 4],
    hi: [f64; 4],
    res: [u32; 4],
    pad: [u32; 4],
}

/// `partition_common.glsl`'s PartitionPush.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    ray_count: u32,
    budget: u32,
    pass: u32,
    first: u32,
    tri_count: u32,
    list_shift: u32,
    node_shift: u32,
}

/// Which traversal a loaded structure runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Brute,
    Grid,
    Tree,
}

/// The first hits of one cast, with what each ray did and what it cost.
#[derive(Clone, Debug, Default)]
pub struct Cast {
    pub hits: Vec<Option<Hit>>,
    pub work: Vec<Work>,
    /// GPU time of every pass (timestamp queries), in milliseconds.
    pub gpu_ms: f64,
    /// Passes run over all batches (1 a batch when no ray was suspended).
    pub passes: u32,
}

/// Per-batch buffers.
struct Scratch {
    rays: Buffer,
    progress: Buffer,
    resume: Buffer,
    stack_range: Buffer,
    stack_node: Buffer,
    counters: Buffer,
}

impl Scratch {
    fn new(gpu: &Gpu) -> GpuResult<Scratch> {
        let sb = vk::BufferUsageFlags::STORAGE_BUFFER;
        let n = BATCH as u64;
        let mut made: Vec<Buffer> = Vec::new();
        let specs: [(&str, u64, vk::BufferUsageFlags, MemoryLocation); 6] = [
            ("partition rays", n * 64, sb, MemoryLocation::CpuToGpu),
            ("partition progress", n * 32, sb, MemoryLocation::GpuToCpu),
            ("partition resume", n * 64, sb, MemoryLocation::GpuOnly),
            (
                "partition stack ranges",
                n * 16 * KD_STACK as u64,
                sb,
                MemoryLocation::GpuOnly,
            ),
            (
                "partition stack nodes",
                n * 4 * KD_STACK as u64,
                sb,
                MemoryLocation::GpuOnly,
            ),
            (
                "partition pass counters",
                4 * u64::from(PASSES_PER_SUBMIT),
                sb | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            ),
        ];
        for (name, size, usage, at) in specs {
            match Buffer::new(gpu, name, size, usage, at) {
                Ok(b) => made.push(b),
                Err(e) => {
                    for b in made {
                        b.destroy(gpu);
                    }
                    return Err(e);
                }
            }
        }
        let mut it = made.into_iter();
        let mut next = || it.next().expect("six buffers");
        Ok(Scratch {
            rays: next(),
            progress: next(),
            resume: next(),
            stack_range: next(),
            stack_node: next(),
            counters: next(),
        })
    }

    fn destroy(self, gpu: &Gpu) {
        for b in [
            self.rays,
            self.progress,
            self.resume,
            self.stack_range,
            self.stack_node,
            self.counters,
        ] {
            b.destroy(gpu);
        }
    }
}

/// A loaded structure: its header, node records in chunks of 2^node_shift
/// (or cell offsets), and its index lists in chunks of 2^list_shift
/// entries (empty chunks padded).
struct Loaded {
    kind: Kind,
    buffers: [Buffer; STRUCTURE_BUFFERS],
    shifts: Shifts,
}

/// log2 of the entries one chunk binding holds: list entries, node records.
#[derive(Clone, Copy, Debug)]
struct Shifts {
    list: u32,
    node: u32,
}

impl Shifts {
    /// The most the device's binding range allows.
    fn device(gpu: &Gpu) -> Shifts {
        let shift = |bytes: u64| {
            let entries = u64::from(gpu.info.max_storage_buffer_range) / bytes;
            (63 - entries.max(1).leading_zeros()).min(MAX_CHUNK_SHIFT)
        };
        Shifts {
            list: shift(LIST_ENTRY),
            node: shift(NODE_RECORD),
        }
    }
}

/// First-hit queries over one triangle set on the GPU, through a structure
/// loaded with [`PartitionCaster::load`] (brute force until then).
pub struct PartitionCaster {
    pipelines: Vec<Pipeline>,
    submitter: Submitter,
    timer: Timer,
    tris: Buffer,
    tri_count: u32,
    loaded: Loaded,
    scratch: Scratch,
    budget: u32,
    /// Chunk sizes for the next load, and the device's largest.
    shifts: Shifts,
    device_shifts: Shifts,
}

fn bytes_or_pad<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
    let b = bytemuck::cast_slice(v).to_vec();
    if b.is_empty() {
        vec![0; 16]
    } else {
        b
    }
}

fn v4(v: DVec3) -> [f64; 4] {
    [v.x, v.y, v.z, 0.0]
}

/// Refuses an array past one storage-buffer binding (maxStorageBufferRange).
fn fits(gpu: &Gpu, name: &str, bytes: usize) -> GpuResult<()> {
    let range = u64::from(gpu.info.max_storage_buffer_range);
    if bytes as u64 > range {
        return Err(GpuError::Limit(format!(
            "{name}: {} MiB exceed one storage-buffer binding ({} MiB, the device's maxStorageBufferRange)",
            (bytes as u64).div_ceil(1 << 20),
            range >> 20
        )));
    }
    Ok(())
}

/// `items` cut into one chunk a name, of 2^shift entries each (empty ones
/// padded); refuses an array past all of them.
fn chunks<T: bytemuck::Pod>(
    what: &str,
    names: &[&'static str],
    items: &[T],
    shift: u32,
) -> GpuResult<Vec<(&'static str, Vec<u8>)>> {
    let per = 1usize << shift;
    let size = std::mem::size_of::<T>() as u64;
    if items.len() > names.len() * per {
        return Err(GpuError::Limit(format!(
            "{what}: {} MiB exceed {} storage-buffer bindings of {} MiB",
            (size * items.len() as u64).div_ceil(1 << 20),
            names.len(),
            (size * per as u64) >> 20
        )));
    }
    Ok(names
        .iter()
        .enumerate()
        .map(|(k, &name)| {
            let part = items.get(k * per..).unwrap_or(&[]);
            (name, bytes_or_pad(&part[..part.len().min(per)]))
        })
        .collect())
}

const LIST_NAMES: [&str; LIST_CHUNKS] = [
    "partition lists 0",
    "partition lists 1",
    "partition lists 2",
    "partition lists 3",
];
const NODE_NAMES: [&str; NODE_CHUNKS] = ["partition nodes 0", "partition nodes 1"];

/// Uploads `lists` as storage buffers, all or none.
fn upload(gpu: &Gpu, lists: &[(&str, Vec<u8>)]) -> GpuResult<Vec<Buffer>> {
    for (name, data) in lists {
        fits(gpu, name, data.len())?;
    }
    let mut made = Vec::new();
    for (name, data) in lists {
        match Buffer::with_data(gpu, name, data, vk::BufferUsageFlags::STORAGE_BUFFER) {
            Ok(b) => made.push(b),
            Err(e) => {
                for b in made {
                    b.destroy(gpu);
                }
                return Err(e);
            }
        }
    }
    Ok(made)
}

fn load_flat(gpu: &Gpu, flat: Option<&Flat>, tri_count: u32, shifts: Shifts) -> GpuResult<Loaded> {
    let loaded = |kind, b: Vec<Buffer>| -> GpuResult<Loaded> {
        Ok(Loaded {
            kind,
            buffers: b
                .try_into()
                .map_err(|_| GpuError::Limit("a buffer per structure array".into()))?,
            shifts,
        })
    };
    let Some(flat) = flat else {
        let mut lists = vec![("partition header", vec![0; 96])];
        lists.extend(chunks::<[u32; 4]>("", &NODE_NAMES, &[], shifts.node)?);
        lists.extend(chunks::<u32>("", &LIST_NAMES, &[], shifts.list)?);
        return loaded(Kind::Brute, upload(gpu, &lists)?);
    };
    if let Some(&bad) = flat.items.iter().find(|&&i| i >= tri_count) {
        return Err(GpuError::Limit(format!(
            "a partition lists triangle {bad} of {tri_count}"
        )));
    }
    let mut header = GpuStructure {
        lo: v4(flat.lo),
        hi: v4(flat.hi),
        res: [1; 4],
        pad: [0; 4],
    };
    let (kind, nodes) = match &flat.kind {
        FlatKind::Grid { res, first } => {
            header.res = [res[0], res[1], res[2], 0];
            let offsets = vec![
                (NODE_NAMES[0], bytes_or_pad(first)),
                (NODE_NAMES[1], vec![0; 16]),
            ];
            (Kind::Grid, offsets)
        }
        FlatKind::Tree { nodes, depth } => {
            if depth + 1 > KD_STACK {
                return Err(GpuError::Limit(format!(
                    "a tree {depth} levels deep needs {} stack entries; the GPU traversal keeps {KD_STACK}",
                    depth + 1
                )));
            }
            let records = chunks("partition nodes", &NODE_NAMES, nodes, shifts.node)?;
            (Kind::Tree, records)
        }
    };
    let mut lists = vec![("partition header", bytemuck::bytes_of(&header).to_vec())];
    lists.extend(nodes);
    lists.extend(chunks(
        "partition lists",
        &LIST_NAMES,
        &flat.items,
        shifts.list,
    )?);
    loaded(kind, upload(gpu, &lists)?)
}

impl PartitionCaster {
    /// Compiles the traversals and uploads `tris` (resident until
    /// [`PartitionCaster::destroy`]).
    pub fn new(gpu: &Gpu, tris: &Triangles) -> GpuResult<PartitionCaster> {
        if !gpu.info.shader_float64 {
            return Err(GpuError::MissingFeature {
                device: gpu.info.name.clone(),
                what: "shaderFloat64, which the partition traversals (f64) need".into(),
            });
        }
        let tri_count = u32::try_from(tris.v.len())
            .ok()
            .filter(|&n| n < NO_HIT)
            .ok_or_else(|| GpuError::Limit(format!("{} triangles", tris.v.len())))?;
        let sb = [vk::DescriptorType::STORAGE_BUFFER; BINDINGS];
        let push = std::mem::size_of::<Push>() as u32;
        let pipelines = pipeline::compute_all(
            gpu,
            &[
                ("partition_brute.comp", &sb, push),
                ("partition_grid.comp", &sb, push),
                ("partition_kd.comp", &sb, push),
            ],
        )?;
        let mut parts = Parts {
            pipelines,
            ..Parts::default()
        };
        let made = (|| -> GpuResult<PartitionCaster> {
            parts.submitter = Some(Submitter::new(gpu)?);
            parts.timer = Some(Timer::new(gpu, 2)?);
            let v: Vec<[f64; 4]> = tris
                .v
                .iter()
                .flat_map(|t| t.map(|p| [p.x, p.y, p.z, 0.0]))
                .collect();
            fits(gpu, "partition triangles", 32 * v.len())?;
            parts.tris = Some(Buffer::with_data(
                gpu,
                "partition triangles",
                &bytes_or_pad(&v),
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?);
            parts.loaded = Some(load_flat(gpu, None, tri_count, Shifts::device(gpu))?);
            parts.scratch = Some(Scratch::new(gpu)?);
            Ok(PartitionCaster {
                pipelines: std::mem::take(&mut parts.pipelines),
                submitter: parts.submitter.take().expect("made"),
                timer: parts.timer.take().expect("made"),
                tris: parts.tris.take().expect("made"),
                tri_count,
                loaded: parts.loaded.take().expect("made"),
                scratch: parts.scratch.take().expect("made"),
                budget: BUDGET,
                shifts: Shifts::device(gpu),
                device_shifts: Shifts::device(gpu),
            })
        })();
        if made.is_err() {
            parts.destroy(gpu);
        }
        made
    }

    /// Replaces the structure: `None` for brute force, or a flattened grid
    /// or tree over this caster's triangles. Refuses a tree deeper than the
    /// traversal's fixed stack.
    pub fn load(&mut self, gpu: &Gpu, flat: Option<&Flat>) -> GpuResult<()> {
        let loaded = load_flat(gpu, flat, self.tri_count, self.shifts)?;
        let old = std::mem::replace(&mut self.loaded, loaded);
        for b in old.buffers {
            b.destroy(gpu);
        }
        Ok(())
    }

    /// Loop steps a ray may run per pass (the default is lavapipe's limit
    /// less a margin); a small budget makes every ray suspend and resume,
    /// which tests use to check that resuming changes nothing.
    pub fn set_budget(&mut self, steps: u32) {
        self.budget = steps.clamp(MIN_BUDGET, BUDGET);
    }

    /// List entries and node records one binding holds for the next
    /// [`PartitionCaster::load`]: powers of two (rounded down), at least 1,
    /// at most what the device's binding range allows (the default). Small
    /// ones spread a small structure over several bindings, which tests use
    /// to check that chunking changes nothing.
    pub fn set_chunks(&mut self, list_entries: u32, node_records: u32) {
        let shift = |n: u32| 31 - n.max(1).leading_zeros();
        self.shifts = Shifts {
            list: shift(list_entries).min(self.device_shifts.list),
            node: shift(node_records).min(self.device_shifts.node),
        };
    }

    /// The first hit of every ray within `t < t_max` (each ray's `t` is in
    /// units of its own direction), by the loaded structure.
    pub fn cast(&mut self, gpu: &Gpu, rays: &[Ray], t_max: f64) -> GpuResult<Cast> {
        let mut out = Cast {
            hits: Vec::with_capacity(rays.len()),
            work: Vec::with_capacity(rays.len()),
            ..Cast::default()
        };
        let pool = DescriptorPool::new(gpu, 2)?;
        let result = self.cast_with(gpu, &pool, rays, t_max, &mut out);
        pool.destroy(gpu);
        result.map(|()| out)
    }

    fn cast_with(
        &mut self,
        gpu: &Gpu,
        pool: &DescriptorPool,
        rays: &[Ray],
        t_max: f64,
        out: &mut Cast,
    ) -> GpuResult<()> {
        let s = &self.scratch;
        let resources: Vec<Resource> = [
            &s.rays,
            &self.tris,
            &s.progress,
            &s.resume,
            &s.stack_range,
            &s.stack_node,
            &s.counters,
        ]
        .into_iter()
        .chain(&self.loaded.buffers)
        .map(Resource::Buffer)
        .collect();
        let pipe = &self.pipelines[match self.loaded.kind {
            Kind::Brute => 0,
            Kind::Grid => 1,
            Kind::Tree => 2,
        }];
        let set = pool.set(gpu, pipe.set_layout, &resources)?;
        // Brute force needs about this many passes; a structure's rays
        // mostly end in the first.
        let per_submit = match self.loaded.kind {
            Kind::Brute => {
                (u64::from(self.tri_count) * u64::from(COST_TEST) / u64::from(self.budget) + 2)
                    .min(u64::from(PASSES_PER_SUBMIT)) as u32
            }
            _ => 4,
        };
        for batch in rays.chunks(BATCH) {
            let gpu_rays: Vec<GpuRay> = batch
                .iter()
                .map(|r| GpuRay {
                    origin: [r.origin.x, r.origin.y, r.origin.z, t_max],
                    dir: v4(r.dir),
                })
                .collect();
            let bytes: &[u8] = bytemuck::cast_slice(&gpu_rays);
            self.scratch.rays.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
            let n = batch.len() as u32;
            let mut passes = 0u32;
            loop {
                let first_pass = passes;
                let timer = &mut self.timer;
                let counters = self.scratch.counters.raw;
                let d = &gpu.device;
                self.submitter.run(gpu, |cmd| {
                    timer.reset(gpu, cmd);
                    // SAFETY: recording state; a buffer with TRANSFER_DST.
                    unsafe { d.cmd_fill_buffer(cmd, counters, 0, vk::WHOLE_SIZE, 0) };
                    barrier(
                        d,
                        cmd,
                        &[memory_barrier(
                            Access::TRANSFER_WRITE_BUFFER,
                            Access::COMPUTE_RW_BUFFER,
                        )],
                        &[],
                    );
                    timer.mark(gpu, cmd, "start")?;
                    pipe.bind(gpu, cmd, Some(set));
                    for p in 0..per_submit {
                        if p > 0 {
                            let rw = Access::COMPUTE_RW_BUFFER;
                            barrier(d, cmd, &[memory_barrier(rw, rw)], &[]);
                        }
                        let push = Push {
                            ray_count: n,
                            budget: self.budget,
                            pass: p,
                            first: u32::from(first_pass + p == 0),
                            tri_count: self.tri_count,
                            list_shift: self.loaded.shifts.list,
                            node_shift: self.loaded.shifts.node,
                        };
                        pipe.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &push);
                        // SAFETY: recording state; bound compute pipeline and set.
                        unsafe { d.cmd_dispatch(cmd, n.div_ceil(WORKGROUP), 1, 1) };
                    }
                    timer.mark(gpu, cmd, "cast")?;
                    barrier(
                        d,
                        cmd,
                        &[memory_barrier(Access::COMPUTE_RW_BUFFER, Access::HOST_READ)],
                        &[],
                    );
                    Ok(())
                })?;
                out.gpu_ms += self.timer.passes(gpu)?.iter().map(|p| p.ms).sum::<f64>();
                passes += per_submit;
                let c = self.scratch.counters.mapped();
                let at = 4 * (per_submit as usize - 1);
                let left = u32::from_le_bytes([c[at], c[at + 1], c[at + 2], c[at + 3]]);
                if left == 0 {
                    break;
                }
                if passes >= MAX_PASSES {
                    return Err(GpuError::Incomplete {
                        pass: "partition traversal",
                        finished: u64::from(n - left),
                        expected: u64::from(n),
                    });
                }
            }
            // Passes that found every ray already done are not counted.
            out.passes += passes;
            let progress: &[Progress] =
                bytemuck::cast_slice(&self.scratch.progress.mapped()[..batch.len() * 32]);
            for p in progress {
                match p.status {
                    STATUS_DONE => {}
                    STATUS_OVERFLOW => {
                        return Err(GpuError::Limit(format!(
                            "a kd traversal outgrew its stack of {KD_STACK} entries"
                        )))
                    }
                    _ => {
                        return Err(GpuError::Incomplete {
                            pass: "partition traversal",
                            finished: progress.iter().filter(|p| p.status == STATUS_DONE).count()
                                as u64,
                            expected: u64::from(n),
                        })
                    }
                }
                out.hits.push((p.tri != NO_HIT).then_some((p.t, p.tri)));
                out.work.push(Work {
                    steps: u64::from(p.steps),
                    tests: u64::from(p.tests),
                });
            }
        }
        Ok(())
    }

    /// Device bytes of the loaded structure (its arrays, not the triangles).
    pub fn structure_bytes(&self) -> u64 {
        self.loaded.buffers.iter().map(|b| b.size).sum()
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.scratch.destroy(gpu);
        for b in self.loaded.buffers {
            b.destroy(gpu);
        }
        self.tris.destroy(gpu);
        self.timer.destroy(gpu);
        self.submitter.destroy(gpu);
        for p in self.pipelines {
            p.destroy(gpu);
        }
    }
}

/// What `new` has made so far, destroyed in reverse on an error.
#[derive(Default)]
struct Parts {
    pipelines: Vec<Pipeline>,
    submitter: Option<Submitter>,
    timer: Option<Timer>,
    tris: Option<Buffer>,
    loaded: Option<Loaded>,
    scratch: Option<Scratch>,
}

impl Parts {
    fn destroy(self, gpu: &Gpu) {
        if let Some(s) = self.scratch {
            s.destroy(gpu);
        }
        if let Some(l) = self.loaded {
            for b in l.buffers {
                b.destroy(gpu);
            }
        }
        if let Some(t) = self.tris {
            t.destroy(gpu);
        }
        if let Some(t) = self.timer {
            t.destroy(gpu);
        }
        if let Some(s) = self.submitter {
            s.destroy(gpu);
        }
        for p in self.pipelines {
            p.destroy(gpu);
        }
    }
}
