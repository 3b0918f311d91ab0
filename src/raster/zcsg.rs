//! Z-buffer CSG on the graphics path (`zcsg`): image-space CSG by depth
//! peeling with a parity count.
//!
//! Plain objects (meshes and single primitives) are drawn exactly as the
//! `graphics` strategy draws them ([`GraphicsMesh`], with the CSG objects'
//! triangles collapsed to points, so ids keep indexing the job's
//! triangles). Each CSG object is then drawn as its leaves, each leaf
//! tessellated by its mesh generator at the tree's `segments`: the
//! pipeline rasterizes every leaf's front faces and back faces (the
//! geometry stage's screen culling, once per orientation, so facing is the
//! rasterizer's own) into per-pixel fragment lists (`zcsg.frag`), with the
//! plain objects' nearest depth alongside. `zcsg_resolve.comp` sorts each
//! list and walks its layers front to back, toggling each leaf's inside
//! state and evaluating every tree's post-order program after each layer;
//! the first layer where a tree's result changes is the visible surface.
//!
//! Why peeling with parity rather than Goldfeather: Goldfeather's
//! algorithm needs a tree normalised to a sum of products (exponential in
//! the worst case) and several stencil passes per product; peeling keeps
//! the tree as it is (any nesting, transforms on any node), takes one
//! raster pass and one compute pass whatever the tree, and gives the same
//! layer order as the host's Roth merge, coincident faces included. Its
//! cost is memory: [`MAX_LAYERS`] fragments a pixel; a frame whose pixel
//! needs more is refused (`GpuError::Unsupported`), never cut short.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec4};
use gpu_allocator::MemoryLocation;

use super::graphics::viewport_push;
use super::graphics_mesh::GraphicsMesh;
use super::mesh::{push_vertices, GpuVertex};
use super::strategy::{
    Context, Drawn, Draws, Job, Lines, MeshJob, RasterStrategy, Registration, Runs, StrategyInfo,
    TargetUse,
};
use super::PassTime;
use crate::geom::stage::{self, ScreenTriangle};
use crate::gpu::buffer::Buffer;
use crate::gpu::descriptors::{FramePool, Resource};
use crate::gpu::error::VkContext;
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::ray::csg::{Csg, Op};
use crate::ray::mesh_leaf::MeshLeaf;
use crate::ray::shape::Primitive;
use crate::scene::file3d::shape::{canonical_mesh, place};
use crate::scene::space::{Culling, Object, Scene3D, ShadingModel, Tessellation};
use crate::shade::{pack, Effects};

const NAME: &str = "zcsg";

/// Image-space CSG on the pipeline: depth peeling with a parity count.
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: NAME,
        about: "the Vulkan graphics pipeline, CSG trees by z-buffer CSG of their tessellated leaves (depth peeling with a parity count)",
        draws: DRAWS,
        runs: Runs::Device,
    },
    make: |_| Ok(Box::new(Zcsg::default())),
};

const DRAWS: Draws = Draws {
    lines: Lines::None,
    polygons: false,
    meshes: true,
    msaa: false,
    rays: false,
    circles: false,
};

/// Fragments a pixel's list holds (`MAX_LAYERS` in `zcsg_resolve.comp`).
pub const MAX_LAYERS: u32 = 32;
/// Leaves over all the trees of one frame (a 64-bit inside mask).
pub const MAX_LEAVES: usize = 64;
/// Trees in one frame (a 32-bit result mask).
pub const MAX_TREES: usize = 32;
/// Fragments are one layer when their window depths differ by at most the
/// sum of their snapping tolerances (`zcsg.frag`: twice what moving the
/// vertices by 1/512 px can do to the depth plane), and at least by this
/// fraction of the nearer depth (a face seen head on has no gradient).
pub const EPSILON: f32 = 1.0 / 1048576.0;

/// Fragment tag bits (`zcsg.glsl`).
const TAG_BACK: u32 = 0x40;
const TAG_PLAIN: u32 = 0x80;
const TAG_TREE_SHIFT: u32 = 8;
/// `DepthImage::object` where a plain object or nothing is seen.
pub const PLAIN: u32 = 0xffff_fffe;
pub const NONE: u32 = u32::MAX;

/// Bytes of one stored fragment (`Fragment` in `zcsg.glsl`).
const FRAGMENT_BYTES: u64 = 48;

/// What a frame saw at each pixel: its depth and object.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    pub width: u32,
    pub height: u32,
    /// Window depth (reversed Z: 1 at the front clip plane, 0 at the
    /// back) of the visible surface; 0 where nothing is seen.
    pub z: Vec<f32>,
    /// The scene object whose CSG surface is seen, [`PLAIN`] for a plain
    /// object's triangle, [`NONE`] for nothing.
    pub object: Vec<u32>,
}

impl DepthImage {
    /// Each pixel's depth as the host ray cast's parameter (0 at the front
    /// clip plane, 1 at the back: `ray::cast::primary`), infinity where
    /// nothing is seen, by unprojecting the pixel centre at its depth.
    pub fn t(&self, scene: &Scene3D) -> Vec<f64> {
        let inverse = scene.camera.clip_from_relative().inverse();
        let vp = scene.viewport;
        let mut out = vec![f64::INFINITY; self.z.len()];
        for (i, (&z, &o)) in self.z.iter().zip(&self.object).enumerate() {
            if o == NONE {
                continue;
            }
            let (x, y) = (
                (i as u32 % self.width) as f64,
                (i as u32 / self.width) as f64,
            );
            let ndc_x = (x + 0.5 - vp.x) / vp.width * 2.0 - 1.0;
            let ndc_y = 1.0 - (y + 0.5 - vp.y) / vp.height * 2.0;
            let unproject = |z: f64| {
                let p = inverse * DVec4::new(ndc_x, ndc_y, z, 1.0);
                p.truncate() / p.w
            };
            let (near, far) = (unproject(1.0), unproject(0.0));
            let p = unproject(f64::from(z));
            let dir = far - near;
            out[i] = (p - near).dot(dir) / dir.length_squared();
        }
        out
    }
}

/// Where a probed strategy leaves each frame's [`DepthImage`].
#[derive(Clone, Default)]
pub struct DepthProbe(Arc<Mutex<Option<DepthImage>>>);

impl DepthProbe {
    /// The last frame's depth image, taken (None before a frame, or after
    /// a frame it refused).
    pub fn take(&self) -> Option<DepthImage> {
        self.0.lock().ok().and_then(|mut d| d.take())
    }
}

/// A `zcsg` strategy that also reads back every frame's depth, for a
/// library user (the accuracy report) to register under `name`:
/// `renderer.register(info, strategy)`, render, then `probe.take()`.
pub fn probed(name: &'static str) -> (StrategyInfo, Box<dyn RasterStrategy>, DepthProbe) {
    let probe = DepthProbe::default();
    let strategy = Zcsg {
        probe: Some(probe.clone()),
        ..Zcsg::default()
    };
    let info = StrategyInfo {
        name,
        ..REGISTRATION.info
    };
    (info, Box::new(strategy), probe)
}

/// Push constants of `zcsg.vert`/`zcsg.frag`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct DrawPush {
    center_fixed: [f32; 2],
    inv_half_fixed: f32,
    width: u32,
    layers: u32,
}

/// Push constants of `zcsg_resolve.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ResolvePush {
    width: u32,
    height: u32,
    layers: u32,
    trees: u32,
    epsilon: f32,
    write_ids: u32,
}

/// Fragment-stage buffer reads and writes.
const FRAGMENT_RW_BUFFER: Access = Access {
    stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};

#[derive(Default)]
struct Zcsg {
    mesh: GraphicsMesh,
    draw: Option<Pipeline>,
    resolve: HashMap<Effects, Pipeline>,
    inputs: Option<[Resident; 5]>,
    /// Per pixel: fragment count, fragments, plain nearest depth.
    lists: Option<[Scratch; 3]>,
    /// Host-visible: per-pixel depth and object; the largest count.
    readback: Option<[Buffer; 2]>,
    pool: FramePool,
    probe: Option<DepthProbe>,
}

/// The frame's trees: the leaves' triangles (tagged), the programs.
struct Trees {
    vertices: Vec<GpuVertex>,
    /// Per tree: (first word, words, material, scene object).
    headers: Vec<[u32; 4]>,
    words: Vec<u32>,
}

impl RasterStrategy for Zcsg {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        match job {
            Job::Mesh(m) => Ok(Drawn::Target(self.render(cx, m)?)),
            Job::Flat { .. } => Err(refuse("draws no 2D scenes")),
        }
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        let z = *self;
        z.mesh.destroy(gpu);
        for r in z.inputs.into_iter().flatten() {
            r.destroy(gpu);
        }
        for s in z.lists.into_iter().flatten() {
            s.destroy(gpu);
        }
        for b in z.readback.into_iter().flatten() {
            b.destroy(gpu);
        }
        z.pool.destroy(gpu);
        if let Some(p) = z.draw {
            p.destroy(gpu);
        }
        for (_, p) in z.resolve {
            p.destroy(gpu);
        }
    }
}

fn refuse(reason: impl Into<String>) -> GpuError {
    GpuError::Unsupported {
        strategy: NAME,
        reason: reason.into(),
    }
}

fn is_tree(o: &Object) -> bool {
    matches!(
        o.exact.as_ref().map(|e| e.tessellation),
        Some(Tessellation::Voxels(_))
    )
}

/// `triangles` with every triangle of a CSG object collapsed onto its
/// first vertex (the pipeline draws nothing for it), so ids still index
/// the job's triangles; also the plain triangles. Errors when the job's
/// triangles are not the stage's per-object output in object order.
fn mask_trees(
    scene: &Scene3D,
    triangles: &[ScreenTriangle],
) -> GpuResult<(Vec<ScreenTriangle>, Vec<ScreenTriangle>)> {
    let mut one = Scene3D {
        objects: Vec::new(),
        ..scene.clone()
    };
    let mut masked = triangles.to_vec();
    let mut plain = Vec::new();
    let mut at = 0;
    for o in &scene.objects {
        one.objects = vec![o.clone()];
        let n = stage::run(&one).triangles.len();
        let Some(range) = masked.get_mut(at..at + n) else {
            return Err(refuse(
                "the job's triangles are not the geometry stage's output in object order",
            ));
        };
        if is_tree(o) {
            for t in range {
                t.v = [t.v[0]; 3];
            }
        } else {
            plain.extend_from_slice(range);
        }
        at += n;
    }
    if at != triangles.len() {
        return Err(refuse(
            "the job's triangles are not the geometry stage's output in object order",
        ));
    }
    Ok((masked, plain))
}

/// A leaf's surface: a primitive, tessellated at the tree's `segments`, or
/// a closed mesh, drawn by its own triangles.
enum Leaf {
    Primitive(Primitive),
    Mesh(Arc<MeshLeaf>),
}

/// Appends `c`'s post-order program and its leaves (placed by `m`).
fn walk(c: &Csg, m: DMat4, base: u32, words: &mut Vec<u32>, leaves: &mut Vec<(Leaf, DMat4, u32)>) {
    match c {
        Csg::Leaf { primitive, id } => {
            words.push(base + id);
            leaves.push((Leaf::Primitive(*primitive), m, base + id));
        }
        Csg::Mesh { mesh, id } => {
            words.push(base + id);
            leaves.push((Leaf::Mesh(mesh.clone()), m, base + id));
        }
        Csg::Node { op, left, right } => {
            walk(left, m, base, words, leaves);
            walk(right, m, base, words, leaves);
            let code = match op {
                Op::Union => 1,
                Op::Intersection => 2,
                Op::Difference => 3,
            };
            words.push(code << 16);
        }
        Csg::Transform(p) => walk(&p.child, m * p.matrix, base, words, leaves),
    }
}

/// Tessellates every tree's leaves and runs them through the geometry
/// stage, front faces and back faces apart, into tagged vertices.
fn trees(scene: &Scene3D) -> GpuResult<Trees> {
    let mut out = Trees {
        vertices: Vec::new(),
        headers: Vec::new(),
        words: Vec::new(),
    };
    let mut side = Scene3D {
        objects: Vec::new(),
        culling: Culling::Screen,
        // Per-vertex positions and normals (a flat scene would carry
        // centroids); the resolve pass lights per pixel anyway.
        shading: ShadingModel::Phong,
        ..scene.clone()
    };
    let mut base = 0u32;
    for (index, o) in scene.objects.iter().enumerate() {
        let Some(exact) = o.exact.as_ref().filter(|_| is_tree(o)) else {
            continue;
        };
        let slot = out.headers.len() as u32;
        if out.headers.len() == MAX_TREES {
            return Err(refuse(format!(
                "draws at most {MAX_TREES} CSG trees a frame"
            )));
        }
        let first = out.words.len() as u32;
        let mut leaves = Vec::new();
        walk(&exact.solid, o.transform, base, &mut out.words, &mut leaves);
        out.headers.push([
            first,
            out.words.len() as u32 - first,
            o.material,
            index as u32,
        ]);
        base += leaves.len() as u32;
        if base as usize > MAX_LEAVES {
            return Err(refuse(format!(
                "draws at most {MAX_LEAVES} CSG leaves a frame (object {:?} brings the count to {base})",
                o.name
            )));
        }
        for (shape, m, leaf) in leaves {
            let mesh = match shape {
                Leaf::Primitive(Primitive::HalfSpace) => {
                    return Err(refuse(format!(
                        "object {:?}: a half-space leaf has no closed surface to count parity on",
                        o.name
                    )))
                }
                Leaf::Primitive(p) => canonical_mesh(p, exact.leaf_segments)
                    .map_err(|e| refuse(format!("object {:?}: {e}", o.name)))?,
                // Closed by construction (checked at load): parity holds.
                Leaf::Mesh(mesh) => mesh.mesh.clone(),
            };
            let front = place(mesh, &m);
            // The back faces: turned round, normals too, so the stage's
            // screen culling keeps exactly the faces turned away and each
            // carries the normal a subtracted surface shows.
            let mut back = front.clone();
            for t in &mut back.triangles {
                t.positions.swap(1, 2);
                t.normals.swap(1, 2);
            }
            for n in &mut back.normals {
                *n = -*n;
            }
            for (mesh, facing) in [(front, 0), (back, TAG_BACK)] {
                side.objects = vec![Object {
                    name: o.name.clone(),
                    mesh,
                    transform: DMat4::IDENTITY,
                    materials: Vec::new(),
                    material: o.material,
                    exact: None,
                }];
                let tag = leaf | facing | slot << TAG_TREE_SHIFT;
                for t in &stage::run(&side).triangles {
                    tagged(&mut out.vertices, t, tag);
                }
            }
        }
    }
    Ok(out)
}

/// Appends `t`'s vertices with `tag` in the normal's w.
fn tagged(out: &mut Vec<GpuVertex>, t: &ScreenTriangle, tag: u32) {
    let at = out.len();
    push_vertices(out, t);
    for v in &mut out[at..] {
        v.normal[3] = f32::from_bits(tag);
    }
}

impl Zcsg {
    fn render(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let scene = job.scene;
        let has_trees = scene.objects.iter().any(is_tree);
        if !has_trees && self.probe.is_none() {
            return self.mesh.render(cx, job);
        }
        if let Some(p) = &self.probe {
            p.0.lock().map(|mut d| *d = None).ok();
        }
        if job.device_geometry.is_some() {
            return Err(refuse("draws from the host geometry stage only"));
        }
        if has_trees && job.effects.transparency() {
            return Err(refuse(
                "draws no transparent materials in a scene with CSG trees",
            ));
        }
        if has_trees && cx.shadows.len() > crate::shadow::pack::none().len() {
            return Err(refuse("casts no shadow maps in a scene with CSG trees"));
        }
        let gpu = cx.gpu;
        let (masked, plain) = mask_trees(scene, job.triangles)?;
        let trees = trees(scene)?;
        // The plain objects as the graphics strategy draws them, kept in
        // the target for the CSG passes (no readback yet).
        let readback = cx.readback;
        cx.readback = false;
        let drawn = self.mesh.render(
            cx,
            &MeshJob {
                triangles: &masked,
                ..*job
            },
        );
        cx.readback = readback;
        let mut passes = drawn?;

        let mut vertices = Vec::with_capacity(3 * plain.len() + trees.vertices.len());
        for t in &plain {
            tagged(&mut vertices, t, TAG_PLAIN);
        }
        vertices.extend_from_slice(&trees.vertices);
        let (w, h) = (scene.width, scene.height);
        let (push, viewport) = viewport_push(
            gpu,
            w,
            h,
            vertices.iter().map(|v| [v.pos[0] as i32, v.pos[1] as i32]),
        )?;
        let words: [f32; 4] = bytemuck::cast(push);
        let draw_push = DrawPush {
            center_fixed: [words[0], words[1]],
            inv_half_fixed: words[2],
            width: w,
            layers: MAX_LAYERS,
        };
        let pixels = u64::from(w) * u64::from(h);
        let range = u64::from(gpu.info.max_storage_buffer_range);
        if pixels * u64::from(MAX_LAYERS) * FRAGMENT_BYTES > range {
            return Err(GpuError::Limit(format!(
                "zcsg: the {MAX_LAYERS}-layer fragment lists of a {w}x{h} target do not fit one storage buffer binding ({range} bytes)"
            )));
        }
        self.make_pipelines(gpu, cx.compiler, job.effects)?;
        let sb = vk::BufferUsageFlags::STORAGE_BUFFER;
        let inputs = self.inputs.get_or_insert_with(|| {
            [
                Resident::new("zcsg vertices", vk::BufferUsageFlags::VERTEX_BUFFER | sb),
                Resident::per_frame("zcsg lights", sb),
                Resident::new("zcsg materials", sb),
                Resident::new("zcsg trees", sb),
                Resident::new("zcsg programs", sb),
            ]
        });
        let [vbuf, lbuf, mbuf, tbuf, wbuf] = inputs;
        // A stand-in vertex when there is nothing to draw (a binding may
        // not be empty).
        let count = vertices.len() as u32;
        if vertices.is_empty() {
            vertices.push(GpuVertex::zeroed());
        }
        cx.hold(vbuf, bytemuck::cast_slice(&vertices))?;
        cx.hold(lbuf, &pack::lights(scene))?;
        cx.hold(mbuf, bytemuck::cast_slice(&pack::materials(scene)))?;
        let mut headers = trees.headers.clone();
        if headers.is_empty() {
            headers.push([0; 4]);
        }
        let mut programs = trees.words.clone();
        programs.push(0);
        cx.hold(tbuf, bytemuck::cast_slice(&headers))?;
        cx.hold(wbuf, bytemuck::cast_slice(&programs))?;
        let filled = sb | vk::BufferUsageFlags::TRANSFER_DST;
        let lists = self.lists.get_or_insert_with(|| {
            [
                Scratch::new("zcsg counts", filled),
                Scratch::new("zcsg fragments", filled),
                Scratch::new("zcsg plain depth", filled),
            ]
        });
        for (s, bytes) in lists
            .iter_mut()
            .zip([4, u64::from(MAX_LAYERS) * FRAGMENT_BYTES, 4])
        {
            s.ensure(gpu, pixels * bytes)?;
        }
        if self
            .readback
            .as_ref()
            .is_none_or(|[d, _]| d.size < pixels * 8)
        {
            for b in self.readback.take().into_iter().flatten() {
                b.destroy(gpu);
            }
            let depth = Buffer::new(
                gpu,
                "zcsg depth readback",
                pixels * 8,
                sb,
                MemoryLocation::GpuToCpu,
            )?;
            let most = match Buffer::new(gpu, "zcsg layer count", 4, sb, MemoryLocation::GpuToCpu) {
                Ok(b) => b,
                Err(e) => {
                    depth.destroy(gpu);
                    return Err(e);
                }
            };
            self.readback = Some([depth, most]);
        }
        let [depth_out, most] = self.readback.as_mut().expect("made above");
        most.mapped_mut()[..4].fill(0);
        let [counts, fragments, plain_depth] = lists.each_ref().map(Scratch::buffer);
        let draw = self.draw.as_ref().expect("made");
        let resolve = &self.resolve[&job.effects];
        let pool = self.pool.begin(gpu, 2)?;
        let draw_set = pool.set(
            gpu,
            draw.set_layout,
            &[
                Resource::Buffer(counts),
                Resource::Buffer(fragments),
                Resource::Buffer(plain_depth),
            ],
        )?;
        let resolve_set = pool.set(
            gpu,
            resolve.set_layout,
            &[
                Resource::Buffer(lbuf.buffer()),
                Resource::Buffer(mbuf.buffer()),
                Resource::Buffer(counts),
                Resource::Buffer(fragments),
                Resource::Buffer(plain_depth),
                Resource::Buffer(tbuf.buffer()),
                Resource::Buffer(wbuf.buffer()),
                Resource::Buffer(depth_out),
                Resource::Buffer(most),
                Resource::StorageImage(cx.target.color.view),
                Resource::StorageImage(cx.target.ids.view),
            ],
        )?;
        let resolve_push = ResolvePush {
            width: w,
            height: h,
            layers: MAX_LAYERS,
            trees: trees.headers.len() as u32,
            epsilon: EPSILON,
            write_ids: u32::from(job.ids),
        };
        let vertex_buffer = vbuf.buffer().raw;
        let target = cx.target;
        let ids = job.ids;
        cx.timer.ensure_capacity(gpu, 3)?;
        cx.submit(|cmd, timer| {
            let d = &gpu.device;
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            // SAFETY: recording state; transfer destinations, not in use.
            unsafe {
                d.cmd_fill_buffer(cmd, counts.raw, 0, vk::WHOLE_SIZE, 0);
                d.cmd_fill_buffer(cmd, plain_depth.raw, 0, vk::WHOLE_SIZE, 0);
            }
            barrier(
                d,
                cmd,
                &[memory_barrier(
                    Access::TRANSFER_WRITE_BUFFER,
                    FRAGMENT_RW_BUFFER,
                )],
                &[],
            );
            let area = vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: vk::Extent2D {
                    width: w,
                    height: h,
                },
            };
            let info = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1);
            let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
            // SAFETY: recording state; rendering without attachments (the
            // fragment shader writes the lists); the draw reads exactly
            // the bound vertex buffer's `count` vertices.
            unsafe {
                d.cmd_begin_rendering(cmd, &info);
                d.cmd_set_viewport(cmd, 0, &[viewport]);
                d.cmd_set_scissor(cmd, 0, &[area]);
                draw.bind(gpu, cmd, Some(draw_set));
                draw.push(gpu, cmd, stages, &draw_push);
                d.cmd_bind_vertex_buffers(cmd, 0, &[vertex_buffer], &[0]);
                if count > 0 {
                    d.cmd_draw(cmd, count, 1, 0, 0);
                }
                d.cmd_end_rendering(cmd);
            }
            timer.mark(gpu, cmd, "csg fragments")?;
            let color = vk::ImageAspectFlags::COLOR;
            barrier(
                d,
                cmd,
                &[memory_barrier(
                    FRAGMENT_RW_BUFFER,
                    Access::COMPUTE_RW_BUFFER,
                )],
                &[
                    image_barrier(
                        target.color.raw,
                        color,
                        Access::COLOR_ATTACHMENT,
                        Access::COMPUTE_RW,
                    ),
                    image_barrier(
                        target.ids.raw,
                        color,
                        Access::COLOR_ATTACHMENT,
                        Access::COMPUTE_RW,
                    ),
                ],
            );
            resolve.bind(gpu, cmd, Some(resolve_set));
            resolve.push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &resolve_push);
            // SAFETY: recording state; bound compute pipeline and set.
            unsafe { d.cmd_dispatch(cmd, w.div_ceil(8), h.div_ceil(8), 1) };
            barrier(
                d,
                cmd,
                &[memory_barrier(Access::COMPUTE_RW_BUFFER, Access::HOST_READ)],
                &[],
            );
            timer.mark(gpu, cmd, "csg resolve")?;
            Ok(TargetUse {
                color: Access::COMPUTE_RW,
                ids: ids.then_some(Access::COMPUTE_RW),
            })
        })?;
        let [depth_out, most] = self.readback.as_ref().expect("made above");
        let most = u32::from_le_bytes(most.mapped()[..4].try_into().expect("4 bytes"));
        if most > MAX_LAYERS {
            return Err(refuse(format!(
                "a pixel has {most} CSG leaf fragments, more than the {MAX_LAYERS} layers a list holds"
            )));
        }
        if let Some(p) = &self.probe {
            let words: &[u32] = bytemuck::cast_slice(&depth_out.mapped()[..(pixels * 8) as usize]);
            let image = DepthImage {
                width: w,
                height: h,
                z: words
                    .iter()
                    .step_by(2)
                    .map(|&b| f32::from_bits(b))
                    .collect(),
                object: words.iter().skip(1).step_by(2).copied().collect(),
            };
            p.0.lock().map(|mut d| *d = Some(image)).ok();
        }
        passes.extend(cx.timer.passes(gpu)?);
        Ok(passes)
    }

    fn make_pipelines(
        &mut self,
        gpu: &Gpu,
        compiler: &mut crate::gpu::shader::ShaderCompiler,
        effects: Effects,
    ) -> GpuResult<()> {
        if self.draw.is_none() {
            self.draw = Some(draw_pipeline(gpu, compiler)?);
        }
        if let std::collections::hash_map::Entry::Vacant(slot) = self.resolve.entry(effects) {
            let code = effects.spirv(compiler, "zcsg_resolve.comp")?;
            let sb = vk::DescriptorType::STORAGE_BUFFER;
            let image = vk::DescriptorType::STORAGE_IMAGE;
            slot.insert(pipeline::compute(
                gpu,
                &code,
                &[sb, sb, sb, sb, sb, sb, sb, sb, sb, image, image],
                std::mem::size_of::<ResolvePush>() as u32,
            )?);
        }
        Ok(())
    }
}

/// The fragment pass: every triangle, no depth test, no attachments;
/// `zcsg.frag` appends to the lists.
fn draw_pipeline(
    gpu: &Gpu,
    compiler: &mut crate::gpu::shader::ShaderCompiler,
) -> GpuResult<Pipeline> {
    if !gpu.info.fragment_stores_and_atomics {
        return Err(GpuError::MissingFeature {
            device: gpu.info.name.clone(),
            what: "fragmentStoresAndAtomics, which z-buffer CSG's fragment lists use".into(),
        });
    }
    let vert = compiler.compile("zcsg.vert", &[])?.to_vec();
    let frag = compiler.compile("zcsg.frag", &[])?.to_vec();
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    let (set_layout, layout) = pipeline::layout(
        gpu,
        &[sb, sb, sb],
        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        std::mem::size_of::<DrawPush>() as u32,
    )?;
    match build(gpu, layout, &vert, &frag) {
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
    let attributes: Vec<vk::VertexInputAttributeDescription> = (0..3)
        .map(|k| vk::VertexInputAttributeDescription {
            location: k,
            binding: 0,
            format: vk::Format::R32G32B32A32_SFLOAT,
            offset: 16 * k,
        })
        .collect();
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
    let blend = vk::PipelineColorBlendStateCreateInfo::default();
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let mut rendering = vk::PipelineRenderingCreateInfo::default();
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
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
