//! CSG by voxels on the GPU (`voxels`, `voxels-octree`): the second of the
//! course's three CSG renderings. Each CSG object is converted to the voxel
//! grid the rasterizers draw (`ray::voxel::Voxels::for_solid`, at its
//! shape's `voxels` resolution) and ray marched on the device, in f64: by
//! 3D DDA through the one-bit grid (`voxels`), or front to back through an
//! octree over the same voxels that skips empty space whole
//! (`voxels-octree`). Two registrations rather than a knob, so the accuracy
//! report and `compare` name each structure.
//!
//! Everything else in the scene (meshes, single exact primitives) is cast
//! exactly as `rays` casts it, from the same packing and shader code, so
//! every 3D scene renders and only the CSG trees change representation.
//! The marching is an operation-for-operation port of the host's
//! (`ray::voxel`): [`host_march`] is its oracle and [`march_on_device`]
//! reads back what the device found, hit for hit.

use ash::vk;
use glam::{DMat3, DVec3};
use gpu_allocator::MemoryLocation;

use super::compute::{merge_by_pass, slice_rows};
use super::rays::{self, Packed, RAY_STATE_BYTES};
use super::strategy::{
    Context, Drawn, Draws, Job, Lines, MeshJob, RasterStrategy, Registration, Runs, StrategyInfo,
    TargetUse,
};
use super::PassTime;
use crate::constants::*;
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::Submitter;
use crate::gpu::descriptors::{DescriptorPool, FramePool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::shader::spirv;
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::ray::cast::primary;
use crate::ray::voxel::{Octree, VoxelHit, Voxels};
use crate::ray::Ray;
use crate::scene::space::{Object, Scene3D, Tessellation};
use crate::shade::{pack as shade_pack, Effects};

const DRAWS: Draws = Draws {
    lines: Lines::None,
    polygons: false,
    meshes: false,
    msaa: false,
    rays: true,
    circles: false,
};

pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "voxels",
        about: "compute ray marching in f64 of each CSG tree's voxel grid (3D DDA, at the shape's `voxels`), other objects cast as `rays` casts them",
        draws: DRAWS,
        runs: Runs::Device,
    },
    make: |gpu| Ok(Box::new(VoxelCaster::new(gpu, March::Grid)?)),
};

pub const REGISTRATION_OCTREE: Registration = Registration {
    info: StrategyInfo {
        name: "voxels-octree",
        about: "compute ray marching in f64 of each CSG tree's voxels as an octree (front to back, skipping empty space), other objects cast as `rays` casts them",
        draws: DRAWS,
        runs: Runs::Device,
    },
    make: |gpu| Ok(Box::new(VoxelCaster::new(gpu, March::Octree)?)),
};

/// Which voxel structure is marched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum March {
    /// 3D DDA through the grid.
    Grid,
    /// Front-to-back octree traversal.
    Octree,
}

impl March {
    fn name(self) -> &'static str {
        match self {
            March::Grid => "voxels",
            March::Octree => "voxels-octree",
        }
    }
}

/// The item kind of a voxelised object (`voxel_cast.comp`'s VOXEL_ITEM):
/// past the `RAY_ITEM_*` codes so the two never meet.
pub const VOXEL_ITEM: u32 = 100;
/// The state word's flag for an octree walk that ran out of steps.
const VOXEL_TRUNCATED: u32 = 0x8000_0000;
/// `voxel_march.glsl`'s OCTREE_STEPS: the loop cost of one octree item.
const OCTREE_STEPS: u64 = 40_000;

/// `voxel_march.glsl`'s `VoxelObject`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuVoxelObject {
    inverse: [[f64; 4]; 4],
    lo_cell: [f64; 4],
    /// (cells a side, first word in the data, 0 grid / 1 octree, object).
    meta: [u32; 4],
    normal: [[f32; 4]; 3],
}

/// One CSG object's voxel form as marched.
pub struct Voxelised {
    /// The object's index in the scene.
    pub object: usize,
    /// Its shape's `voxels` (along the solid's longest side).
    pub resolution: u32,
    /// Cells a side of the marched cube (the grid's n + 2 with its margin;
    /// the octree's next power of two).
    pub side: usize,
    /// The grid's occupancy bits or the octree's nodes, 4 bytes a word.
    pub bytes: usize,
    lo: DVec3,
    cell: f64,
    structure: Structure,
}

enum Structure {
    Grid(Voxels),
    Octree(Octree),
}

impl Voxelised {
    /// `object`'s voxel form, if it is a voxelised CSG tree.
    pub fn of(object: &Object, index: usize, march: March) -> Option<Voxelised> {
        let exact = object.exact.as_ref()?;
        let Tessellation::Voxels(n) = exact.tessellation else {
            return None;
        };
        let grid = Voxels::for_solid(&exact.solid, n)?;
        let (lo, cell) = (grid.lo, grid.cell);
        let (side, structure) = match march {
            March::Grid => (grid.n, Structure::Grid(grid)),
            March::Octree => {
                // The same voxels, padded with empty ones to a power of two.
                let side = grid.n.next_power_of_two();
                let big = Voxels::build_cells(&exact.solid, lo, cell, side);
                (side, Structure::Octree(Octree::build(&big)))
            }
        };
        let bytes = match &structure {
            Structure::Grid(g) => g.memory_bytes(),
            Structure::Octree(o) => o.memory_bytes(),
        };
        Some(Voxelised {
            object: index,
            resolution: n,
            side,
            bytes,
            lo,
            cell,
            structure,
        })
    }

    /// The host's march of `ray` (in object space).
    pub fn first_hit(&self, ray: &Ray, t_max: f64) -> Option<VoxelHit> {
        match &self.structure {
            Structure::Grid(g) => g.first_hit(ray, t_max),
            Structure::Octree(o) => o.first_hit(ray, t_max),
        }
    }

    fn words(&self) -> Vec<u32> {
        match &self.structure {
            Structure::Grid(g) => g.words(),
            Structure::Octree(o) => o.words(),
        }
    }

    /// Loop steps one ray's march may take (the shader's bounds).
    fn cost(&self) -> u64 {
        match self.structure {
            Structure::Grid(_) => 3 * self.side as u64 + 16,
            Structure::Octree(_) => OCTREE_STEPS + 16,
        }
    }
}

/// What a ray marched into: the object, the parameter (t in [0, 1] over
/// the view volume), and the entered face (2 axis, plus 1 where the face's
/// normal points down the axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelPixel {
    pub object: u32,
    pub t: f64,
    pub face: u32,
}

fn face_code(normal: DVec3) -> u32 {
    let a = (0..3).find(|&a| normal[a] != 0.0).unwrap_or(0);
    2 * a as u32 + u32::from(normal[a] < 0.0)
}

/// The host's march of every pixel centre's primary ray through the
/// scene's voxelised objects only (the nearest, earlier object on a tie):
/// the oracle of [`march_on_device`]. Row-major.
pub fn host_march(scene: &Scene3D, march: March) -> Vec<Option<VoxelPixel>> {
    let inverse = scene.camera.clip_from_relative().inverse();
    let forms: Vec<(Voxelised, glam::DMat4)> = scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(k, o)| {
            let m = scene.camera.relative_from(&o.transform).inverse();
            Voxelised::of(o, k, march).map(|v| (v, m))
        })
        .collect();
    let (w, h) = (scene.width, scene.height);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let r = primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
            let mut best: Option<VoxelPixel> = None;
            for (v, m) in &forms {
                let local = Ray {
                    origin: m.transform_point3(r.origin),
                    dir: m.transform_vector3(r.dir),
                };
                if let Some(hit) = v.first_hit(&local, 1.0) {
                    if best.is_none_or(|b| hit.t < b.t) {
                        best = Some(VoxelPixel {
                            object: v.object as u32,
                            t: hit.t,
                            face: face_code(hit.normal),
                        });
                    }
                }
            }
            out.push(best);
        }
    }
    out
}

/// A scene packed for the voxel casters: `rays`' packing for everything
/// but the voxelised objects, which are items of their own.
pub struct VoxelPacked {
    pub rays: Packed,
    pub objects: Vec<GpuVoxelObject>,
    pub data: Vec<u32>,
    /// Each voxelised object's (object index, marched cells a side, bytes),
    /// in scene order.
    pub forms: Vec<(usize, usize, usize)>,
}

/// Voxel forms already built, by (solid, resolution): they do not depend
/// on the camera or the placement, so a caster keeps them across frames
/// (the last [`Forms::KEEP`] built).
#[derive(Default)]
pub struct Forms {
    kept: Vec<(crate::ray::csg::Csg, u32, Voxelised)>,
}

impl Forms {
    pub const KEEP: usize = 16;

    /// The form of `object` (scene index `k`), built at most once.
    fn get(&mut self, object: &Object, k: usize, march: March) -> Option<&Voxelised> {
        let exact = object.exact.as_ref()?;
        let Tessellation::Voxels(n) = exact.tessellation else {
            return None;
        };
        let found = self
            .kept
            .iter()
            .position(|(c, m, _)| *m == n && *c == exact.solid);
        let i = match found {
            Some(i) => i,
            None => {
                let v = Voxelised::of(object, k, march)?;
                if self.kept.len() == Forms::KEEP {
                    self.kept.remove(0);
                }
                self.kept.push((exact.solid.clone(), n, v));
                self.kept.len() - 1
            }
        };
        Some(&self.kept[i].2)
    }
}

/// Packs `scene` for `march`. Fails, naming the object, where `rays`
/// would (a CSG primitive tree too large for its lists) or where a CSG
/// tree cannot be voxelised.
pub fn pack(scene: &Scene3D, march: March) -> GpuResult<VoxelPacked> {
    pack_with(scene, march, &mut Forms::default())
}

/// [`pack`], taking voxel forms from `forms` (and keeping new ones there).
pub fn pack_with(scene: &Scene3D, march: March, forms: &mut Forms) -> GpuResult<VoxelPacked> {
    let mut out = VoxelPacked {
        rays: Packed::default(),
        objects: Vec::new(),
        data: Vec::new(),
        forms: Vec::new(),
    };
    let mut one = Scene3D {
        objects: Vec::new(),
        ..scene.clone()
    };
    for (k, object) in scene.objects.iter().enumerate() {
        let voxelised = matches!(
            object.exact.as_ref().map(|e| e.tessellation),
            Some(Tessellation::Voxels(_))
        );
        if voxelised {
            let Some(v) = forms.get(object, k, march) else {
                return Err(GpuError::Unsupported {
                    strategy: march.name(),
                    reason: format!(
                        "object `{}`: its CSG tree is unbounded or empty, so it has no voxels",
                        object.name
                    ),
                });
            };
            let m = scene.camera.relative_from(&object.transform);
            let inverse = m.inverse();
            let normal = DMat3::from_mat4(inverse).transpose();
            let f4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
            let p = &mut out.rays;
            p.items.push([
                VOXEL_ITEM,
                out.objects.len() as u32,
                k as u32,
                object.material,
            ]);
            p.costs.push(v.cost());
            out.objects.push(GpuVoxelObject {
                inverse: inverse.to_cols_array_2d(),
                lo_cell: [v.lo.x, v.lo.y, v.lo.z, v.cell],
                meta: [
                    v.side as u32,
                    out.data.len() as u32,
                    u32::from(march == March::Octree),
                    k as u32,
                ],
                normal: [normal.x_axis, normal.y_axis, normal.z_axis].map(f4),
            });
            out.data.extend(v.words());
            out.forms.push((k, v.side, v.bytes));
            continue;
        }
        one.objects = vec![object.clone()];
        let part = rays::pack(&one).map_err(|e| match e {
            GpuError::Unsupported { reason, .. } => GpuError::Unsupported {
                strategy: march.name(),
                reason,
            },
            e => e,
        })?;
        append(&mut out.rays, part, k as u32);
    }
    Ok(out)
}

/// Appends one object's packing, its indices moved past what `p` holds.
fn append(p: &mut Packed, part: Packed, object: u32) {
    let (boxes, triangles, solids, program, leaves) = (
        p.boxes.len() as u32 / 2,
        p.triangles.len() as u32,
        p.solids.len() as u32,
        p.program.len() as u32,
        p.leaves.len() as u32,
    );
    for mut it in part.items {
        it[1] += match it[0] {
            RAY_ITEM_BOUNDS => boxes,
            RAY_ITEM_TRIANGLE => triangles,
            _ => solids,
        };
        it[2] = object;
        p.items.push(it);
    }
    p.solids.extend(
        part.solids
            .into_iter()
            .map(|s| [s[0] + program, s[1], s[2], s[3]]),
    );
    p.program.extend(part.program.into_iter().map(|mut n| {
        if n[0] < RAY_OP_UNION {
            n[1] += leaves;
        }
        n
    }));
    p.triangles.extend(part.triangles);
    p.leaves.extend(part.leaves);
    p.boxes.extend(part.boxes);
    p.costs.extend(part.costs);
}

/// `ray_scene.glsl`'s `RayParams`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuRayParams {
    clip_to_relative: [[f64; 4]; 4],
    viewport: [f64; 4],
}

/// `ray_scene.glsl`'s `RayPush`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct RayPush {
    width: u32,
    height: u32,
    slice_row0: u32,
    slice_rows: u32,
    item_first: u32,
    item_count: u32,
    background: u32,
    first: u32,
}

/// Bytes of a list; an empty one still binds a buffer.
fn bytes<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
    let b = bytemuck::cast_slice(v).to_vec();
    if b.is_empty() {
        vec![0; 16]
    } else {
        b
    }
}

/// The cast pass's inputs, in binding order after the params: items,
/// triangles, solids, program, leaves, boxes, voxel objects, voxel data.
fn scene_lists(p: &VoxelPacked) -> [Vec<u8>; 8] {
    [
        bytes(&p.rays.items),
        bytes(&p.rays.triangles),
        bytes(&p.rays.solids),
        bytes(&p.rays.program),
        bytes(&p.rays.leaves),
        bytes(&p.rays.boxes),
        bytes(&p.objects),
        bytes(&p.data),
    ]
}

fn params(scene: &Scene3D) -> GpuRayParams {
    let vp = scene.viewport;
    GpuRayParams {
        clip_to_relative: scene
            .camera
            .clip_from_relative()
            .inverse()
            .to_cols_array_2d(),
        viewport: [vp.x, vp.y, vp.width, vp.height],
    }
}

/// Bindings of the cast pass: params, 8 scene lists, states (binding 7 is
/// the states, so the voxel lists sit at 8 and 9).
const CAST_BINDINGS: usize = 10;
/// Bindings of the shading pass: lights, materials, params, 6 ray lists,
/// states, the target image, the 2 voxel lists.
const SHADE_BINDINGS: usize = 13;

fn cast_pipeline(gpu: &Gpu) -> GpuResult<Pipeline> {
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    pipeline::compute(
        gpu,
        &spirv("voxel_cast.comp")?,
        &[sb; CAST_BINDINGS],
        std::mem::size_of::<RayPush>() as u32,
    )
}

/// The cast pass's resources in binding order: params, the six ray lists,
/// states, the two voxel lists.
fn cast_resources<'a>(
    params: &'a Buffer,
    lists: &[&'a Buffer],
    states: &'a Buffer,
) -> Vec<Resource<'a>> {
    let mut r = vec![Resource::Buffer(params)];
    r.extend(lists[..6].iter().map(|b| Resource::Buffer(b)));
    r.push(Resource::Buffer(states));
    r.extend(lists[6..].iter().map(|b| Resource::Buffer(b)));
    r
}

/// Records the cast dispatches of one slice of rows: one per chunk.
#[allow(clippy::too_many_arguments)]
fn record_cast(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    cast: &Pipeline,
    set: vk::DescriptorSet,
    chunks: &[(u32, u32)],
    (w, h): (u32, u32),
    (row0, rows): (u32, u32),
    background: u32,
) {
    let d = &gpu.device;
    let compute = Access::COMPUTE_RW_BUFFER;
    let groups = (w.div_ceil(8), rows.div_ceil(8));
    cast.bind(gpu, cmd, Some(set));
    // An empty scene still clears the states once.
    let runs = if chunks.is_empty() {
        vec![(0, 0)]
    } else {
        chunks.to_vec()
    };
    for (i, &(first, count)) in runs.iter().enumerate() {
        if i > 0 {
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
        }
        let push = RayPush {
            width: w,
            height: h,
            slice_row0: row0,
            slice_rows: rows,
            item_first: first,
            item_count: count,
            background,
            first: u32::from(i == 0),
        };
        cast.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &push);
        // SAFETY: recording state; bound compute pipeline and set.
        unsafe { d.cmd_dispatch(cmd, groups.0, groups.1, 1) };
    }
}

fn refuse_effects(scene: &Scene3D, strategy: &'static str) -> GpuResult<()> {
    let wanted = Effects::of(scene);
    let missing: Vec<&str> = [
        (wanted.shadows(), "shadows"),
        (wanted.transparency(), "transparency"),
        (wanted.textures, "textures"),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .map(|(_, name)| *name)
    .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(GpuError::Unsupported {
            strategy,
            reason: format!("casts no rays for {} yet", missing.join(", ")),
        })
    }
}

/// What the device's cast pass found at every pixel centre (row-major),
/// read back: the nearest hit over every item (voxelised objects marched,
/// the rest cast as `rays` casts them; `face` is 0 for those), and how
/// many pixels had an octree walk run out of steps.
pub struct DeviceMarch {
    pub pixels: Vec<Option<VoxelPixel>>,
    pub truncated: usize,
}

/// Runs `march`'s cast pass on `scene` in one submission of its own and
/// reads the pixel states back: what [`host_march`] is checked against.
/// The whole frame is one slice, so it is for small frames.
pub fn march_on_device(gpu: &Gpu, scene: &Scene3D, march: March) -> GpuResult<DeviceMarch> {
    if !gpu.info.shader_float64 {
        return Err(missing_f64(gpu));
    }
    let packed = pack(scene, march)?;
    let (w, h) = (scene.width, scene.height);
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let mut buffers: Vec<Buffer> = Vec::new();
    let mut made = || -> GpuResult<(Pipeline, DescriptorPool, Submitter, Buffer)> {
        buffers.push(Buffer::with_data(
            gpu,
            "voxel probe params",
            bytemuck::bytes_of(&params(scene)),
            usage,
        )?);
        for list in scene_lists(&packed) {
            buffers.push(Buffer::with_data(gpu, "voxel probe list", &list, usage)?);
        }
        let states = Buffer::new(
            gpu,
            "voxel probe states",
            u64::from(w) * u64::from(h) * RAY_STATE_BYTES,
            usage,
            MemoryLocation::GpuToCpu,
        )?;
        let cast = cast_pipeline(gpu)?;
        let pool = DescriptorPool::new(gpu, 1)?;
        let submitter = Submitter::new(gpu)?;
        Ok((cast, pool, submitter, states))
    };
    let (cast, pool, mut submitter, states) = match made() {
        Ok(x) => x,
        Err(e) => {
            for b in buffers {
                b.destroy(gpu);
            }
            return Err(e);
        }
    };
    let lists: Vec<&Buffer> = buffers[1..].iter().collect();
    let run = (|| {
        let set = pool.set(
            gpu,
            cast.set_layout,
            &cast_resources(&buffers[0], &lists, &states),
        )?;
        let chunks = rays::chunks(&packed.rays.costs, LOOP_BUDGET - 1000);
        submitter.run(gpu, |cmd| {
            record_cast(gpu, cmd, &cast, set, &chunks, (w, h), (0, h), 0);
            let host = Access::HOST_READ;
            barrier(
                &gpu.device,
                cmd,
                &[memory_barrier(Access::COMPUTE_RW_BUFFER, host)],
                &[],
            );
            Ok(())
        })
    })();
    let out = run.map(|()| {
        let raw = states.mapped();
        let mut truncated = 0;
        let pixels = (0..(w * h) as usize)
            .map(|i| {
                let at = i * RAY_STATE_BYTES as usize;
                let s = &raw[at..at + 16];
                let t = f64::from_le_bytes(s[..8].try_into().expect("8 bytes"));
                let item = u32::from_le_bytes(s[8..12].try_into().expect("4 bytes"));
                let word = u32::from_le_bytes(s[12..16].try_into().expect("4 bytes"));
                if word & VOXEL_TRUNCATED != 0 {
                    truncated += 1;
                }
                (item != u32::MAX).then(|| {
                    let it = packed.rays.items[item as usize];
                    VoxelPixel {
                        object: it[2],
                        t,
                        face: if it[0] == VOXEL_ITEM {
                            word & !VOXEL_TRUNCATED
                        } else {
                            0
                        },
                    }
                })
            })
            .collect();
        DeviceMarch { pixels, truncated }
    });
    submitter.destroy(gpu);
    pool.destroy(gpu);
    cast.destroy(gpu);
    states.destroy(gpu);
    for b in buffers {
        b.destroy(gpu);
    }
    out
}

fn missing_f64(gpu: &Gpu) -> GpuError {
    GpuError::MissingFeature {
        device: gpu.info.name.clone(),
        what: "shaderFloat64, which the voxel casters (f64 throughout) need".into(),
    }
}

struct VoxelCaster {
    march: March,
    cast: Option<Pipeline>,
    shades: std::collections::HashMap<Effects, Pipeline>,
    /// Params, lights, materials, then the eight scene lists.
    resident: Vec<Resident>,
    states: Scratch,
    pool: FramePool,
    forms: Forms,
}

impl VoxelCaster {
    fn new(gpu: &Gpu, march: March) -> GpuResult<VoxelCaster> {
        let cast = if gpu.info.shader_float64 {
            Some(cast_pipeline(gpu)?)
        } else {
            None
        };
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let resident = vec![
            Resident::per_frame("voxel ray params", usage),
            Resident::per_frame("voxel ray lights", usage),
            Resident::new("voxel ray materials", usage),
            Resident::new("voxel ray items", usage),
            Resident::new("voxel ray triangles", usage),
            Resident::new("voxel ray solids", usage),
            Resident::new("voxel ray program", usage),
            Resident::new("voxel ray leaves", usage),
            Resident::new("voxel ray boxes", usage),
            Resident::new("voxel objects", usage),
            Resident::new("voxel data", usage),
        ];
        Ok(VoxelCaster {
            march,
            cast,
            shades: std::collections::HashMap::new(),
            resident,
            states: Scratch::new("voxel pixel states", usage),
            pool: FramePool::default(),
            forms: Forms::default(),
        })
    }

    fn render(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let scene = job.scene;
        let name = self.march.name();
        let Some(cast) = &self.cast else {
            return Err(missing_f64(gpu));
        };
        refuse_effects(scene, name)?;
        if let std::collections::hash_map::Entry::Vacant(slot) = self.shades.entry(job.effects) {
            let code = job.effects.spirv(cx.compiler, "voxel_shade.comp")?;
            let sb = vk::DescriptorType::STORAGE_BUFFER;
            let mut kinds = [sb; SHADE_BINDINGS];
            kinds[10] = vk::DescriptorType::STORAGE_IMAGE;
            let push = std::mem::size_of::<RayPush>() as u32;
            slot.insert(pipeline::compute(gpu, &code, &kinds, push)?);
        }
        let shade = &self.shades[&job.effects];
        let packed = pack_with(scene, self.march, &mut self.forms)?;
        let mut lists = vec![
            bytemuck::bytes_of(&params(scene)).to_vec(),
            shade_pack::lights(scene),
            bytes(&shade_pack::materials(scene)),
        ];
        lists.extend(scene_lists(&packed));
        for (r, b) in self.resident.iter_mut().zip(&lists) {
            cx.hold(r, b)?;
        }
        let (w, h) = (scene.width, scene.height);
        let rows = slice_rows(gpu, w, h, RAY_STATE_BYTES);
        self.states
            .ensure(gpu, u64::from(rows) * u64::from(w) * RAY_STATE_BYTES)?;
        let chunks = rays::chunks(&packed.rays.costs, LOOP_BUDGET - 1000);
        let pool = self.pool.begin(gpu, 2)?;
        let r = &self.resident;
        let scene_lists: Vec<&Buffer> = r[3..].iter().map(|x| x.buffer()).collect();
        let cast_set = pool.set(
            gpu,
            cast.set_layout,
            &cast_resources(r[0].buffer(), &scene_lists, self.states.buffer()),
        )?;
        let mut shade_res = vec![
            Resource::Buffer(r[1].buffer()),
            Resource::Buffer(r[2].buffer()),
            Resource::Buffer(r[0].buffer()),
        ];
        shade_res.extend(scene_lists[..6].iter().map(|b| Resource::Buffer(b)));
        shade_res.push(Resource::Buffer(self.states.buffer()));
        shade_res.push(Resource::StorageImage(cx.target.color.view));
        shade_res.extend(scene_lists[6..].iter().map(|b| Resource::Buffer(b)));
        let shade_set = pool.set(gpu, shade.set_layout, &shade_res)?;
        let slices = h.div_ceil(rows);
        cx.timer.ensure_capacity(gpu, 2 + 2 * slices)?;
        let target = cx.target;
        let d = &gpu.device;
        let compute = Access::COMPUTE_RW_BUFFER;
        let background = u32::from_le_bytes(scene.background);
        cx.submit(|cmd, timer| {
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
            let mut row0 = 0;
            while row0 < h {
                let n = rows.min(h - row0);
                record_cast(
                    gpu,
                    cmd,
                    cast,
                    cast_set,
                    &chunks,
                    (w, h),
                    (row0, n),
                    background,
                );
                timer.mark(gpu, cmd, "march")?;
                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                shade.bind(gpu, cmd, Some(shade_set));
                let push = RayPush {
                    width: w,
                    height: h,
                    slice_row0: row0,
                    slice_rows: n,
                    item_first: 0,
                    item_count: 0,
                    background,
                    first: 0,
                };
                shade.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &push);
                // SAFETY: recording state; bound compute pipeline and set.
                unsafe { d.cmd_dispatch(cmd, w.div_ceil(8), n.div_ceil(8), 1) };
                timer.mark(gpu, cmd, "shade")?;
                row0 += rows;
                if row0 < h {
                    barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                }
            }
            Ok(TargetUse {
                color: Access::COMPUTE_RW,
                ids: None,
            })
        })?;
        Ok(merge_by_pass(cx.timer.passes(gpu)?))
    }
}

impl RasterStrategy for VoxelCaster {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        match job {
            Job::Mesh(m) => Ok(Drawn::Target(self.render(cx, m)?)),
            Job::Flat { .. } => Err(GpuError::Unsupported {
                strategy: self.march.name(),
                reason: "marches rays through 3D scenes only".into(),
            }),
        }
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        let me = *self;
        for r in me.resident {
            r.destroy(gpu);
        }
        me.states.destroy(gpu);
        me.pool.destroy(gpu);
        if let Some(c) = me.cast {
            c.destroy(gpu);
        }
        for (_, s) in me.shades {
            s.destroy(gpu);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_codes_follow_the_surface_mesh_normals() {
        assert_eq!(face_code(DVec3::X), 0);
        assert_eq!(face_code(-DVec3::X), 1);
        assert_eq!(face_code(DVec3::Y), 2);
        assert_eq!(face_code(-DVec3::Z), 5);
    }
}
