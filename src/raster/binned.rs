//! The binned strategy: a tiled edge-function rasterizer after Laine and
//! Karras, "High-Performance Software Rasterization on GPUs" (HPG 2011).
//!
//! Why tiles: the scanline strategy spends one invocation per band of a
//! primitive, which on lavapipe's two cores costs more than the primitive's
//! pixels when primitives are small. Here the work is per 8x8 tile: each
//! primitive is binned into the tiles its bounding box touches (a count
//! pass, a prefix sum and a scatter pass, all on the device, so list sizes
//! are computed and nothing overflows), then one workgroup per tile tests
//! each pixel centre against its list with integer edge functions, the
//! exact top-left rule of the other strategies (`polygon.glsl`). The fine
//! pass keeps each pixel's winner in a register (the largest scene id in
//! 2D, the nearest depth|id in 3D), so a tile's list may be in any order
//! and no per-pixel atomics are needed; only a list too long for one work
//! item (lavapipe's loop limit) is split over several, which combine
//! atomically. Lines reuse the compute strategy's line pass into the same
//! id buffer after the polygons (atomicMax of 1-based scene ids keeps
//! scene order across both), and 3D reuses its per-vertex lighting and
//! shading passes: only the visibility stage differs.
//!
//! Unlike the paper there is one binning level (tiles), not bins of 16x16
//! tiles and then tiles: a primitive's tile rectangle is split on the host
//! into items of at most BIN_ITEM_TILES tiles, which bounds every loop.
//!
//! Large targets are drawn in slices of rows (maxStorageBufferRange), many
//! primitives in batches whose lists fit one binding; every pass ends with
//! the completion sentinel, so a cut loop is an error, never an image.
//! lavapipe hands each thread one contiguous block of a dispatch's
//! workgroups, so the fine pass deals tiles round-robin (`interleave`).

use std::collections::HashMap;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute::{
    covered_columns, covered_rows, dispatch_1d, dispatch_resolve, gpu_line, merge_by_pass, pack,
    slice_rows, GpuLine, GpuPolygon, IdFrame, Push,
};
use super::compute_mesh::{make_variant, pack_rgba, LightInputs, Variant};
use super::mesh::{push_vertices, GpuVertex};
use super::peel::{transparent_split, Finder, Peel, STATE_BYTES_PER_PIXEL};
use super::strategy::{
    Context, Drawn, Draws, Job, MeshJob, RasterStrategy, Registration, Runs, StrategyInfo,
    TargetUse,
};
use super::textures::TextureBuffers;
use super::PassTime;
use crate::constants::{
    BIN_GRID_FINE_ITEMS, BIN_GRID_OVERFLOW, BIN_GRID_RUN_WORDS, BIN_GRID_WORDS, BIN_ITEM_TILES,
    BIN_SCAN_BLOCK, BIN_TILE, DEPTH_FLAG_FUSED, FLAG_WRITE_IDS, LOOP_BUDGET, RULE_NON_ZERO,
    WORKGROUP_SIZE,
};
use crate::geom::depth::host_fuses;
use crate::geom::stage::ScreenTriangle;
use crate::gpu::buffer::Buffer;
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::space::{Scene3D, ShadingModel};
use crate::scene::{LineAlgorithm, Scene2D, Shape};
use crate::shade::{pack as shade_pack, Effects};

/// Mirrors `BinPush` in `shaders/include/bin_common.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct BinPush {
    width: u32,
    height: u32,
    slice_row0: u32,
    slice_rows: u32,
    tiles_x: u32,
    tile_row0: u32,
    tile_rows: u32,
    count: u32,
    clip_min: u32,
    clip_max: u32,
    chunk: u32,
    interleave: u32,
    id_base: u32,
    flags: u32,
    capacity: u32,
    pad: u32,
}
const _: () = assert!(std::mem::size_of::<BinPush>() == 64);

/// Bindings every binned pass declares (`bin_common.glsl`, `bin_fine.glsl`).
const BINDINGS: usize = 12;

/// Fine work items are dealt round-robin into this many runs by default.
pub const INTERLEAVE: u32 = 16;

/// Loop passes of one fine work item of `chunk` list entries whose
/// primitives have at most `points` points (bin_fine.glsl): per entry one
/// pass of the list loop and, in 2D, points + 1 of the edge loop; the exit
/// and the sentinel. Lanes of a SIMD vector share the entry, so this is
/// also the vector's count.
fn fine_iterations(chunk: u64, points: Option<u64>, sentinel: u32) -> u64 {
    let per_entry = 1 + points.map_or(0, |n| n + 1);
    chunk * per_entry + 1 + u64::from(sentinel) + 1
}

/// Entries per fine work item within `budget`.
fn fine_chunk(points: Option<u64>, budget: u64, sentinel: u32) -> u32 {
    let per_entry = 1 + points.map_or(0, |n| n + 1);
    let fixed = fine_iterations(0, points, sentinel);
    (budget.saturating_sub(fixed) / per_entry).clamp(1, u64::from(u32::MAX / 2)) as u32
}

/// The tile rectangle `[x0, x1, y0, y1)` a primitive's bounding box may
/// cover inside the target and `clip` (pixels `[x0, y0, x1, y1)`), if any.
fn tile_rect(points: &[[i32; 2]], width: u32, height: u32, clip: [u32; 4]) -> Option<[u32; 4]> {
    let y_min = points.iter().map(|p| p[1]).min()?;
    let y_max = points.iter().map(|p| p[1]).max()?;
    let rows = covered_rows(y_min, y_max, height);
    let cols = covered_columns(points, width);
    let (x0, x1) = (cols.start.max(clip[0]), cols.end.min(clip[2]));
    let (y0, y1) = (rows.start.max(clip[1]), rows.end.min(clip[3]));
    (x0 < x1 && y0 < y1).then(|| {
        [
            x0 / BIN_TILE,
            x1.div_ceil(BIN_TILE),
            y0 / BIN_TILE,
            y1.div_ceil(BIN_TILE),
        ]
    })
}

/// One batch of consecutive primitives whose buffers, and whose tile lists
/// in any slice, fit one storage-buffer binding each.
#[derive(Default)]
struct Batch {
    /// 3D: the first triangle's id.
    first: u32,
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    /// (primitive, tile columns x0 | x1 << 16, tile rows y0 | y1 << 16, 0).
    items: Vec<[u32; 4]>,
    /// List entries over all tiles, at most (the bounding boxes' tiles).
    entries: u64,
    /// 3D: depth planes and vertices.
    planes: Vec<[f32; 4]>,
    vertices: Vec<GpuVertex>,
}

/// What one binding holds at most, in elements.
struct Room {
    entries: u64,
    items: usize,
    points: usize,
    vertices: usize,
}

impl Room {
    fn of(gpu: &Gpu) -> Room {
        let range = u64::from(gpu.info.max_storage_buffer_range);
        Room {
            entries: range / 4,
            items: (range / 16) as usize,
            points: (range / 8) as usize,
            vertices: (range / std::mem::size_of::<GpuVertex>() as u64) as usize,
        }
    }
}

/// Splits primitives into batches, each primitive's tile rectangle into
/// items of at most BIN_ITEM_TILES tiles.
struct Batcher {
    room: Room,
    batches: Vec<Batch>,
}

impl Batcher {
    fn new(room: Room) -> Batcher {
        Batcher {
            room,
            batches: Vec::new(),
        }
    }

    /// Adds a primitive; `index` is its global index (3D: its triangle id).
    /// Returns the batch it went into.
    fn push(
        &mut self,
        index: u32,
        points: &[[i32; 2]],
        rule: u32,
        id: u32,
        rect: Option<[u32; 4]>,
        vertices: usize,
    ) -> &mut Batch {
        let tiles = rect.map_or(0, |[x0, x1, y0, y1]| {
            u64::from(x1 - x0) * u64::from(y1 - y0)
        });
        let items = rect.map_or(0, |[x0, x1, y0, y1]| {
            let band = (BIN_ITEM_TILES / (x1 - x0)).max(1);
            (y1 - y0).div_ceil(band) as usize
        });
        let room = &self.room;
        let fits = self.batches.last().is_some_and(|b| {
            b.entries + tiles <= room.entries
                && b.items.len() + items <= room.items
                && b.points.len() + points.len() <= room.points
                && b.vertices.len() + vertices <= room.vertices
        });
        if !fits {
            self.batches.push(Batch {
                first: index,
                ..Batch::default()
            });
        }
        let b = self.batches.last_mut().expect("just pushed");
        let local = b.polygons.len() as u32;
        b.polygons.push(GpuPolygon {
            first_point: b.points.len() as u32,
            point_count: points.len() as u32,
            rule,
            id,
        });
        b.points.extend_from_slice(points);
        if let Some([x0, x1, y0, y1]) = rect {
            let band = (BIN_ITEM_TILES / (x1 - x0)).max(1);
            let mut y = y0;
            while y < y1 {
                let end = (y + band).min(y1);
                b.items.push([local, x0 | x1 << 16, y | end << 16, 0]);
                y = end;
            }
            b.entries += tiles;
        }
        b
    }

    fn finish(mut self) -> Vec<Batch> {
        if self.batches.is_empty() {
            // One empty batch still clears and shades the background.
            self.batches.push(Batch::default());
        }
        self.batches
    }
}

/// A batch's buffers on the device, resident while the scene is unchanged.
struct BatchBuffers {
    polygons: Resident,
    points: Resident,
    items: Resident,
    planes: Resident,
    vertices: Resident,
    colors: Scratch,
}

impl BatchBuffers {
    fn new() -> BatchBuffers {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        BatchBuffers {
            polygons: Resident::new("binned polygons", usage),
            points: Resident::new("binned points", usage),
            items: Resident::new("binned items", usage),
            planes: Resident::new("binned depth planes", usage),
            vertices: Resident::new("binned vertices", usage),
            colors: Scratch::new("binned vertex colours", usage),
        }
    }

    fn hold(&mut self, cx: &mut Context, b: &Batch) -> GpuResult<()> {
        cx.hold(&mut self.polygons, bytemuck::cast_slice(&b.polygons))?;
        cx.hold(&mut self.points, bytemuck::cast_slice(&b.points))?;
        cx.hold(&mut self.items, bytemuck::cast_slice(&b.items))?;
        cx.hold(&mut self.planes, bytemuck::cast_slice(&b.planes))?;
        cx.hold(&mut self.vertices, bytemuck::cast_slice(&b.vertices))?;
        self.colors
            .ensure(cx.gpu, (b.vertices.len() as u64).max(1) * 16)?;
        Ok(())
    }

    fn destroy(self, gpu: &Gpu) {
        for r in [
            self.polygons,
            self.points,
            self.items,
            self.planes,
            self.vertices,
        ] {
            r.destroy(gpu);
        }
        self.colors.destroy(gpu);
    }
}

/// Pass names, in completion-slot order (slot 0 is the reused line pass,
/// whose shader counts there).
const PASSES: &[&str] = &["lines", "bin count", "bin scan", "bin scatter", "fine"];

/// Per-tile working buffers of one slice and the tile lists.
struct Tiles {
    counts: Scratch,
    offsets: Scratch,
    cursor: Scratch,
    blocks: Scratch,
    entries: Scratch,
}

impl Tiles {
    fn new() -> Tiles {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let cleared = usage | vk::BufferUsageFlags::TRANSFER_DST;
        Tiles {
            counts: Scratch::new("binned tile counts", cleared),
            offsets: Scratch::new("binned tile offsets", usage),
            cursor: Scratch::new("binned tile cursors", cleared),
            blocks: Scratch::new("binned scan blocks", usage),
            entries: Scratch::new("binned tile lists", usage),
        }
    }

    fn ensure(&mut self, gpu: &Gpu, tiles: u64, entries: u64) -> GpuResult<()> {
        self.counts.ensure(gpu, tiles * 4)?;
        self.offsets.ensure(gpu, tiles * 4)?;
        self.cursor.ensure(gpu, tiles * 4)?;
        self.blocks
            .ensure(gpu, tiles.div_ceil(u64::from(BIN_SCAN_BLOCK)) * 4)?;
        self.entries.ensure(gpu, entries.max(1) * 4)?;
        Ok(())
    }

    fn destroy(self, gpu: &Gpu) {
        for s in [
            self.counts,
            self.offsets,
            self.cursor,
            self.blocks,
            self.entries,
        ] {
            s.destroy(gpu);
        }
    }
}

/// How the target is cut: rows per slice (a multiple of BIN_TILE unless
/// one slice holds the whole target) and tiles.
#[derive(Clone, Copy)]
struct Slicing {
    width: u32,
    height: u32,
    rows: u32,
    tiles_x: u32,
}

impl Slicing {
    fn new(gpu: &Gpu, width: u32, height: u32, bytes_per_pixel: u64) -> Slicing {
        let rows = slice_rows(gpu, width, height, bytes_per_pixel);
        let rows = if rows >= height {
            height
        } else {
            (rows / BIN_TILE * BIN_TILE).max(BIN_TILE)
        };
        Slicing {
            width,
            height,
            rows,
            tiles_x: width.div_ceil(BIN_TILE),
        }
    }

    fn slices(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.height.div_ceil(self.rows.max(1)))
            .map(|s| (s * self.rows, self.rows.min(self.height - s * self.rows)))
    }

    fn max_tiles(&self) -> u64 {
        u64::from(self.tiles_x) * u64::from(self.rows.div_ceil(BIN_TILE))
    }

    /// The binning passes' push constants for the slice at `row0`.
    fn push(&self, row0: u32, rows: u32) -> BinPush {
        BinPush {
            width: self.width,
            height: self.height,
            slice_row0: row0,
            slice_rows: rows,
            tiles_x: self.tiles_x,
            tile_row0: row0 / BIN_TILE,
            tile_rows: rows.div_ceil(BIN_TILE),
            clip_max: self.width | self.height << 16,
            interleave: INTERLEAVE,
            ..BinPush::zeroed()
        }
    }
}

pub struct Binned {
    count: Pipeline,
    scan_blocks: Pipeline,
    scan_top: Pipeline,
    scatter: Pipeline,
    fine: Pipeline,
    /// None without 64-bit buffer atomics or f64 (3D then fails here).
    fine_mesh: Option<Pipeline>,
    lines: Pipeline,
    resolve: Pipeline,
    variants: HashMap<Effects, Variant>,
    batches: Vec<BatchBuffers>,
    /// 2D: lines and colours; 3D: lights and materials.
    shared: [Resident; 4],
    textures: TextureBuffers,
    /// 3D: the shadow maps and their lookup data.
    shadows: Resident,
    tiles: Tiles,
    ids: Scratch,
    vis: Scratch,
    /// The fine dispatches and the frame's totals, read back by the host.
    grid: Buffer,
    /// Loop iterations one invocation may run (LOOP_BUDGET; others only to
    /// test that truncation is detected), and the sentinel's passes.
    loop_budget: u64,
    sentinel_passes: u32,
    /// Runs the fine work items are dealt into (INTERLEAVE; 1 turns the
    /// interleaving off, to measure what it does).
    pub interleave: u32,
    /// The transparent layers, for scenes that have them.
    peel: Peel,
}

impl Binned {
    pub fn new(gpu: &Gpu) -> GpuResult<Binned> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let bin = [sb; BINDINGS];
        let bin_push = std::mem::size_of::<BinPush>() as u32;
        let push = std::mem::size_of::<Push>() as u32;
        let mesh = gpu.info.shader_buffer_int64_atomics && gpu.info.shader_float64;
        let lines_bindings = [sb, sb, sb];
        let resolve_bindings = [sb, sb, vk::DescriptorType::STORAGE_IMAGE];
        let mut specs: Vec<(&str, &[vk::DescriptorType], u32)> = vec![
            ("bin_count.comp", &bin, bin_push),
            ("bin_scan_blocks.comp", &bin, bin_push),
            ("bin_scan_top.comp", &bin, bin_push),
            ("bin_scatter.comp", &bin, bin_push),
            ("bin_fine.comp", &bin, bin_push),
            ("raster_lines.comp", &lines_bindings, push),
            ("resolve.comp", &resolve_bindings, push),
        ];
        if mesh {
            specs.push(("bin_fine_mesh.comp", &bin, bin_push));
        }
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let grid = Buffer::new(
            gpu,
            "binned grid",
            u64::from(BIN_GRID_WORDS) * 4,
            usage | vk::BufferUsageFlags::INDIRECT_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let mut made = match pipeline::compute_all(gpu, &specs) {
            Ok(p) => p.into_iter(),
            Err(e) => {
                grid.destroy(gpu);
                return Err(e);
            }
        };
        let mut next = || made.next().expect("one pipeline per spec");
        let (count, scan_blocks, scan_top, scatter, fine, lines, resolve) =
            (next(), next(), next(), next(), next(), next(), next());
        let fine_mesh = mesh.then(next);
        Ok(Binned {
            count,
            scan_blocks,
            scan_top,
            scatter,
            fine,
            fine_mesh,
            lines,
            resolve,
            variants: HashMap::new(),
            batches: Vec::new(),
            shared: [
                Resident::new("binned lines", usage),
                Resident::new("binned colours", usage),
                Resident::per_frame("binned lights", usage),
                Resident::new("binned materials", usage),
            ],
            textures: TextureBuffers::default(),
            shadows: Resident::per_frame("binned shadows", usage),
            tiles: Tiles::new(),
            ids: Scratch::new(
                "binned id buffer",
                usage | vk::BufferUsageFlags::TRANSFER_DST,
            ),
            vis: Scratch::new(
                "binned visibility buffer",
                usage | vk::BufferUsageFlags::TRANSFER_DST,
            ),
            grid,
            loop_budget: LOOP_BUDGET,
            sentinel_passes: SENTINEL_PASSES,
            interleave: INTERLEAVE,
            peel: Peel::default(),
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.peel.destroy(gpu);
        for p in [
            self.count,
            self.scan_blocks,
            self.scan_top,
            self.scatter,
            self.fine,
            self.lines,
            self.resolve,
        ] {
            p.destroy(gpu);
        }
        if let Some(p) = self.fine_mesh {
            p.destroy(gpu);
        }
        for (_, v) in self.variants {
            v.light.destroy(gpu);
            v.shade.destroy(gpu);
        }
        for b in self.batches {
            b.destroy(gpu);
        }
        for r in self.shared {
            r.destroy(gpu);
        }
        self.textures.destroy(gpu);
        self.shadows.destroy(gpu);
        self.tiles.destroy(gpu);
        self.ids.destroy(gpu);
        self.vis.destroy(gpu);
        self.grid.destroy(gpu);
    }

    /// Uploads the batches and sizes the working buffers.
    fn prepare(&mut self, cx: &mut Context, batches: &[Batch], slicing: &Slicing) -> GpuResult<()> {
        while self.batches.len() < batches.len() {
            self.batches.push(BatchBuffers::new());
        }
        for (bb, b) in self.batches.iter_mut().zip(batches) {
            bb.hold(cx, b)?;
        }
        let entries = batches.iter().map(|b| b.entries).max().unwrap_or(0);
        self.tiles.ensure(cx.gpu, slicing.max_tiles(), entries)?;
        let blocks = slicing.max_tiles().div_ceil(u64::from(BIN_SCAN_BLOCK));
        if blocks + 8 > self.loop_budget {
            return Err(GpuError::Limit(format!(
                "the binned strategy's scan walks {blocks} blocks of tiles in one invocation, more than the {} loop iterations it may run",
                self.loop_budget
            )));
        }
        Ok(())
    }

    /// The descriptor set of batch `b` that every binning pass uses.
    fn bin_set(
        &self,
        gpu: &Gpu,
        pool: &DescriptorPool,
        b: usize,
        completion: &Completion,
        out: &Buffer,
    ) -> GpuResult<vk::DescriptorSet> {
        let bb = &self.batches[b];
        let t = &self.tiles;
        pool.set(
            gpu,
            self.count.set_layout,
            &[
                Resource::Buffer(bb.polygons.buffer()),
                Resource::Buffer(bb.points.buffer()),
                Resource::Buffer(bb.items.buffer()),
                Resource::Buffer(t.counts.buffer()),
                Resource::Buffer(t.offsets.buffer()),
                Resource::Buffer(t.blocks.buffer()),
                Resource::Buffer(t.cursor.buffer()),
                Resource::Buffer(t.entries.buffer()),
                Resource::Buffer(&self.grid),
                completion.resource(),
                Resource::Buffer(out),
                Resource::Buffer(bb.planes.buffer()),
            ],
        )
    }

    /// Records one binning run (one batch into one slice): count, scan,
    /// scatter, fine. `fine` is the 2D or the 3D fine pipeline.
    fn record_run(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        timer: &mut crate::gpu::commands::Timer,
        run: Run,
    ) -> GpuResult<()> {
        let Run {
            set,
            push,
            items,
            fine,
        } = run;
        let d = &gpu.device;
        let stage = vk::ShaderStageFlags::COMPUTE;
        let t = &self.tiles;
        // SAFETY: recording state; the buffers are transfer destinations and
        // earlier uses are ordered before by the barrier that ended them.
        unsafe {
            d.cmd_fill_buffer(cmd, t.counts.buffer().raw, 0, vk::WHOLE_SIZE, 0);
            d.cmd_fill_buffer(cmd, t.cursor.buffer().raw, 0, vk::WHOLE_SIZE, 0);
            d.cmd_fill_buffer(cmd, self.grid.raw, 0, u64::from(BIN_GRID_RUN_WORDS) * 4, 0);
        }
        barrier(d, cmd, &[memory_barrier(TRANSFER, COMPUTE)], &[]);
        let max_groups = gpu.info.max_compute_work_group_count[0];
        let walk = BinPush {
            count: items,
            ..push
        };
        self.count.bind(gpu, cmd, Some(set));
        self.count.push(gpu, cmd, stage, &walk);
        dispatch_1d(gpu, cmd, items.div_ceil(WORKGROUP_SIZE), max_groups);
        barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE)], &[]);
        timer.mark(gpu, cmd, "bin count")?;
        let blocks = (push.tiles_x * push.tile_rows).div_ceil(BIN_SCAN_BLOCK);
        let scan = BinPush {
            count: blocks,
            ..push
        };
        self.scan_blocks.bind(gpu, cmd, Some(set));
        self.scan_blocks.push(gpu, cmd, stage, &scan);
        dispatch_1d(gpu, cmd, blocks.div_ceil(WORKGROUP_SIZE), max_groups);
        barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE)], &[]);
        self.scan_top.bind(gpu, cmd, Some(set));
        self.scan_top.push(gpu, cmd, stage, &scan);
        // SAFETY: recording state; bound compute pipeline and set.
        unsafe { d.cmd_dispatch(cmd, 1, 1, 1) };
        barrier(d, cmd, &[memory_barrier(COMPUTE, INDIRECT)], &[]);
        timer.mark(gpu, cmd, "bin scan")?;
        self.scatter.bind(gpu, cmd, Some(set));
        self.scatter.push(gpu, cmd, stage, &walk);
        dispatch_1d(gpu, cmd, items.div_ceil(WORKGROUP_SIZE), max_groups);
        barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE)], &[]);
        timer.mark(gpu, cmd, "bin scatter")?;
        fine.bind(gpu, cmd, Some(set));
        fine.push(gpu, cmd, stage, &push);
        // SAFETY: recording state; bin_scan_top wrote the grid's first three
        // words, made visible to the indirect read by the barrier above.
        unsafe { d.cmd_dispatch_indirect(cmd, self.grid.raw, 0) };
        barrier(
            d,
            cmd,
            &[memory_barrier(INDIRECT, COMPUTE_OR_TRANSFER)],
            &[],
        );
        timer.mark(gpu, cmd, "fine")?;
        Ok(())
    }

    /// After the submission: every pass finished all its work items, and
    /// no list outgrew its buffer.
    fn check(&self, completion: &Completion, lines: u64, walks: u64, scans: u64) -> GpuResult<()> {
        let grid: &[u32] = bytemuck::cast_slice(&self.grid.mapped()[..4 * BIN_GRID_WORDS as usize]);
        if grid[BIN_GRID_OVERFLOW as usize] != 0 {
            return Err(GpuError::Limit(
                "the binned strategy's tile lists outgrew the buffer sized for them".into(),
            ));
        }
        let fine = u64::from(grid[BIN_GRID_FINE_ITEMS as usize]) * u64::from(BIN_TILE * BIN_TILE);
        completion.check(&[lines, walks, scans, walks, fine])
    }
}

/// What `record_run` draws.
struct Run<'a> {
    set: vk::DescriptorSet,
    push: BinPush,
    items: u32,
    fine: &'a Pipeline,
}

const TRANSFER: Access = Access::TRANSFER_WRITE_BUFFER;
const COMPUTE: Access = Access::COMPUTE_RW_BUFFER;
/// Compute writes read by an indirect dispatch and by later shaders.
const INDIRECT: Access = Access {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw(),
    ),
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};
/// Before the next run's clears and passes.
const COMPUTE_OR_TRANSFER: Access = Access {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::ALL_TRANSFER.as_raw(),
    ),
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
            | vk::AccessFlags2::TRANSFER_WRITE.as_raw(),
    ),
    layout: vk::ImageLayout::UNDEFINED,
};

/// Work items the binning passes of one frame were given: (count and
/// scatter walks, scan invocations), summed over slices and batches.
fn run_totals(slicing: &Slicing, batches: &[Batch]) -> (u64, u64) {
    let items: u64 = batches.iter().map(|b| b.items.len() as u64).sum();
    let mut walks = 0;
    let mut scans = 0;
    for (row0, rows) in slicing.slices() {
        let p = slicing.push(row0, rows);
        let blocks = u64::from((p.tiles_x * p.tile_rows).div_ceil(BIN_SCAN_BLOCK));
        walks += items;
        scans += batches.len() as u64 * (blocks + 1);
    }
    (walks, scans)
}

/// Clears the grid's frame totals and makes the target writable.
fn record_frame_start(gpu: &Gpu, cmd: vk::CommandBuffer, grid: &Buffer, images: &[vk::Image]) {
    let d = &gpu.device;
    // SAFETY: recording state; the grid is a transfer destination no
    // pending work uses (every submission is waited for).
    unsafe { d.cmd_fill_buffer(cmd, grid.raw, 0, vk::WHOLE_SIZE, 0) };
    let images: Vec<_> = images
        .iter()
        .map(|&i| {
            image_barrier(
                i,
                vk::ImageAspectFlags::COLOR,
                Access::NONE,
                Access::COMPUTE_RW,
            )
        })
        .collect();
    barrier(d, cmd, &[memory_barrier(TRANSFER, COMPUTE)], &images);
}

impl Binned {
    /// Draws a 2D scene: polygons binned, lines by the compute line pass.
    fn render_flat(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let (w, h) = (scene.width, scene.height);
        let clip = scene.clip_rect();
        let mut lines: Vec<GpuLine> = Vec::new();
        let mut colors = vec![pack(scene.background)];
        let mut batcher = Batcher::new(Room::of(gpu));
        let mut max_points = 3;
        for (index, shape) in scene.shapes.iter().enumerate() {
            match shape {
                Shape::Line(l) => {
                    colors.push(pack(l.color));
                    lines.push(gpu_line(index, l, lines_as, self.loop_budget)?);
                }
                Shape::Circle(_) => {
                    return Err(GpuError::Unsupported {
                        strategy: "binned",
                        reason: "draws no circles".into(),
                    })
                }
                Shape::Polygon(p) => {
                    colors.push(pack(p.color));
                    let rect = tile_rect(&p.points, w, h, clip);
                    if p.points.len() < 3 || rect.is_none() {
                        continue;
                    }
                    max_points = max_points.max(p.points.len() as u64);
                    let id = index as u32 + 1;
                    batcher.push(id, &p.points, p.rule.code(), id, rect, 0);
                }
            }
        }
        let batches = batcher.finish();
        let chunk = fine_chunk(Some(max_points), self.loop_budget, self.sentinel_passes);
        cx.hold(&mut self.shared[0], bytemuck::cast_slice(&lines))?;
        cx.hold(&mut self.shared[1], bytemuck::cast_slice(&colors))?;
        let slicing = Slicing::new(gpu, w, h, 4);
        self.ids
            .ensure(gpu, u64::from(slicing.rows) * u64::from(w) * 4)?;
        self.prepare(cx, &batches, &slicing)?;
        let completion = Completion::new(gpu, PASSES, self.sentinel_passes)?;
        let result = (|| {
            let pool = DescriptorPool::new(gpu, 2 * batches.len() as u32 + 4)?;
            let r = self.record_flat(
                cx,
                Flat {
                    scene,
                    batches: &batches,
                    lines: lines.len() as u32,
                    slicing,
                    chunk,
                },
                &completion,
                &pool,
            );
            pool.destroy(gpu);
            r
        })();
        completion.destroy(gpu);
        result
    }

    fn record_flat(
        &self,
        cx: &mut Context,
        f: Flat,
        completion: &Completion,
        pool: &DescriptorPool,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let target = cx.target;
        let ids = self.ids.buffer();
        let sets = (0..f.batches.len())
            .map(|b| self.bin_set(gpu, pool, b, completion, ids))
            .collect::<GpuResult<Vec<_>>>()?;
        let line_set = pool.set(
            gpu,
            self.lines.set_layout,
            &[
                Resource::Buffer(self.shared[0].buffer()),
                Resource::Buffer(ids),
                completion.resource(),
            ],
        )?;
        let colors = self.shared[1].buffer();
        let resolve_set = IdFrame::resolve_set(gpu, pool, &self.resolve, ids, colors, target)?;
        let slicing = f.slicing;
        let slices = f.scene.height.div_ceil(slicing.rows);
        let runs = slices * f.batches.len() as u32;
        cx.timer.ensure_capacity(gpu, 2 + 3 * slices + 4 * runs)?;
        let clip = f.scene.clip_rect();
        let (clip_min, clip_max) = (clip[0] | clip[1] << 16, clip[2] | clip[3] << 16);
        let d = &gpu.device;
        let stage = vk::ShaderStageFlags::COMPUTE;
        let max_groups = gpu.info.max_compute_work_group_count[0];
        cx.submit(|cmd, timer| {
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            record_frame_start(gpu, cmd, &self.grid, &[target.color.raw]);
            let mut first = true;
            for (row0, rows) in slicing.slices() {
                if !first {
                    barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE_OR_TRANSFER)], &[]);
                }
                first = false;
                // SAFETY: recording state; `ids` is a transfer destination and
                // the previous slice's resolve is ordered before by the barrier.
                unsafe { d.cmd_fill_buffer(cmd, ids.raw, 0, vk::WHOLE_SIZE, 0) };
                barrier(d, cmd, &[memory_barrier(TRANSFER, COMPUTE)], &[]);
                timer.mark(gpu, cmd, "clear")?;
                for (b, &set) in f.batches.iter().zip(&sets) {
                    let push = BinPush {
                        clip_min,
                        clip_max,
                        chunk: f.chunk,
                        interleave: self.interleave,
                        capacity: (self.tiles.entries.buffer().size / 4) as u32,
                        ..slicing.push(row0, rows)
                    };
                    let run = Run {
                        set,
                        push,
                        items: b.items.len() as u32,
                        fine: &self.fine,
                    };
                    self.record_run(gpu, cmd, timer, run)?;
                }
                let push = Push {
                    width: slicing.width,
                    height: slicing.height,
                    count: f.lines,
                    slice_row0: row0,
                    slice_rows: rows,
                    clip_min,
                    clip_max,
                    ..Push::zeroed()
                };
                self.lines.bind(gpu, cmd, Some(line_set));
                self.lines.push(gpu, cmd, stage, &push);
                dispatch_1d(gpu, cmd, f.lines.div_ceil(WORKGROUP_SIZE), max_groups);
                barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE)], &[]);
                timer.mark(gpu, cmd, "lines")?;
                self.resolve.bind(gpu, cmd, Some(resolve_set));
                self.resolve.push(gpu, cmd, stage, &push);
                dispatch_resolve(gpu, cmd, slicing.width, rows);
                timer.mark(gpu, cmd, "resolve")?;
            }
            completion.record_host_read(gpu, cmd);
            Ok(TargetUse {
                color: Access::COMPUTE_RW,
                ids: None,
            })
        })?;
        let (walks, scans) = run_totals(&slicing, f.batches);
        self.check(
            completion,
            u64::from(slices) * u64::from(f.lines),
            walks,
            scans,
        )?;
        Ok(merge_by_pass(cx.timer.passes(gpu)?))
    }

    /// Draws a 3D frame: binned visibility, then the compute strategy's
    /// lighting and shading passes.
    fn render_mesh(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let MeshJob {
            scene,
            triangles,
            effects,
            ids,
            ..
        } = *job;
        if self.fine_mesh.is_none() {
            return Err(GpuError::Limit(
                "the binned strategy's 3D visibility buffer needs shaderBufferInt64Atomics and shaderFloat64, which this device lacks (the graphics path works)".into(),
            ));
        }
        if let std::collections::hash_map::Entry::Vacant(slot) = self.variants.entry(effects) {
            slot.insert(make_variant(gpu, cx.compiler, effects)?);
        }
        let (w, h) = (scene.width, scene.height);
        // Transparent triangles (a partitioned suffix) are peeled after the
        // opaque ones are drawn.
        let split = transparent_split(scene, triangles);
        let opaque = &triangles[..split.unwrap_or(triangles.len())];
        let batches = mesh_batches(gpu, opaque, w, h);
        cx.hold(&mut self.shared[2], &shade_pack::lights(scene))?;
        cx.hold(
            &mut self.shared[3],
            bytemuck::cast_slice(&shade_pack::materials(scene)),
        )?;
        let shadows = cx.shadows;
        cx.hold(&mut self.shadows, shadows)?;
        if self.variants[&effects].textures {
            self.textures.hold(cx, scene)?;
        }
        let per_pixel = if split.is_some() {
            STATE_BYTES_PER_PIXEL
        } else {
            8
        };
        let slicing = Slicing::new(gpu, w, h, per_pixel);
        self.vis
            .ensure(gpu, u64::from(slicing.rows) * u64::from(w) * 8)?;
        self.prepare(cx, &batches, &slicing)?;
        if let Some(split) = split {
            self.peel.prepare(
                cx,
                scene,
                triangles,
                split,
                effects,
                slicing.rows,
                Finder::Compute {
                    opaque: self.vis.buffer(),
                },
                [self.shared[2].buffer(), self.shared[3].buffer()],
            )?;
        }
        let chunk = fine_chunk(None, self.loop_budget, self.sentinel_passes);
        let completion = Completion::new(gpu, PASSES, self.sentinel_passes)?;
        let result = (|| {
            let pool = DescriptorPool::new(gpu, 4 * batches.len() as u32 + 2)?;
            let r = self.record_mesh(
                cx,
                Mesh {
                    scene,
                    effects,
                    ids,
                    batches: &batches,
                    slicing,
                    chunk,
                    peel: split.is_some(),
                },
                &completion,
                &pool,
            );
            pool.destroy(gpu);
            r
        })();
        completion.destroy(gpu);
        if split.is_some() && result.is_ok() {
            let slices = u64::from(h.div_ceil(slicing.rows));
            cx.layers = Some(self.peel.finish(scene, slices)?);
        }
        result
    }

    fn record_mesh(
        &self,
        cx: &mut Context,
        m: Mesh,
        completion: &Completion,
        pool: &DescriptorPool,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let target = cx.target;
        let vis = self.vis.buffer();
        let variant = &self.variants[&m.effects];
        let fine = self.fine_mesh.as_ref().expect("checked by render_mesh");
        // Only the 3D entries are held for a mesh frame.
        let (lights, materials) = (self.shared[2].buffer(), self.shared[3].buffer());
        let mut sets = Vec::with_capacity(m.batches.len());
        for (i, bb) in self.batches[..m.batches.len()].iter().enumerate() {
            let bin = self.bin_set(gpu, pool, i, completion, vis)?;
            let inputs = LightInputs {
                shared: [lights, materials, vis],
                vertices: bb.vertices.buffer(),
                colors: bb.colors.buffer(),
                textures: variant.textures.then(|| self.textures.buffers()),
                shadows: self.shadows.buffer(),
            };
            let (light, shade) = variant.sets(gpu, pool, target, inputs)?;
            sets.push((bin, light, shade));
        }
        let slicing = m.slicing;
        let (w, h) = (slicing.width, slicing.height);
        let slices = h.div_ceil(slicing.rows);
        let runs = slices * m.batches.len() as u32;
        let layer_marks = if m.peel { 2 * slices } else { 0 };
        cx.timer
            .ensure_capacity(gpu, 3 + 2 * slices + 4 * runs + layer_marks)?;
        let d = &gpu.device;
        let per_vertex = m.scene.shading != ShadingModel::Phong;
        let fused = if host_fuses() { DEPTH_FLAG_FUSED } else { 0 };
        let flags = fused | if m.ids { FLAG_WRITE_IDS } else { 0 };
        let shade_push = |count, row0: u32, rows: u32, b: &Batch| Push {
            width: w,
            height: h,
            count,
            slice_row0: row0,
            slice_rows: rows,
            background: pack_rgba(m.scene.background),
            clip_min: 0,
            clip_max: w | h << 16,
            id_base: b.first,
            id_count: b.polygons.len() as u32,
            flags,
            pad: 0,
        };
        cx.submit(|cmd, timer| {
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            record_frame_start(gpu, cmd, &self.grid, &[target.color.raw, target.ids.raw]);
            if per_vertex {
                let runs = m.batches.iter().zip(&sets);
                variant.record_light(
                    gpu,
                    cmd,
                    runs.map(|(b, &(_, light, _))| {
                        (light, shade_push(b.vertices.len() as u32, 0, h, b))
                    }),
                );
                timer.mark(gpu, cmd, "light vertices")?;
            }
            let mut first = true;
            for (row0, rows) in slicing.slices() {
                if !first {
                    barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE_OR_TRANSFER)], &[]);
                }
                first = false;
                // SAFETY: recording state; `vis` is a transfer destination and
                // the previous slice's shading is ordered before by the barrier.
                unsafe { d.cmd_fill_buffer(cmd, vis.raw, 0, vk::WHOLE_SIZE, u32::MAX) };
                barrier(d, cmd, &[memory_barrier(TRANSFER, COMPUTE)], &[]);
                timer.mark(gpu, cmd, "clear")?;
                for (b, &(set, _, _)) in m.batches.iter().zip(&sets) {
                    let push = BinPush {
                        chunk: m.chunk,
                        interleave: self.interleave,
                        id_base: b.first,
                        flags: fused,
                        capacity: (self.tiles.entries.buffer().size / 4) as u32,
                        ..slicing.push(row0, rows)
                    };
                    let run = Run {
                        set,
                        push,
                        items: b.items.len() as u32,
                        fine,
                    };
                    self.record_run(gpu, cmd, timer, run)?;
                }
                // Each batch shades the pixels its triangles won; the first
                // also writes the background.
                let runs = m.batches.iter().zip(&sets);
                variant.record_shade(
                    gpu,
                    cmd,
                    runs.map(|(b, &(_, _, shade))| (shade, shade_push(0, row0, rows, b))),
                );
                timer.mark(gpu, cmd, "shade")?;
                if m.peel {
                    barrier(d, cmd, &[memory_barrier(COMPUTE, COMPUTE)], &[]);
                    self.peel
                        .record_compute_slice(gpu, cmd, timer, m.scene, m.effects, row0)?;
                }
            }
            completion.record_host_read(gpu, cmd);
            Ok(TargetUse {
                color: Access::COMPUTE_RW,
                ids: m.ids.then_some(Access::COMPUTE_RW),
            })
        })?;
        let (walks, scans) = run_totals(&slicing, m.batches);
        self.check(completion, 0, walks, scans)?;
        Ok(merge_by_pass(cx.timer.passes(gpu)?))
    }
}

/// What `record_flat` draws.
struct Flat<'a> {
    scene: &'a Scene2D,
    batches: &'a [Batch],
    lines: u32,
    slicing: Slicing,
    chunk: u32,
}

/// What `record_mesh` draws.
struct Mesh<'a> {
    scene: &'a Scene3D,
    effects: Effects,
    ids: bool,
    batches: &'a [Batch],
    slicing: Slicing,
    chunk: u32,
    /// Fold the transparent layers (`Binned::peel`) after each slice.
    peel: bool,
}

/// The geometry stage's triangles in batches; triangle ids stay global
/// through each batch's `first`.
fn mesh_batches(gpu: &Gpu, triangles: &[ScreenTriangle], w: u32, h: u32) -> Vec<Batch> {
    let mut batcher = Batcher::new(Room::of(gpu));
    for (index, t) in triangles.iter().enumerate() {
        let pts = t.v.map(|v| v.fixed);
        let rect = tile_rect(&pts, w, h, [0, 0, w, h]);
        let b = batcher.push(index as u32, &pts, RULE_NON_ZERO, 0, rect, 3);
        b.planes.push([t.plane.dzdx, t.plane.dzdy, t.plane.a0, 0.0]);
        push_vertices(&mut b.vertices, t);
    }
    batcher.finish()
}

/// The binned strategy: tiled edge functions for polygons and 3D
/// triangles, the compute line pass for lines.
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "binned",
        about: "compute shaders: primitives binned into 8x8-pixel tiles (count, prefix sum, scatter), then per-pixel integer edge functions per tile (after Laine & Karras 2011); lines by the compute line pass",
        draws: Draws {
            circles: false,
            ..Draws::EVERYTHING
        },
        runs: Runs::Device,
    },
    make: |gpu| Ok(Box::new(Binned::new(gpu)?)),
};

impl RasterStrategy for Binned {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        Ok(Drawn::Target(match job {
            Job::Flat { scene, lines_as } => self.render_flat(cx, scene, *lines_as)?,
            Job::Mesh(m) => self.render_mesh(cx, m)?,
        }))
    }

    fn set_limits_for_tests(&mut self, loop_budget: u64, sentinel_passes: u32) {
        self.loop_budget = loop_budget;
        self.sentinel_passes = sentinel_passes;
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        Binned::destroy(*self, gpu);
    }
}
