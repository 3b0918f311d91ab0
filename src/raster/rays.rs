//! The ray caster (`rays`): one primary ray per pixel centre, on the GPU,
//! in f64, against every object's triangles (the watertight test of Woop,
//! Benthin & Wald) and exact solids (primitives and CSG trees by Roth's
//! classification of interval lists), lit by the shared lighting include.
//!
//! It is the device twin of the host oracle `ray::render` (same rays, same
//! tests, same tie rule) rather than another rasterizer: it ignores the
//! geometry stage's screen triangles and reads the scene itself, so exact
//! shapes are drawn exactly while the rasterizers draw their tessellation.
//! Its visibility therefore agrees with the rasterizers' only away from
//! edges (they snap vertices to 1/256 px, rays do not), and it writes no
//! visible-triangle ids.
//!
//! Pass 1 (`ray_cast.comp`) runs once per chunk of items, keeping each
//! pixel's nearest hit (ties by scene order); chunks are sized by a
//! loop-cost model so no invocation reaches lavapipe's loop limit
//! (`LOOP_BUDGET`), and hold either solids or mesh triangles (under a SAH
//! hierarchy of boxes), each kind walked by its own loop. Pass 2
//! (`ray_shade.comp`) finds each pixel's winning item again for its normal
//! and lights it. The scene's buffers stay resident while it is unchanged.
//!
//! Shadow rays, on demand: a scene with a shadowing light runs
//! `ray_shadow.comp` between the two (chunked like the cast), which casts
//! from each hit toward every shadowing light and marks the blocked ones in
//! a per-pixel mask the shade variant reads (`ray::trace::Tracer::lit` is
//! its host twin).
//!
//! Mirrors and refraction, on demand: a scene whose materials have Kr or
//! eta runs waves of the three passes instead (`ray_trace.glsl`): each
//! pixel keeps a stack of pending legs; a wave casts every pixel's top leg
//! (`RAY_TRACE` variants of the cast and shadow passes), then
//! `ray_bounce.comp` adds the leg's weighted light and pushes the legs its
//! hit spawns, as `ray::trace::Tracer::shade` does. The number of waves is
//! the most legs one pixel can follow (see [`waves`]).

use std::collections::HashMap;

use ash::vk;
use glam::{DMat3, DMat4, DVec3};

use super::compute::{merge_by_pass, slice_rows};
use super::strategy::{
    Context, Drawn, Draws, Job, Lines, MeshJob, RasterStrategy, Registration, Runs, StrategyInfo,
    TargetUse,
};
use super::PassTime;
use crate::constants::*;
use crate::gpu::descriptors::{FramePool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::shader::spirv;
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::ray::box_corners;
use crate::ray::csg::{Csg, Op};
use crate::ray::mesh_leaf::MeshLeaf;
use crate::ray::shape::Primitive;
use crate::ray::world::{placed_triangles, Placed};
use crate::scene::space::Scene3D;
use crate::shade::{pack, Effects};

pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "rays",
        about: "compute ray casting in f64: one primary ray per pixel against triangles (watertight) and exact solids (CSG by interval classification); exact shapes drawn exactly; shadow rays, mirrors and refraction traced by waves of secondary rays",
        draws: Draws {
            lines: Lines::None,
            polygons: false,
            meshes: false,
            msaa: false,
            rays: true,
            circles: false,
        },
        runs: Runs::Device,
    },
    make: |gpu| Ok(Box::new(Rays::new(gpu)?)),
};

/// Loop iterations the cost model charges (see `ray_solids.glsl`): a
/// triangle, a non-torus leaf, a torus (three levels of root isolation with
/// bisections capped at 200 steps), one CSG operation, a solid's fixed part.
const COST_TRIANGLE: u64 = 4;
const COST_LEAF: u64 = 24;
const COST_TORUS: u64 = 2400;
const COST_OP: u64 = 96;
const COST_SOLID: u64 = 8;
const COST_BOX: u64 = 6;

/// `ray_scene.glsl`'s `RayTriangle`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuRayTriangle {
    v: [[f64; 4]; 3],
    /// In f64, as the host's, so secondary rays leave in its directions.
    n: [[f64; 4]; 3],
    face: [f64; 4],
}

/// Bytes of `ray_scene.glsl`'s `RayState` (t, item, a word, the face
/// normal in f64), one per pixel of a slice.
pub const RAY_STATE_BYTES: u64 = 40;

/// `ray_scene.glsl`'s `RayLeaf`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuRayLeaf {
    inverse: [[f64; 4]; 4],
    params: [f64; 4],
    normal: [[f64; 4]; 3],
}

/// `ray_scene.glsl`'s `RayParams`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuRayParams {
    clip_to_relative: [[f64; 4]; 4],
    viewport: [f64; 4],
}

/// `ray_scene.glsl`'s `RayPush` with RAY_TRACE: the wave, the legs a pixel
/// may hold, the scene's bounces.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct TracePush {
    base: RayPush,
    wave: u32,
    legs: u32,
    depth: u32,
    pad: u32,
}

/// Bytes of `ray_trace.glsl`'s `RayLeg` and `RayTracePixel` (std430, padded
/// to their 32-byte alignment).
pub const RAY_LEG_BYTES: u64 = 192;
const RAY_TRACE_PIXEL_BYTES: u64 = 64;

/// `ray_trace.glsl`'s `RAY_MEDIA`, the media a leg can be inside: a leg
/// crosses at most one surface per bounce, so the deepest scene fits and no
/// scene is refused for its nesting.
const RAY_MEDIA: u32 = 8;
const _: () = assert!(crate::ray::trace::MAX_DEPTH <= RAY_MEDIA);

/// How many waves of secondary rays `scene` needs: the most legs one pixel
/// can follow. Each hit above the scene's depth spawns a mirror leg (Kr >
/// 0) and a transmitted leg (eta), so a tree of 2^(depth+1) - 1 legs when
/// some material has both, else a chain of depth + 1.
pub fn waves(scene: &Scene3D) -> u32 {
    let d = scene.ray_depth;
    let both = scene
        .objects
        .iter()
        .flat_map(|o| o.materials.iter().copied().chain([o.material]))
        .map(|m| &scene.materials[m as usize])
        .any(|m| m.kr > 0.0 && m.refraction.is_some());
    if both {
        (1u32 << (d + 1)) - 1
    } else {
        d + 1
    }
}

/// `ray_bounce.comp`'s `Optics`, per material in f64: Kr, Kt, eta, and 1
/// if it refracts.
fn optics(scene: &Scene3D) -> Vec<[f64; 4]> {
    scene
        .materials
        .iter()
        .map(|m| match m.refraction {
            Some(r) => [m.kr, r.kt, r.eta, 1.0],
            None => [m.kr, 0.0, 1.0, 0.0],
        })
        .collect()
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

/// A scene packed for the ray caster.
#[derive(Default)]
pub struct Packed {
    /// (RAY_ITEM_*, index, object, material), in scene order.
    pub items: Vec<[u32; 4]>,
    pub triangles: Vec<GpuRayTriangle>,
    /// (first program node, node count, 0, 0).
    pub solids: Vec<[u32; 4]>,
    pub program: Vec<[u32; 4]>,
    pub leaves: Vec<GpuRayLeaf>,
    /// Two (lo, hi) per box, padded outward.
    pub boxes: Vec<[f64; 4]>,
    /// Loop cost of each item.
    pub costs: Vec<u64>,
}

fn v4(v: DVec3, w: f64) -> [f64; 4] {
    [v.x, v.y, v.z, w]
}

impl From<&Placed> for GpuRayTriangle {
    fn from(t: &Placed) -> GpuRayTriangle {
        GpuRayTriangle {
            v: t.v.map(|x| v4(x, 0.0)),
            n: t.n.map(|n| v4(n, 0.0)),
            face: v4(t.face, 0.0),
        }
    }
}

/// What one CSG program costs a ray as it is flattened: loop steps, and the
/// operand lists on the stack now and at most.
#[derive(Default)]
struct Tally {
    cost: u64,
    depth: usize,
    max_depth: usize,
}

impl Tally {
    /// A leaf pushes one operand list.
    fn leaf(&mut self, cost: u64) {
        self.cost += cost;
        self.depth += 1;
        self.max_depth = self.max_depth.max(self.depth);
    }
}

impl Packed {
    /// Appends a box around `points` bounding the next `skip` items; its
    /// faces are moved out by a relative 1e-9 so rounding in the ray's box
    /// test never loses a hit on a face.
    fn bound(&mut self, points: impl Iterator<Item = DVec3>, object: u32, skip: usize) -> bool {
        let (lo, hi) = points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(p), b.max(p))
        });
        if !(lo.is_finite() && hi.is_finite()) {
            return false;
        }
        let pad = 1e-9 * ((hi - lo).max_element() + lo.abs().max(hi.abs()).max_element()) + 1e-300;
        self.items.push([
            RAY_ITEM_BOUNDS,
            (self.boxes.len() / 2) as u32,
            object,
            skip as u32,
        ]);
        self.boxes.push(v4(lo - DVec3::splat(pad), 0.0));
        self.boxes.push(v4(hi + DVec3::splat(pad), 0.0));
        self.costs.push(COST_BOX);
        true
    }
}

/// Packs every object of `scene`, camera-relative: triangles for meshes
/// (under a hierarchy of boxes, see `bound_tree`, so
/// a ray that misses a box skips what it holds), a post-order CSG program
/// for exact solids (under their box when bounded). Fails, naming the
/// object, for a tree the shader's fixed lists could not hold.
pub fn pack(scene: &Scene3D) -> GpuResult<Packed> {
    let mut p = Packed::default();
    for (k, object) in scene.objects.iter().enumerate() {
        let m = scene.camera.relative_from(&object.transform);
        if let Some(exact) = &object.exact {
            let (lo, hi) = exact.solid.bounds();
            if lo.is_finite() && hi.is_finite() {
                let corners = box_corners(lo, hi).map(|c| m.transform_point3(c));
                p.bound(corners, k as u32, 1);
            }
            let first = p.program.len() as u32;
            let mut tally = Tally {
                cost: COST_SOLID,
                ..Tally::default()
            };
            let spans = flatten(&exact.solid, m, &mut p, &mut tally);
            let refuse = |why: String| GpuError::Unsupported {
                strategy: "rays",
                reason: format!("object `{}`: {why}", object.name),
            };
            if spans > RAY_SPANS as usize {
                return Err(refuse(format!(
                    "its CSG tree may cut a ray into {spans} intervals; the ray caster keeps {RAY_SPANS} per operand"
                )));
            }
            if tally.max_depth > RAY_STACK as usize {
                return Err(refuse(format!(
                    "its CSG tree needs {} operand lists at once; the ray caster keeps {RAY_STACK}",
                    tally.max_depth
                )));
            }
            if tally.cost > LOOP_BUDGET / 2 {
                return Err(refuse(format!(
                    "one ray through its CSG tree may take {} loop steps, past the budget of {}",
                    tally.cost,
                    LOOP_BUDGET / 2
                )));
            }
            p.items.push([
                RAY_ITEM_SOLID,
                p.solids.len() as u32,
                k as u32,
                object.material,
            ]);
            p.solids.push([first, p.program.len() as u32 - first, 0, 0]);
            p.costs.push(tally.cost);
            continue;
        }
        let placed: Vec<_> = placed_triangles(scene, object).collect();
        bound_tree(&mut p, &placed, k as u32);
    }
    Ok(p)
}

/// Appends `tris` to the triangle buffer in mesh order (the order ties are
/// broken by, as on the host) and their items under a bounding volume
/// hierarchy: one box around them all, split by binned SAH on centroids
/// into up to RAY_FANOUT children until a node holds at most RAY_GROUP
/// triangles, so a ray tests a few boxes per level and skips whole
/// subtrees it misses. Spatial splits rather than runs of mesh order: a
/// mesh's order need not keep neighbours together.
fn bound_tree(p: &mut Packed, tris: &[Placed], object: u32) {
    let base = p.triangles.len() as u32;
    for t in tris {
        p.triangles.push(GpuRayTriangle::from(t));
    }
    let centroids: Vec<DVec3> = tris
        .iter()
        .map(|t| (t.v[0] + t.v[1] + t.v[2]) / 3.0)
        .collect();
    let mut order: Vec<u32> = (0..tris.len() as u32).collect();
    let tree = Tree {
        tris,
        centroids: &centroids,
        base,
        object,
    };
    tree.emit(p, &mut order);
}

/// One object's triangles while its hierarchy is built.
struct Tree<'a> {
    tris: &'a [Placed],
    centroids: &'a [DVec3],
    /// Where the object's triangles start in the triangle buffer.
    base: u32,
    object: u32,
}

impl Tree<'_> {
    /// Appends the node holding `idx` (indices into `tris`) and its subtree.
    fn emit(&self, p: &mut Packed, idx: &mut [u32]) {
        let at = p.items.len();
        let boxed = p.bound(
            idx.iter().flat_map(|&i| self.tris[i as usize].v),
            self.object,
            0,
        );
        if idx.len() <= RAY_GROUP {
            idx.sort_unstable();
            for &i in idx.iter() {
                p.items.push([
                    RAY_ITEM_TRIANGLE,
                    self.base + i,
                    self.object,
                    self.tris[i as usize].material,
                ]);
                p.costs.push(COST_TRIANGLE);
            }
        } else {
            // Split the largest part in two until there are RAY_FANOUT.
            let mut parts = vec![(0, idx.len())];
            while parts.len() < RAY_FANOUT {
                let (k, &(a, b)) = parts
                    .iter()
                    .enumerate()
                    .max_by_key(|(_, (a, b))| b - a)
                    .expect("one part");
                if b - a <= RAY_GROUP {
                    break;
                }
                let mid = a + self.split(&mut idx[a..b]);
                parts[k] = (a, mid);
                parts.insert(k + 1, (mid, b));
            }
            for (a, b) in parts {
                self.emit(p, &mut idx[a..b]);
            }
        }
        if boxed {
            p.items[at][3] = (p.items.len() - at - 1) as u32;
        }
    }

    /// Reorders `idx` into two non-empty parts and returns the first's
    /// length: the binned surface-area heuristic on the longest axis of the
    /// centroids' box, or halves where every centroid is the same point.
    fn split(&self, idx: &mut [u32]) -> usize {
        const BINS: usize = 16;
        let c = |i: u32| self.centroids[i as usize];
        let (lo, hi) = idx
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &i| {
                (a.min(c(i)), b.max(c(i)))
            });
        let extent = hi - lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        if !(extent[axis] > 0.0 && extent[axis].is_finite()) {
            return idx.len() / 2;
        }
        let bin = |i: u32| {
            let f = (c(i)[axis] - lo[axis]) / extent[axis] * BINS as f64;
            (f as usize).min(BINS - 1)
        };
        let mut count = [0usize; BINS];
        let mut boxes = [(DVec3::INFINITY, DVec3::NEG_INFINITY); BINS];
        for &i in idx.iter() {
            let b = bin(i);
            count[b] += 1;
            for v in self.tris[i as usize].v {
                boxes[b] = (boxes[b].0.min(v), boxes[b].1.max(v));
            }
        }
        let area = |(a, b): (DVec3, DVec3)| {
            let d = (b - a).max(DVec3::ZERO);
            d.x * d.y + d.y * d.z + d.z * d.x
        };
        let grow = |x: (DVec3, DVec3), y: (DVec3, DVec3)| (x.0.min(y.0), x.1.max(y.1));
        let mut right = [(0usize, 0.0f64); BINS];
        let (mut n, mut bx) = (0, (DVec3::INFINITY, DVec3::NEG_INFINITY));
        for k in (1..BINS).rev() {
            n += count[k];
            bx = grow(bx, boxes[k]);
            right[k] = (n, area(bx));
        }
        let (mut n, mut bx) = (0, (DVec3::INFINITY, DVec3::NEG_INFINITY));
        let mut best = (f64::INFINITY, 0);
        for k in 1..BINS {
            n += count[k - 1];
            bx = grow(bx, boxes[k - 1]);
            let (m, ra) = right[k];
            if n > 0 && m > 0 {
                let cost = n as f64 * area(bx) + m as f64 * ra;
                if cost < best.0 {
                    best = (cost, k);
                }
            }
        }
        if best.1 == 0 {
            return idx.len() / 2;
        }
        let (left, rest): (Vec<u32>, Vec<u32>) = idx.iter().partition(|&&i| bin(i) < best.1);
        let mid = left.len();
        idx[..mid].copy_from_slice(&left);
        idx[mid..].copy_from_slice(&rest);
        mid
    }
}

/// Appends `csg`'s post-order program under placement `m`; returns the
/// most intervals its result can hold along one ray, tracking the cost and
/// the operand stack's depth in `tally`.
fn flatten(csg: &Csg, m: DMat4, p: &mut Packed, tally: &mut Tally) -> usize {
    match csg {
        Csg::Leaf { primitive, .. } => {
            let inverse = m.inverse();
            let normal = DMat3::from_mat4(inverse).transpose();
            let (code, params, spans) = match *primitive {
                Primitive::Sphere => (RAY_LEAF_SPHERE, [0.0; 2], 1),
                Primitive::Box => (RAY_LEAF_BOX, [0.0; 2], 1),
                Primitive::Cylinder => (RAY_LEAF_CYLINDER, [0.0; 2], 1),
                Primitive::Cone => (RAY_LEAF_CONE, [0.0; 2], 2),
                Primitive::HalfSpace => (RAY_LEAF_HALF_SPACE, [0.0; 2], 1),
                Primitive::Torus { major, minor } => (RAY_LEAF_TORUS, [major, minor], 2),
            };
            tally.leaf(if code == RAY_LEAF_TORUS {
                COST_TORUS
            } else {
                COST_LEAF
            });
            p.program.push([code, p.leaves.len() as u32, 0, 0]);
            p.leaves.push(GpuRayLeaf {
                inverse: inverse.to_cols_array_2d(),
                params: [params[0], params[1], 0.0, 0.0],
                normal: [normal.x_axis, normal.y_axis, normal.z_axis].map(|c| v4(c, 0.0)),
            });
            spans
        }
        Csg::Mesh { mesh, .. } => flatten_mesh(mesh, m, p, tally),
        Csg::Transform(t) => flatten(&t.child, m * t.matrix, p, tally),
        Csg::Node { op, left, right } => {
            let a = flatten(left, m, p, tally);
            let b = flatten(right, m, p, tally);
            tally.cost += COST_OP;
            tally.depth -= 1;
            let code = match op {
                Op::Union => RAY_OP_UNION,
                Op::Intersection => RAY_OP_INTERSECTION,
                Op::Difference => RAY_OP_DIFFERENCE,
            };
            p.program.push([code, 0, 0, 0]);
            match op {
                Op::Union | Op::Difference => a + b,
                Op::Intersection => (a + b).saturating_sub(1),
            }
        }
    }
}

/// Appends a mesh leaf: its triangles placed by `m` (as the host's
/// `Csg::placed` places them) at the end of the triangle buffer, and a
/// program node naming their range. Returns the most spans it can give:
/// 1 for a convex mesh, else half its triangles (a line crosses each at
/// most once), which `pack` refuses past RAY_SPANS; either way the
/// crossings fit RAY_MESH_CROSSINGS.
fn flatten_mesh(mesh: &MeshLeaf, m: DMat4, p: &mut Packed, tally: &mut Tally) -> usize {
    let placed = mesh.placed(m);
    let first = p.triangles.len() as u32;
    for t in &placed.triangles {
        p.triangles.push(GpuRayTriangle::from(t));
    }
    let count = placed.triangles.len();
    tally.leaf(COST_LEAF + COST_TRIANGLE * count as u64);
    p.program.push([RAY_LEAF_MESH, first, count as u32, 0]);
    let spans = mesh.max_spans();
    if spans > 1 && count > RAY_MESH_CROSSINGS as usize {
        // More crossings than the shader keeps: over the span limit.
        return spans.max(RAY_SPANS as usize + 1);
    }
    spans
}

/// A dispatch's run of items: they are all solids (and their boxes) or all
/// mesh triangles (and theirs), so the shader walks them with a loop over
/// that kind alone. lavapipe runs every branch of a loop body for the whole
/// SIMD group, so a loop that could meet both pays for the CSG evaluator on
/// every triangle (4x slower on `teapot.toml`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub first: u32,
    pub count: u32,
    pub solids: bool,
}

impl Chunk {
    /// The push constant's `first` word: bit 0 on a slice's first dispatch,
    /// bit 1 for a run of solids (`ray_scene.glsl`'s RAY_WALK_*).
    pub fn flags(&self, initial: bool) -> u32 {
        (if initial { RAY_WALK_FIRST } else { 0 }) | (if self.solids { RAY_WALK_SOLIDS } else { 0 })
    }
}

/// The run an empty scene dispatches (to clear its states).
const NO_ITEMS: Chunk = Chunk {
    first: 0,
    count: 0,
    solids: false,
};

/// The shadow pass's chunks (at least one, so an empty scene still clears
/// the masks), none without shadows.
fn chunks_for_shadows(shadows: bool, items: &[[u32; 4]], costs: &[u64], budget: u64) -> Vec<Chunk> {
    if !shadows {
        return Vec::new();
    }
    let c = walk_chunks(items, costs, budget);
    if c.is_empty() {
        vec![NO_ITEMS]
    } else {
        c
    }
}

/// Whether each item is a solid or a solid's box (a box belongs to what
/// follows it).
fn solid_items(items: &[[u32; 4]]) -> Vec<bool> {
    let mut out = vec![false; items.len()];
    for i in (0..items.len()).rev() {
        out[i] = match items[i][0] {
            RAY_ITEM_SOLID => true,
            RAY_ITEM_BOUNDS => out.get(i + 1).copied().unwrap_or(false),
            _ => false,
        };
    }
    out
}

/// [`chunks`], also cut where the items change between solids and mesh
/// triangles (never inside an object: a box bounds one object's items).
pub fn walk_chunks(items: &[[u32; 4]], costs: &[u64], budget: u64) -> Vec<Chunk> {
    let solid = solid_items(items);
    let mut out = Vec::new();
    let mut start = 0;
    while start < items.len() {
        let end = (start..items.len())
            .find(|&i| solid[i] != solid[start])
            .unwrap_or(items.len());
        out.extend(
            chunks(&costs[start..end], budget)
                .into_iter()
                .map(|(first, count)| Chunk {
                    first: first + start as u32,
                    count,
                    solids: solid[start],
                }),
        );
        start = end;
    }
    out
}

/// Consecutive item ranges whose loop cost stays within the budget.
pub fn chunks(costs: &[u64], budget: u64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let (mut first, mut sum) = (0usize, 0u64);
    for (i, &c) in costs.iter().enumerate() {
        if sum + c > budget && i > first {
            out.push((first as u32, (i - first) as u32));
            first = i;
            sum = 0;
        }
        sum += c;
    }
    if first < costs.len() {
        out.push((first as u32, (costs.len() - first) as u32));
    }
    out
}

struct Rays {
    cast: Option<Pipeline>,
    /// Shadow rays (`ray_shadow.comp`), for scenes with shadowing lights.
    shadow: Option<Pipeline>,
    /// By variant, and whether it reads the shadow masks.
    shades: HashMap<(Effects, bool), Pipeline>,
    /// Secondary rays: the cast and shadow passes casting each pixel's
    /// current leg (compiled on first use), and `ray_bounce.comp` by variant
    /// and shadows.
    trace_cast: Option<Pipeline>,
    trace_shadow: Option<Pipeline>,
    bounces: HashMap<(Effects, bool), Pipeline>,
    /// Per pixel: the light so far and the pending legs (`ray_trace.glsl`).
    trace_pixels: Scratch,
    legs: Scratch,
    /// Params (per frame: the camera), lights (per frame), materials, items,
    /// triangles, solids, program, leaves, boxes, shadow lights (per frame),
    /// optics.
    resident: Vec<Resident>,
    states: Scratch,
    /// Per pixel, bit i: light i's shadow ray was blocked.
    masks: Scratch,
    pool: FramePool,
}

/// Most lights a scene with shadow rays may have (one mask bit each).
const MAX_SHADOW_LIGHTS: usize = 32;

/// `ray_shadow.comp`'s `ShadowLights`: per light the way to it, in f64
/// (directional: the unit direction toward it, w = 1; point and spot: the
/// camera-relative position, w = 2; w = 0: it casts no shadows).
fn shadow_lights(scene: &Scene3D) -> Vec<[f64; 4]> {
    use crate::scene::space::LightKind;
    scene
        .lights
        .iter()
        .map(|l| match (l.shadow.is_some(), &l.kind) {
            (false, _) => [0.0; 4],
            (true, LightKind::Directional { direction }) => v4(-*direction, 1.0),
            (true, LightKind::Point { position } | LightKind::Spot { position, .. }) => {
                v4(*position - scene.camera.origin, 2.0)
            }
        })
        .collect()
}

const SHADE_BINDINGS: usize = 11;

/// A lighting pass (`ray_shade.comp`, `ray_bounce.comp`) in the job's
/// shader variant, reading the shadow masks where `shadows`: storage
/// buffers but for the target image at `SHADE_BINDINGS - 1`.
fn lighting_pipeline(
    cx: &mut Context,
    job: &MeshJob,
    name: &str,
    shadows: bool,
    bindings: usize,
    push: u32,
) -> GpuResult<Pipeline> {
    let extra: &[(&str, Option<&str>)] = if shadows {
        &[("RAY_SHADOWS", None)]
    } else {
        &[]
    };
    let code = job.effects.spirv_with(cx.compiler, name, extra)?;
    let mut kinds = vec![vk::DescriptorType::STORAGE_BUFFER; bindings];
    kinds[SHADE_BINDINGS - 1] = vk::DescriptorType::STORAGE_IMAGE;
    pipeline::compute(cx.gpu, &code, &kinds, push)
}

impl Rays {
    fn new(gpu: &Gpu) -> GpuResult<Rays> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<RayPush>() as u32;
        let (cast, shadow) = if gpu.info.shader_float64 {
            let cast = pipeline::compute(gpu, &spirv("ray_cast.comp")?, &[sb; 8], push)?;
            let shadow = pipeline::compute(gpu, &spirv("ray_shadow.comp")?, &[sb; 10], push);
            match shadow {
                Ok(s) => (Some(cast), Some(s)),
                Err(e) => {
                    cast.destroy(gpu);
                    return Err(e);
                }
            }
        } else {
            (None, None)
        };
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let resident = vec![
            Resident::per_frame("ray params", usage),
            Resident::per_frame("ray lights", usage),
            Resident::new("ray materials", usage),
            Resident::new("ray items", usage),
            Resident::new("ray triangles", usage),
            Resident::new("ray solids", usage),
            Resident::new("ray program", usage),
            Resident::new("ray leaves", usage),
            Resident::new("ray boxes", usage),
            Resident::per_frame("ray shadow lights", usage),
            Resident::new("ray optics", usage),
        ];
        Ok(Rays {
            cast,
            shadow,
            shades: HashMap::new(),
            trace_cast: None,
            trace_shadow: None,
            bounces: HashMap::new(),
            trace_pixels: Scratch::new("ray trace pixels", usage),
            legs: Scratch::new("ray legs", usage),
            resident,
            states: Scratch::new("ray pixel states", usage),
            masks: Scratch::new("ray shadow masks", usage),
            pool: FramePool::default(),
        })
    }

    fn render(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let scene = job.scene;
        if self.cast.is_none() {
            return Err(GpuError::MissingFeature {
                device: gpu.info.name.clone(),
                what: "shaderFloat64, which the ray caster (f64 throughout) needs".into(),
            });
        }
        // Effects it does not cast rays for yet: refused, not dropped.
        let wanted = Effects::of(scene);
        let missing: Vec<&str> = [
            (wanted.transparency(), "transparency"),
            (wanted.textures, "textures"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, name)| *name)
        .collect();
        if !missing.is_empty() {
            return Err(GpuError::Unsupported {
                strategy: "rays",
                reason: format!("casts no rays for {} yet", missing.join(", ")),
            });
        }
        // Shadow rays on demand: only a scene with a shadowing light runs
        // the pass and the shade variant that reads its masks.
        let shadows = wanted.shadows();
        if shadows && scene.lights.len() > MAX_SHADOW_LIGHTS {
            return Err(GpuError::Unsupported {
                strategy: "rays",
                reason: format!(
                    "casts shadow rays for at most {MAX_SHADOW_LIGHTS} lights (the scene has {})",
                    scene.lights.len()
                ),
            });
        }
        let key = (job.effects, shadows);
        if let std::collections::hash_map::Entry::Vacant(slot) = self.shades.entry(key) {
            let push = std::mem::size_of::<RayPush>() as u32;
            let bindings = SHADE_BINDINGS + usize::from(shadows);
            slot.insert(lighting_pipeline(
                cx,
                job,
                "ray_shade.comp",
                shadows,
                bindings,
                push,
            )?);
        }
        // Secondary rays on demand: only a scene with Kr or eta runs waves.
        let traced = wanted.reflection || wanted.refraction;
        if traced {
            self.ensure_trace(cx, job, shadows)?;
        }
        let (cast, shadow, shade) = if traced {
            (
                self.trace_cast.as_ref().expect("compiled"),
                self.trace_shadow.as_ref(),
                &self.bounces[&key],
            )
        } else {
            (
                self.cast.as_ref().expect("checked above"),
                self.shadow.as_ref(),
                &self.shades[&key],
            )
        };
        let waves = if traced { waves(scene) } else { 1 };
        let legs = scene.ray_depth + 1;
        let packed = pack(scene)?;
        let lit_by = shadow_lights(scene);
        let casters = lit_by.iter().filter(|l| l[3] != 0.0).count() as u64;
        let vp = scene.viewport;
        let params = GpuRayParams {
            clip_to_relative: scene
                .camera
                .clip_from_relative()
                .inverse()
                .to_cols_array_2d(),
            viewport: [vp.x, vp.y, vp.width, vp.height],
        };
        // Empty lists still bind a buffer.
        fn bytes<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
            let b = bytemuck::cast_slice(v).to_vec();
            if b.is_empty() {
                vec![0; 16]
            } else {
                b
            }
        }
        let lists = [
            bytemuck::bytes_of(&params).to_vec(),
            pack::lights(scene),
            bytes(&pack::materials(scene)),
            bytes(&packed.items),
            bytes(&packed.triangles),
            bytes(&packed.solids),
            bytes(&packed.program),
            bytes(&packed.leaves),
            bytes(&packed.boxes),
            bytes(&lit_by),
            bytes(&optics(scene)),
        ];
        for (r, b) in self.resident.iter_mut().zip(&lists) {
            cx.hold(r, b)?;
        }
        let (w, h) = (scene.width, scene.height);
        // The largest per-pixel buffer sets the slice.
        let per_pixel = if traced {
            RAY_STATE_BYTES.max(u64::from(legs) * RAY_LEG_BYTES)
        } else {
            RAY_STATE_BYTES
        };
        let rows = slice_rows(gpu, w, h, per_pixel);
        self.states
            .ensure(gpu, u64::from(rows) * u64::from(w) * RAY_STATE_BYTES)?;
        let chunks = walk_chunks(&packed.items, &packed.costs, LOOP_BUDGET - 1000);
        // Every shadow ray of a pixel walks the chunk: the budget is shared.
        let shadow_budget = (LOOP_BUDGET - 1000) / casters.max(1);
        if shadows && packed.costs.iter().any(|&c| c > shadow_budget) {
            return Err(GpuError::Unsupported {
                strategy: "rays",
                reason: format!(
                    "an item's shadow rays toward {casters} lights would pass the loop budget of {LOOP_BUDGET}"
                ),
            });
        }
        let shadow_chunks =
            chunks_for_shadows(shadows, &packed.items, &packed.costs, shadow_budget);
        if shadows || traced {
            self.masks.ensure(gpu, u64::from(rows) * u64::from(w) * 4)?;
        }
        let slice_pixels = u64::from(rows) * u64::from(w);
        if traced {
            self.trace_pixels
                .ensure(gpu, slice_pixels * RAY_TRACE_PIXEL_BYTES)?;
            self.legs
                .ensure(gpu, slice_pixels * u64::from(legs) * RAY_LEG_BYTES)?;
        }
        let trace_res = || {
            [
                Resource::Buffer(self.trace_pixels.buffer()),
                Resource::Buffer(self.legs.buffer()),
            ]
        };
        let pool = self.pool.begin(gpu, 2)?;
        let r = &self.resident;
        let scene_buffers = || r[3..9].iter().map(|x| Resource::Buffer(x.buffer()));
        let mut cast_res = vec![Resource::Buffer(r[0].buffer())];
        cast_res.extend(scene_buffers());
        cast_res.push(Resource::Buffer(self.states.buffer()));
        if traced {
            cast_res.extend(trace_res());
        }
        let cast_set = pool.set(gpu, cast.set_layout, &cast_res)?;
        let mut shade_res = vec![
            Resource::Buffer(r[1].buffer()),
            Resource::Buffer(r[2].buffer()),
            Resource::Buffer(r[0].buffer()),
        ];
        shade_res.extend(scene_buffers());
        shade_res.push(Resource::Buffer(self.states.buffer()));
        shade_res.push(Resource::StorageImage(cx.target.color.view));
        if shadows || traced {
            shade_res.push(Resource::Buffer(self.masks.buffer()));
        }
        if traced {
            shade_res.push(Resource::Buffer(r[10].buffer()));
            shade_res.extend(trace_res());
        }
        let shadow_set = match (shadow, shadows) {
            (Some(p), true) => {
                let mut res = vec![Resource::Buffer(r[0].buffer())];
                res.extend(scene_buffers());
                res.push(Resource::Buffer(self.states.buffer()));
                res.push(Resource::Buffer(r[9].buffer()));
                res.push(Resource::Buffer(self.masks.buffer()));
                if traced {
                    res.extend(trace_res());
                }
                Some((p, pool.set(gpu, p.set_layout, &res)?))
            }
            _ => None,
        };
        let shade_set = pool.set(gpu, shade.set_layout, &shade_res)?;
        let slices = h.div_ceil(rows);
        cx.timer.ensure_capacity(gpu, 2 + 3 * slices * waves)?;
        log::debug!(
            "rays: {slices} slices x {waves} waves x ({} cast + {} shadow + 1 shade) dispatches",
            chunks.len().max(1),
            shadow_chunks.len()
        );
        let target = cx.target;
        let d = &gpu.device;
        let compute = Access::COMPUTE_RW_BUFFER;
        let stage = vk::ShaderStageFlags::COMPUTE;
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
                let push = |c: Chunk, initial: bool| RayPush {
                    width: w,
                    height: h,
                    slice_row0: row0,
                    slice_rows: rows.min(h - row0),
                    item_first: c.first,
                    item_count: c.count,
                    background,
                    first: c.flags(initial),
                };
                let groups = (w.div_ceil(8), rows.min(h - row0).div_ceil(8));
                for wave in 0..waves {
                    // The trace variants take the wave after the common words.
                    let send = |p: &Pipeline, base: RayPush| {
                        if traced {
                            let full = TracePush {
                                base,
                                wave,
                                legs,
                                depth: scene.ray_depth,
                                pad: 0,
                            };
                            p.push(gpu, cmd, stage, &full);
                        } else {
                            p.push(gpu, cmd, stage, &base);
                        }
                    };
                    if wave > 0 {
                        barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                    }
                    cast.bind(gpu, cmd, Some(cast_set));
                    // An empty scene still clears the states once.
                    let runs = if chunks.is_empty() {
                        vec![NO_ITEMS]
                    } else {
                        chunks.clone()
                    };
                    for (i, &c) in runs.iter().enumerate() {
                        if i > 0 {
                            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                        }
                        send(cast, push(c, i == 0));
                        // SAFETY: recording state; bound compute pipeline and set.
                        unsafe { d.cmd_dispatch(cmd, groups.0, groups.1, 1) };
                    }
                    timer.mark(gpu, cmd, "cast")?;
                    barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                    if let Some((p, set)) = &shadow_set {
                        p.bind(gpu, cmd, Some(*set));
                        for (i, &c) in shadow_chunks.iter().enumerate() {
                            if i > 0 {
                                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                            }
                            // `background` carries the light count here.
                            let lights = RayPush {
                                background: lit_by.len() as u32,
                                ..push(c, i == 0)
                            };
                            send(p, lights);
                            // SAFETY: recording state; bound compute pipeline and set.
                            unsafe { d.cmd_dispatch(cmd, groups.0, groups.1, 1) };
                        }
                        timer.mark(gpu, cmd, "shadow rays")?;
                        barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                    }
                    shade.bind(gpu, cmd, Some(shade_set));
                    send(shade, push(NO_ITEMS, false));
                    // SAFETY: as above.
                    unsafe { d.cmd_dispatch(cmd, groups.0, groups.1, 1) };
                    timer.mark(gpu, cmd, "shade")?;
                }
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

impl Rays {
    /// Compiles the secondary-ray pipelines `job` needs, once each.
    fn ensure_trace(&mut self, cx: &mut Context, job: &MeshJob, shadows: bool) -> GpuResult<()> {
        let gpu = cx.gpu;
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<TracePush>() as u32;
        let trace: &[(&str, Option<&str>)] = &[("RAY_TRACE", None)];
        if self.trace_cast.is_none() {
            let code = cx.compiler.compile("ray_cast.comp", trace)?.to_vec();
            self.trace_cast = Some(pipeline::compute(gpu, &code, &[sb; 10], push)?);
        }
        if self.trace_shadow.is_none() {
            let code = cx.compiler.compile("ray_shadow.comp", trace)?.to_vec();
            self.trace_shadow = Some(pipeline::compute(gpu, &code, &[sb; 12], push)?);
        }
        let key = (job.effects, shadows);
        if let std::collections::hash_map::Entry::Vacant(slot) = self.bounces.entry(key) {
            // As the shade pass, then the masks (bound even without
            // shadows), the optics, the trace pixels and the legs.
            let bindings = SHADE_BINDINGS + 4;
            slot.insert(lighting_pipeline(
                cx,
                job,
                "ray_bounce.comp",
                shadows,
                bindings,
                push,
            )?);
        }
        Ok(())
    }
}

impl RasterStrategy for Rays {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        match job {
            Job::Mesh(m) => Ok(Drawn::Target(self.render(cx, m)?)),
            Job::Flat { .. } => Err(GpuError::Unsupported {
                strategy: "rays",
                reason: "casts rays through 3D scenes only".into(),
            }),
        }
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        let me = *self;
        for r in me.resident {
            r.destroy(gpu);
        }
        me.states.destroy(gpu);
        me.masks.destroy(gpu);
        if let Some(s) = me.shadow {
            s.destroy(gpu);
        }
        me.pool.destroy(gpu);
        if let Some(c) = me.cast {
            c.destroy(gpu);
        }
        for (_, s) in me.shades {
            s.destroy(gpu);
        }
        for (_, s) in me.bounces {
            s.destroy(gpu);
        }
        for p in [me.trace_cast, me.trace_shadow].into_iter().flatten() {
            p.destroy(gpu);
        }
        me.trace_pixels.destroy(gpu);
        me.legs.destroy(gpu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_stay_within_the_budget_and_cover_every_item_in_order() {
        let costs = [4, 4, 2400, 4, 30000, 30000, 4];
        let c = chunks(&costs, 30004);
        assert_eq!(c, vec![(0, 4), (4, 1), (5, 2)]);
        assert!(chunks(&[], 10).is_empty());
    }

    #[test]
    fn walk_chunks_never_mix_solids_and_triangles() {
        let (b, t, s) = (RAY_ITEM_BOUNDS, RAY_ITEM_TRIANGLE, RAY_ITEM_SOLID);
        // a mesh (box, 3 triangles), a bounded solid, an unbounded solid,
        // another mesh
        let kinds = [b, t, t, t, b, s, s, b, t];
        let items: Vec<[u32; 4]> = kinds.iter().map(|&k| [k, 0, 0, 0]).collect();
        let costs = [6, 4, 4, 4, 6, 24, 24, 6, 4];
        let c = walk_chunks(&items, &costs, 14);
        let runs: Vec<(u32, u32, bool)> = c.iter().map(|c| (c.first, c.count, c.solids)).collect();
        assert_eq!(
            runs,
            vec![
                (0, 3, false),
                (3, 1, false),
                (4, 1, true),
                (5, 1, true),
                (6, 1, true),
                (7, 2, false)
            ]
        );
        assert_eq!(c[2].flags(true), RAY_WALK_FIRST | RAY_WALK_SOLIDS);
        assert_eq!(c[0].flags(false), 0);
    }
}
