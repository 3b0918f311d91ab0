//! The compute strategy: compute shaders rasterize with integer arithmetic.
//!
//! Primitives run in parallel, yet scene order is kept: every covered pixel
//! takes `atomicMax` of the primitive's 1-based scene index in an id buffer,
//! so the latest primitive wins whatever order the invocations run in. A
//! resolve pass then maps ids to colours in the target. Lines run one
//! invocation each; polygons one invocation per band of `BAND_ROWS`
//! scanlines, which sets its edges up once and steps them incrementally.
//! The same frame, given a [`Routing`], also draws the triangles it picks
//! with the per-triangle pass (`per_triangle`): that is how the
//! `per-triangle` and `hybrid` strategies reuse every other pass here.

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute_mesh::ComputeMesh;
use super::per_triangle::{check_target, order_tiles, push_tiles, tile_shape, Routing};
use super::strategy::{
    Context, Drawn, Draws, Job, RasterStrategy, Registration, Runs, StrategyInfo, TargetUse,
};
use super::PassTime;
use crate::constants::{
    BAND_ROWS, FILL_CHUNK, FIXED_ONE, LOOP_BUDGET, RESOLVE_ROWS, WORKGROUP_SIZE,
};
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::Timer;
use crate::gpu::descriptors::{DescriptorPool, FramePool, Resource};

use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::shader::spirv;
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::raster::cpu::circle;
use crate::scene::{Circle, Line, LineAlgorithm, Polygon, Scene2D, Shape};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct GpuLine {
    pub from: [i32; 2],
    pub to: [i32; 2],
    pub algorithm: u32,
    pub id: u32,
    pub pad: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<GpuLine>() == 32);

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct GpuPolygon {
    pub first_point: u32,
    pub point_count: u32,
    pub rule: u32,
    pub id: u32,
}
const _: () = assert!(std::mem::size_of::<GpuPolygon>() == 16);

/// Mirrors `GpuCircle` in `shaders/include/circle.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct GpuCircle {
    pub dda_start: [i64; 2],
    pub center: [i32; 2],
    pub radius: i32,
    pub algorithm: u32,
    pub id: u32,
    pub arcs: u32,
    pub dda_shift: u32,
    pub dda_steps: u32,
    pub dirs: [[i32; 2]; 5],
}
const _: () = assert!(std::mem::size_of::<GpuCircle>() == 88);

/// Shape `index`, a circle, as the circle pass reads it; an error if it
/// needs more than `budget` loop iterations in one invocation.
pub(super) fn gpu_circle(index: usize, c: &Circle, budget: u64) -> GpuResult<GpuCircle> {
    let s = circle::setup(c);
    let cost = circle::circle_iterations(c, &s) + u64::from(SENTINEL_PASSES) + 1;
    if cost > budget {
        return Err(GpuError::Limit(format!(
            "shape {index}, a circle of radius {} ({}), needs up to {cost} loop iterations in one invocation, more than the {budget} it may run (lavapipe cuts loops after 65535)",
            c.radius,
            c.algorithm.name()
        )));
    }
    Ok(GpuCircle {
        dda_start: s.dda_start,
        center: c.center,
        radius: c.radius,
        algorithm: c.algorithm.code(),
        id: index as u32 + 1,
        arcs: s.arcs,
        dda_shift: s.dda_shift,
        dda_steps: s.dda_steps,
        dirs: s.dirs,
    })
}

/// Mirrors `shaders/include/compute_push.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct Push {
    pub width: u32,
    pub height: u32,
    pub count: u32,
    pub slice_row0: u32,
    pub slice_rows: u32,
    pub background: u32,
    pub clip_min: u32,
    pub clip_max: u32,
    /// 3D passes: the batch's first triangle id and its size.
    pub id_base: u32,
    pub id_count: u32,
    /// 3D passes: `DEPTH_FLAG_*`.
    pub flags: u32,
    pub pad: u32,
}
const _: () = assert!(std::mem::size_of::<Push>() == 48);

/// What the compute shaders read, flattened from a scene.
struct Batches {
    lines: Vec<GpuLine>,
    circles: Vec<GpuCircle>,
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    items: Vec<[u32; 4]>,
    /// Work items of the per-triangle pass (`per_triangle::push_tiles`).
    tiles: Vec<[u32; 4]>,
    colors: Vec<u32>,
}

pub(super) fn pack([r, g, b]: [u8; 3]) -> u32 {
    u32::from_le_bytes([r, g, b, 255])
}

/// Rows whose centre lies in [y_min, y_max) of a polygon, cut to the target.
pub(super) fn covered_rows(y_min: i32, y_max: i32, height: u32) -> std::ops::Range<u32> {
    let one = i64::from(FIXED_ONE);
    let half = one / 2;
    // smallest py with py*one + half >= y_min; rows end before the first
    // py with py*one + half >= y_max
    let first = (i64::from(y_min) - half).div_euclid(one)
        + i64::from((i64::from(y_min) - half).rem_euclid(one) != 0);
    let end = (i64::from(y_max) - half).div_euclid(one)
        + i64::from((i64::from(y_max) - half).rem_euclid(one) != 0);
    let first = first.clamp(0, i64::from(height)) as u32;
    let end = end.clamp(0, i64::from(height)) as u32;
    first..end.max(first)
}

/// Loop iterations, at most, of one polygon work item of `rows` rows when
/// no polygon of the dispatch has more than `n` points, counted the way
/// llvmpipe counts them: per SIMD vector, so each loop pass costs the
/// longest lane, and every loop entered costs one pass more than it runs
/// (its exit), even in lanes with nothing to do. Edge set-up runs n + 1
/// passes; per row, the active-edge loop n + 1, insertion-sort shifts at
/// most 0 + 1 + ... + n (shifts plus exit, per edge pass), the span loop
/// n + 1, and the fill of the row (row_end in raster_polygons.comp): its
/// first span in one loop (up to FILL_CHUNK pixels) and the others in a
/// second (up to FILL_CHUNK pixels more, across lanes, plus a pass per span,
/// at most n / 2), each plus its exit; then the row loop's own pass, and
/// the sentinel of completion.glsl. The tests check this against a simulation of the loops.
pub(super) fn item_iterations(n: u64, rows: u64) -> u64 {
    // One pass of the row loop with e active edges and `fill` pixels.
    // One pass of the row loop with e active edges: the row's first span
    // in a loop of its own, the other spans (one pass each to reach them)
    // in a second loop; a triangle has one span per row, so its second
    // loop only exits.
    let chunk = u64::from(FILL_CHUNK);
    let row_pass = |e: u64, first: u64, rest: u64| {
        1 + (e + 1) + (e * (e + 1) / 2 + 1) + (e + 1) + (first + 1) + (rest + e / 2 + 1)
    };
    let rest = if n <= 3 { 0 } else { chunk };
    // set-up, the rows, the row loop's exit pass (which still enters each
    // inner loop once), the sentinel
    (n + 1) + rows * row_pass(n, chunk, rest) + row_pass(0, 0, 0) + u64::from(SENTINEL_PASSES) + 1
}

/// Rows per polygon work item, the same for the whole dispatch: lanes of
/// one SIMD vector share lavapipe's loop counter, so every item is sized
/// for the worst polygon of the dispatch (see `item_iterations`).
pub(super) fn rows_per_item(max_points: u64, budget: u64) -> u32 {
    let rows = (1..=u64::from(BAND_ROWS))
        .rev()
        .find(|&r| item_iterations(max_points, r) <= budget)
        .unwrap_or(1);
    rows as u32
}

/// Loop iterations, at most, of the invocation that draws a line from
/// `from` to `to` (raster_lines.comp: one shared loop for every algorithm).
/// A pass plots a pixel (at most dmaj + 1) or moves lavapipe's walk one
/// pixel along the minor axis (at most dmin + 1 in all; the walk's band is
/// one pixel wide); set-up loops, the loop exit and the sentinel add a few.
pub(super) fn line_iterations(from: [i32; 2], to: [i32; 2]) -> u64 {
    let dx = u64::from(from[0].abs_diff(to[0]));
    let dy = u64::from(from[1].abs_diff(to[1]));
    dx.max(dy) + dx.min(dy) + 2 + LINE_SET_UP_ITERATIONS + u64::from(SENTINEL_PASSES) + 1
}

/// Set-up loop passes of lavapipe's walk (two small loops over its planes).
pub(super) const LINE_SET_UP_ITERATIONS: u64 = 16;

/// The work items of polygon `index`: (polygon, first row, end row, first
/// column) for every band of `band` rows and FILL_CHUNK columns of its
/// bounding box inside the target.
pub(super) fn push_items(
    items: &mut Vec<[u32; 4]>,
    index: u32,
    points: &[[i32; 2]],
    band: u32,
    width: u32,
    height: u32,
) {
    let y_min = points.iter().map(|p| p[1]).min().unwrap_or(0);
    let y_max = points.iter().map(|p| p[1]).max().unwrap_or(0);
    let rows = covered_rows(y_min, y_max, height);
    let cols = covered_columns(points, width);
    for y in rows.clone().step_by(band as usize) {
        for x in cols.clone().step_by(FILL_CHUNK as usize) {
            items.push([index, y, (y + band).min(rows.end), x]);
        }
    }
}

/// Columns a polygon can cover (its bounding box), cut to the target.
pub(super) fn covered_columns(points: &[[i32; 2]], width: u32) -> std::ops::Range<u32> {
    let one = FIXED_ONE;
    let x_min = points
        .iter()
        .map(|p| p[0])
        .min()
        .unwrap_or(0)
        .div_euclid(one);
    let x_max = points
        .iter()
        .map(|p| p[0])
        .max()
        .unwrap_or(0)
        .div_euclid(one)
        + 1;
    let first = x_min.clamp(0, width as i32) as u32;
    let end = x_max.clamp(0, width as i32) as u32;
    first..end.max(first)
}

/// Shape `index`, a line, as the line pass reads it; an error if it is too
/// long for one invocation within `budget` loop iterations.
pub(super) fn gpu_line(
    index: usize,
    line: &Line,
    lines_as: Option<LineAlgorithm>,
    budget: u64,
) -> GpuResult<GpuLine> {
    let cost = line_iterations(line.from, line.to);
    if cost > budget {
        return Err(GpuError::Limit(format!(
            "shape {index}, a line from {:?} to {:?}, is too long for the compute path: up to {cost} loop iterations in one invocation, more than the {budget} it may run (lavapipe cuts loops after 65535)",
            line.from, line.to
        )));
    }
    Ok(GpuLine {
        from: line.from,
        to: line.to,
        algorithm: lines_as.unwrap_or(line.algorithm).code(),
        id: index as u32 + 1,
        pad: [0; 2],
    })
}

fn flatten(
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
    budget: u64,
    routing: &Routing,
) -> GpuResult<Batches> {
    let max_points = scene
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Polygon(p) => Some(p.points.len() as u64),
            Shape::Line(_) | Shape::Circle(_) => None,
        })
        .max()
        .unwrap_or(0);
    let band = rows_per_item(max_points, budget);
    let mut b = Batches {
        lines: Vec::new(),
        circles: Vec::new(),
        polygons: Vec::new(),
        points: Vec::new(),
        items: Vec::new(),
        tiles: Vec::new(),
        colors: vec![pack(scene.background)],
    };
    let clip = scene.clip_rect();
    let tile = tile_shape(budget);
    for (index, shape) in scene.shapes.iter().enumerate() {
        let id = index as u32 + 1;
        match shape {
            Shape::Line(line) => {
                b.colors.push(pack(line.color));
                b.lines.push(gpu_line(index, line, lines_as, budget)?);
            }
            Shape::Circle(c) => {
                b.colors.push(pack(c.color));
                b.circles.push(gpu_circle(index, c, budget)?);
            }
            Shape::Polygon(poly) => {
                b.colors.push(pack(poly.color));
                let Some(polygon) = push_polygon(&mut b.polygons, &mut b.points, poly, id) else {
                    continue;
                };
                if routing.per_triangle(&poly.points) {
                    push_tiles(&mut b.tiles, polygon, &poly.points, clip, tile);
                    continue;
                }
                push_items(
                    &mut b.items,
                    polygon,
                    &poly.points,
                    band,
                    scene.width,
                    scene.height,
                );
            }
        }
    }
    order_tiles(&mut b.tiles, routing.order);
    Ok(b)
}

/// Appends `poly` (scene id `id`) and its points; its index among the
/// polygons, or None for fewer than 3 points, which cover nothing (its
/// colour slot is the caller's).
pub(super) fn push_polygon(
    polygons: &mut Vec<GpuPolygon>,
    points: &mut Vec<[i32; 2]>,
    poly: &Polygon,
    id: u32,
) -> Option<u32> {
    if poly.points.len() < 3 {
        return None;
    }
    let index = polygons.len() as u32;
    polygons.push(GpuPolygon {
        first_point: points.len() as u32,
        point_count: poly.points.len() as u32,
        rule: poly.rule.code(),
        id,
    });
    points.extend_from_slice(&poly.points);
    Some(index)
}

pub struct ComputeRaster {
    lines: Pipeline,
    circles: Pipeline,
    polygons: Pipeline,
    /// The per-triangle pass, when the routing sends triangles there.
    triangles: Option<Pipeline>,
    resolve: Pipeline,
    routing: Routing,
    /// The flattened scene, resident while it is unchanged.
    inputs: [Resident; 7],
    ids: Scratch,
    completion: Option<Completion>,
    pool: FramePool,
    /// Loop iterations one invocation may run (LOOP_BUDGET; other values
    /// only to test that truncation is detected).
    pub(crate) loop_budget: u64,
    /// Passes of the completion sentinel (SENTINEL_PASSES; likewise).
    pub(crate) sentinel_passes: u32,
}

impl ComputeRaster {
    pub fn new(gpu: &Gpu, routing: Routing) -> GpuResult<ComputeRaster> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<Push>() as u32;
        let lines = pipeline::compute(gpu, &spirv("raster_lines.comp")?, &[sb, sb, sb], push)?;
        let polygons = match pipeline::compute(
            gpu,
            &spirv("raster_polygons.comp")?,
            &[sb, sb, sb, sb, sb],
            push,
        ) {
            Ok(p) => p,
            Err(e) => {
                lines.destroy(gpu);
                return Err(e);
            }
        };
        let circles = match spirv("raster_circles.comp")
            .and_then(|code| pipeline::compute(gpu, &code, &[sb, sb, sb], push))
        {
            Ok(p) => p,
            Err(e) => {
                lines.destroy(gpu);
                polygons.destroy(gpu);
                return Err(e);
            }
        };
        let resolve = match pipeline::compute(
            gpu,
            &spirv("resolve.comp")?,
            &[sb, sb, vk::DescriptorType::STORAGE_IMAGE],
            push,
        ) {
            Ok(p) => p,
            Err(e) => {
                lines.destroy(gpu);
                polygons.destroy(gpu);
                circles.destroy(gpu);
                return Err(e);
            }
        };
        let triangles = if routing.uses_triangle_pass() {
            match spirv("raster_triangles.comp")
                .and_then(|code| pipeline::compute(gpu, &code, &[sb, sb, sb, sb, sb], push))
            {
                Ok(p) => Some(p),
                Err(e) => {
                    lines.destroy(gpu);
                    polygons.destroy(gpu);
                    circles.destroy(gpu);
                    resolve.destroy(gpu);
                    return Err(e);
                }
            }
        } else {
            None
        };
        let sb = vk::BufferUsageFlags::STORAGE_BUFFER;
        Ok(ComputeRaster {
            lines,
            circles,
            polygons,
            triangles,
            resolve,
            routing,
            inputs: [
                Resident::new("compute lines", sb),
                Resident::new("compute polygons", sb),
                Resident::new("compute points", sb),
                Resident::new("compute band items", sb),
                Resident::new("compute colours", sb),
                Resident::new("compute triangle tiles", sb),
                Resident::new("compute circles", sb),
            ],
            ids: Scratch::new("compute id buffer", sb | vk::BufferUsageFlags::TRANSFER_DST),
            completion: None,
            pool: FramePool::default(),
            loop_budget: LOOP_BUDGET,
            sentinel_passes: SENTINEL_PASSES,
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        for r in self.inputs {
            r.destroy(gpu);
        }
        self.ids.destroy(gpu);
        if let Some(c) = self.completion {
            c.destroy(gpu);
        }
        self.pool.destroy(gpu);
        self.lines.destroy(gpu);
        self.circles.destroy(gpu);
        self.polygons.destroy(gpu);
        if let Some(t) = self.triangles {
            t.destroy(gpu);
        }
        self.resolve.destroy(gpu);
    }

    /// Draws `scene` into the context's target. `lines_as` overrides
    /// every line's algorithm (used to compare with the graphics path,
    /// which has only Bresenham lines).
    pub fn render(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        if self.routing.uses_triangle_pass() {
            check_target(scene.width, scene.height)?;
        }
        let batches = flatten(scene, lines_as, self.loop_budget, &self.routing)?;
        for (resident, bytes) in self.inputs.iter_mut().zip([
            bytemuck::cast_slice::<_, u8>(&batches.lines),
            bytemuck::cast_slice(&batches.polygons),
            bytemuck::cast_slice(&batches.points),
            bytemuck::cast_slice(&batches.items),
            bytemuck::cast_slice(&batches.colors),
            bytemuck::cast_slice(&batches.tiles),
            bytemuck::cast_slice(&batches.circles),
        ]) {
            cx.hold(resident, bytes)?;
        }
        let rows = slice_rows(gpu, scene.width, scene.height, 4);
        self.ids
            .ensure(gpu, u64::from(rows) * u64::from(scene.width) * 4)?;
        Completion::reuse(
            &mut self.completion,
            gpu,
            &["lines", "polygons", "triangles", "circles"],
            self.sentinel_passes,
        )?;
        self.pool.begin(gpu, 5)?;
        self.record_and_run(cx, scene, &batches)
    }

    fn record_and_run(
        &self,
        cx: &mut Context,
        scene: &Scene2D,
        batches: &Batches,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let completion = self.completion.as_ref().expect("made by render");
        let pool = self.pool.current();
        let target = cx.target;
        let [lines, polygons, points, items, colors, tiles, circles] =
            self.inputs.each_ref().map(Resident::buffer);
        let ids = self.ids.buffer();
        let line_set = pool.set(
            gpu,
            self.lines.set_layout,
            &[
                Resource::Buffer(lines),
                Resource::Buffer(ids),
                completion.resource(),
            ],
        )?;
        let circle_set = pool.set(
            gpu,
            self.circles.set_layout,
            &[
                Resource::Buffer(circles),
                Resource::Buffer(ids),
                completion.resource(),
            ],
        )?;
        let poly_set = pool.set(
            gpu,
            self.polygons.set_layout,
            &[
                Resource::Buffer(polygons),
                Resource::Buffer(points),
                Resource::Buffer(items),
                Resource::Buffer(ids),
                completion.resource(),
            ],
        )?;
        let tri_set = match &self.triangles {
            Some(t) => Some(pool.set(
                gpu,
                t.set_layout,
                &[
                    Resource::Buffer(polygons),
                    Resource::Buffer(points),
                    Resource::Buffer(tiles),
                    Resource::Buffer(ids),
                    completion.resource(),
                ],
            )?),
            None => None,
        };
        let (w, h) = (scene.width, scene.height);
        let rows = slice_rows(gpu, w, h, 4);
        let frame = IdFrame {
            ids,
            resolve: &self.resolve,
            resolve_set: IdFrame::resolve_set(gpu, pool, &self.resolve, ids, colors, target)?,
            width: w,
            height: h,
            rows,
            clip: scene.clip_rect(),
        };
        // start, six passes per slice, readback
        cx.timer.ensure_capacity(gpu, 2 + 6 * h.div_ceil(rows))?;
        let stage = vk::ShaderStageFlags::COMPUTE;
        let max_groups = gpu.info.max_compute_work_group_count;
        cx.submit(|cmd, timer| {
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            color_to_compute(gpu, cmd, target);
            frame.record_slices(gpu, cmd, timer, |timer, row0| {
                let tri_pass = self
                    .triangles
                    .as_ref()
                    .zip(tri_set)
                    .map(|(p, set)| (p, set, batches.tiles.len() as u32, "triangles"));
                for (pipe, set, count, label) in [
                    (&self.lines, line_set, batches.lines.len() as u32, "lines"),
                    (
                        &self.polygons,
                        poly_set,
                        batches.items.len() as u32,
                        "polygons",
                    ),
                    (
                        &self.circles,
                        circle_set,
                        batches.circles.len() as u32,
                        "circles",
                    ),
                ]
                .into_iter()
                .chain(tri_pass)
                {
                    pipe.bind(gpu, cmd, Some(set));
                    pipe.push(gpu, cmd, stage, &frame.push(count, row0));
                    dispatch_1d(gpu, cmd, count.div_ceil(WORKGROUP_SIZE), max_groups[0]);
                    timer.mark(gpu, cmd, label)?;
                }
                Ok(())
            })?;
            completion.record_host_read(gpu, cmd);
            Ok(TargetUse {
                color: Access::COMPUTE_RW,
                ids: None,
            })
        })?;
        let slices = u64::from(h.div_ceil(rows));
        completion.check(&[
            slices * batches.lines.len() as u64,
            slices * batches.items.len() as u64,
            slices * batches.tiles.len() as u64,
            slices * batches.circles.len() as u64,
        ])?;
        Ok(merge_by_pass(cx.timer.passes(gpu)?))
    }
}

/// The skeleton of a 2D id-buffer frame, shared by the strategies that
/// draw into one: per slice of rows, clear the id buffer, run the
/// strategy's passes, then resolve each pixel's winning id to its colour.
pub(super) struct IdFrame<'a> {
    pub(super) ids: &'a Buffer,
    pub(super) resolve: &'a Pipeline,
    pub(super) resolve_set: vk::DescriptorSet,
    pub(super) width: u32,
    pub(super) height: u32,
    /// Rows per slice ([`slice_rows`]).
    pub(super) rows: u32,
    /// The scene's clip rectangle: x0, y0, x1, y1.
    pub(super) clip: [u32; 4],
}

impl IdFrame<'_> {
    /// The resolve pass's set: ids, colours by id, the target's colour.
    pub(super) fn resolve_set(
        gpu: &Gpu,
        pool: &DescriptorPool,
        resolve: &Pipeline,
        ids: &Buffer,
        colors: &Buffer,
        target: &Target,
    ) -> GpuResult<vk::DescriptorSet> {
        pool.set(
            gpu,
            resolve.set_layout,
            &[
                Resource::Buffer(ids),
                Resource::Buffer(colors),
                Resource::StorageImage(target.color.view),
            ],
        )
    }

    /// The push constants of a pass over `count` items in the slice from
    /// `row0`.
    pub(super) fn push(&self, count: u32, row0: u32) -> Push {
        let clip = self.clip;
        Push {
            width: self.width,
            height: self.height,
            count,
            slice_row0: row0,
            slice_rows: self.rows.min(self.height - row0),
            clip_min: clip[0] | clip[1] << 16,
            clip_max: clip[2] | clip[3] << 16,
            ..Push::zeroed()
        }
    }

    /// Records every slice; `passes(timer, row0)` records the strategy's
    /// passes of the slice from `row0` between the clear and the resolve.
    pub(super) fn record_slices(
        &self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        timer: &mut Timer,
        mut passes: impl FnMut(&mut Timer, u32) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let d = &gpu.device;
        let (transfer, compute) = (Access::TRANSFER_WRITE_BUFFER, Access::COMPUTE_RW_BUFFER);
        let mut row0 = 0;
        while row0 < self.height {
            // SAFETY: recording state; `ids` is a transfer destination and
            // the previous slice's resolve is ordered before by the barrier.
            unsafe { d.cmd_fill_buffer(cmd, self.ids.raw, 0, vk::WHOLE_SIZE, 0) };
            barrier(d, cmd, &[memory_barrier(transfer, compute)], &[]);
            timer.mark(gpu, cmd, "clear")?;
            passes(timer, row0)?;
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            let push = self.push(0, row0);
            self.resolve.bind(gpu, cmd, Some(self.resolve_set));
            self.resolve
                .push(gpu, cmd, vk::ShaderStageFlags::COMPUTE, &push);
            dispatch_resolve(gpu, cmd, self.width, push.slice_rows);
            timer.mark(gpu, cmd, "resolve")?;
            row0 += self.rows;
            if row0 < self.height {
                barrier(d, cmd, &[memory_barrier(compute, transfer)], &[]);
            }
        }
        Ok(())
    }
}

/// Dispatches the bound resolve pipeline over a slice of `rows` rows.
pub(super) fn dispatch_resolve(gpu: &Gpu, cmd: vk::CommandBuffer, width: u32, rows: u32) {
    // SAFETY: recording state; the caller bound the resolve pipeline and set.
    unsafe {
        gpu.device.cmd_dispatch(
            cmd,
            width.div_ceil(WORKGROUP_SIZE),
            rows.div_ceil(RESOLVE_ROWS),
            1,
        )
    };
}

/// Makes the target's colour writable by compute shaders.
pub(super) fn color_to_compute(gpu: &Gpu, cmd: vk::CommandBuffer, target: &Target) {
    let image = image_barrier(
        target.color.raw,
        vk::ImageAspectFlags::COLOR,
        Access::NONE,
        Access::COMPUTE_RW,
    );
    barrier(&gpu.device, cmd, &[], &[image]);
}

/// Rows of the target one id-buffer slice holds: as many as one storage
/// buffer binding (maxStorageBufferRange) allows.
pub(super) fn slice_rows(gpu: &Gpu, width: u32, height: u32, bytes_per_pixel: u64) -> u32 {
    let per_row = u64::from(width) * bytes_per_pixel;
    let rows = u64::from(gpu.info.max_storage_buffer_range) / per_row.max(1);
    rows.clamp(1, u64::from(height.max(1))) as u32
}

/// Sums the times of passes that repeat once per slice.
pub(super) fn merge_by_pass(passes: Vec<PassTime>) -> Vec<PassTime> {
    let mut merged: Vec<PassTime> = Vec::new();
    for p in passes {
        match merged.iter_mut().find(|m| m.pass == p.pass) {
            Some(m) => m.ms += p.ms,
            None => merged.push(p),
        }
    }
    merged
}

/// Dispatches `groups` workgroups along x, in chunks within the device limit
/// (the shaders see the true index through the dispatch base).
pub(super) fn dispatch_1d(gpu: &Gpu, cmd: vk::CommandBuffer, groups: u32, max_groups: u32) {
    let mut base = 0;
    while base < groups {
        let n = (groups - base).min(max_groups);
        // SAFETY: recording state; the pipeline was created with DISPATCH_BASE.
        unsafe { gpu.device.cmd_dispatch_base(cmd, base, 0, 0, n, 1, 1) };
        base += n;
    }
}

/// The classic compute strategy: lines one invocation each, polygons by
/// bands of scanlines, 3D through the visibility buffer (`compute_mesh`).
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "compute",
        about: "compute shaders: DDA/Bresenham lines one invocation each, scanline fill with edge coherence per band of rows, 3D by a 64-bit depth|id visibility buffer",
        draws: Draws::EVERYTHING,
        runs: Runs::Device,
    },
    make: |gpu| with_routing(gpu, Routing::SCANLINE),
};

/// The compute strategy whose triangles `routing` splits between the
/// scanline and the per-triangle passes (`per-triangle` and `hybrid` are
/// this with their routings).
pub fn with_routing(gpu: &Gpu, routing: Routing) -> GpuResult<Box<dyn RasterStrategy>> {
    with_mesh(gpu, ComputeRaster::new(gpu, routing)?, routing)
}

/// A 2D renderer that pairs with [`ComputeMesh`] for 3D into a strategy.
pub(super) trait FlatPath: Send {
    fn render(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>>;
    fn set_limits(&mut self, loop_budget: u64, sentinel_passes: u32);
    fn destroy(self, gpu: &Gpu);
}

impl FlatPath for ComputeRaster {
    fn render(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>> {
        ComputeRaster::render(self, cx, scene, lines_as)
    }

    fn set_limits(&mut self, loop_budget: u64, sentinel_passes: u32) {
        self.loop_budget = loop_budget;
        self.sentinel_passes = sentinel_passes;
    }

    fn destroy(self, gpu: &Gpu) {
        ComputeRaster::destroy(self, gpu);
    }
}

/// `flat` for 2D jobs and a [`ComputeMesh`] with `routing` for 3D ones;
/// `flat` is destroyed if the mesh path cannot be made.
pub(super) fn with_mesh<F: FlatPath + 'static>(
    gpu: &Gpu,
    flat: F,
    routing: Routing,
) -> GpuResult<Box<dyn RasterStrategy>> {
    match ComputeMesh::new(gpu, routing) {
        Ok(mesh) => Ok(Box::new(WithMesh { flat, mesh })),
        Err(e) => {
            flat.destroy(gpu);
            Err(e)
        }
    }
}

struct WithMesh<F> {
    flat: F,
    mesh: ComputeMesh,
}

impl<F: FlatPath> RasterStrategy for WithMesh<F> {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        Ok(Drawn::Target(match job {
            Job::Flat { scene, lines_as } => self.flat.render(cx, scene, *lines_as)?,
            Job::Mesh(m) => self.mesh.render(cx, m)?,
        }))
    }

    fn set_limits_for_tests(&mut self, loop_budget: u64, sentinel_passes: u32) {
        self.flat.set_limits(loop_budget, sentinel_passes);
        self.mesh.sentinel_passes = sentinel_passes;
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        self.mesh.destroy(gpu);
        self.flat.destroy(gpu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_half_open_at_pixel_centres() {
        // y from 1.5 px (a centre, inclusive) to 4.5 px (exclusive): rows 1..4
        assert_eq!(covered_rows(384, 1152, 100), 1..4);
        // just below a centre excludes it
        assert_eq!(covered_rows(385, 1152, 100), 2..4);
        assert_eq!(covered_rows(-10_000, 10_000, 8), 0..8);
        assert_eq!(covered_rows(5000, 6000, 8), 8..8);
    }

    /// Loop passes of one SIMD vector running `lanes` polygon work items,
    /// simulated on the polygons themselves: the loops of scanline.glsl and
    /// raster_polygons.comp (set-up, rows, active edges, insertion shifts,
    /// spans, the row's fill, the sentinel) as llvmpipe runs them: a loop
    /// runs until its last lane is done plus one exit pass, and is entered
    /// once per pass of the loop around it, even by lanes with nothing to do.
    fn vector_passes(lanes: &[(&[[i32; 2]], [u32; 4])], width: u32, height: u32) -> u64 {
        use crate::raster::cpu::polygon::Edge;
        // per lane: set-up iterations, then per row (crossings in edge
        // order, or None for an inactive edge; fill iterations)
        struct Row {
            crossings: Vec<Option<i64>>,
            first: u64,
            rest: u64,
        }
        type Lane = (u64, Vec<Row>);
        let traces: Vec<Lane> = lanes
            .iter()
            .map(|&(pts, [_, row0, row1, col0])| {
                let n = pts.len();
                let mut edges: Vec<Edge> = (0..n)
                    .filter_map(|i| Edge::new(pts[i], pts[(i + 1) % n], i64::from(row0)))
                    .filter(|e| e.row < i64::from(row1))
                    .collect();
                let mut rows = Vec::new();
                for row in row0..row1.min(height) {
                    let mut crossings = Vec::new();
                    let mut active = Vec::new();
                    for e in edges.iter_mut() {
                        if i64::from(row) < e.row || i64::from(row) >= e.end {
                            crossings.push(None);
                            continue;
                        }
                        crossings.push(Some(e.x));
                        active.push((e.x, e.winding));
                        e.step();
                    }
                    let (lo, hi) = (i64::from(col0), i64::from(col0 + FILL_CHUNK));
                    let mut widths = Vec::new();
                    let mut spans = |a: i32, b: i32| {
                        let (a, b) = (i64::from(a).max(lo), i64::from(b).min(hi));
                        if a < b {
                            widths.push((b - a) as u64);
                        }
                    };
                    crate::raster::cpu::polygon::scanline_spans(
                        &mut active,
                        crate::scene::FillRule::EvenOdd,
                        width,
                        &mut spans,
                    );
                    let first = widths.first().copied().unwrap_or(0);
                    let rest = widths.iter().skip(1).map(|w| w + 1).sum();
                    rows.push(Row {
                        crossings,
                        first,
                        rest,
                    });
                }
                (n as u64, rows)
            })
            .collect();
        let max = |f: &dyn Fn(&Lane) -> Option<u64>| traces.iter().filter_map(f).max().unwrap_or(0);
        let mut passes = max(&|t| Some(t.0)) + 1;
        let rows = max(&|t| Some(t.1.len() as u64));
        for r in 0..=rows as usize {
            passes += 1;
            let edges = max(&|t| t.1.get(r).map(|row| row.crossings.len() as u64));
            passes += edges + 1;
            for j in 0..=edges as usize {
                // shifts: crossings inserted earlier in this row that lie
                // strictly right of this one
                let shifts = max(&|t| {
                    let row = t.1.get(r)?;
                    let x = (*row.crossings.get(j)?)?;
                    Some(
                        row.crossings[..j]
                            .iter()
                            .flatten()
                            .filter(|&&c| c > x)
                            .count() as u64,
                    )
                });
                passes += shifts + 1;
            }
            passes += max(&|t| {
                t.1.get(r)
                    .map(|row| row.crossings.iter().flatten().count() as u64)
            }) + 1;
            passes += max(&|t| t.1.get(r).map(|row| row.first)) + 1;
            passes += max(&|t| t.1.get(r).map(|row| row.rest)) + 1;
        }
        passes + u64::from(SENTINEL_PASSES) + 1
    }

    const F: i32 = crate::constants::FIXED_ONE;

    /// A polygon whose every row from y0 to y1 crosses vertical edges at
    /// `xs`, visited in the order given (horizontal edges join them).
    fn zigzag(xs: &[i32], y0: i32, y1: i32) -> Vec<[i32; 2]> {
        let mut pts = Vec::new();
        for (k, &x) in xs.iter().enumerate() {
            let (a, b) = if k % 2 == 0 { (y0, y1) } else { (y1, y0) };
            pts.push([x * F, a * F]);
            pts.push([x * F, b * F]);
        }
        pts
    }

    /// Every item of `polys` (sized as `flatten` sizes them), in vectors of
    /// eight as dispatched, and the eight costliest items in one vector: the
    /// largest loop-pass count of any vector, and the bound for the scene.
    fn worst_vector(polys: &[Vec<[i32; 2]>], width: u32, height: u32, budget: u64) -> (u64, u64) {
        let n = polys.iter().map(|p| p.len() as u64).max().unwrap();
        let band = rows_per_item(n, budget);
        let mut items = Vec::new();
        for (i, p) in polys.iter().enumerate() {
            push_items(&mut items, i as u32, p, band, width, height);
        }
        let lanes: Vec<_> = items
            .iter()
            .map(|&it| (polys[it[0] as usize].as_slice(), it))
            .collect();
        let mut worst = lanes
            .chunks(8)
            .map(|v| vector_passes(v, width, height))
            .max()
            .unwrap();
        let mut alone: Vec<_> = lanes
            .iter()
            .map(|&l| (vector_passes(&[l], width, height), l))
            .collect();
        alone.sort_by_key(|a| std::cmp::Reverse(a.0));
        let costliest: Vec<_> = alone.iter().take(8).map(|a| a.1).collect();
        worst = worst.max(vector_passes(&costliest, width, height));
        (worst, item_iterations(n, u64::from(band)))
    }

    #[test]
    fn work_items_stay_within_lavapipes_loop_limit() {
        const LIMIT: u64 = 65_535;
        let (w, h) = (8192u32, 40u32);
        let wide = |x0: i32| {
            vec![
                [x0 * F, 0],
                [(x0 + 4096) * F, 0],
                [(x0 + 4096) * F, 40 * F],
                [x0 * F, 40 * F],
            ]
        };
        let tiny = |x: i32| vec![[x * F, 2 * F], [(x + 1) * F, 2 * F], [x * F, 3 * F]];
        // 128 vertical edges, visited right to left: every crossing is
        // inserted before all the earlier ones (insertion sort's worst)
        let right_to_left: Vec<i32> = (0..128).map(|k| 8000 - 60 * k).collect();
        // spans of 1 pixel, then one wide span at crossing 2k
        let comb = |k: i32| {
            let mut xs: Vec<i32> = (0..2 * k).map(|j| 1 + j).collect();
            xs.extend([2 * k + 1, 4095]);
            zigzag(&xs, 0, 40)
        };
        let scenes: Vec<(&str, Vec<Vec<[i32; 2]>>)> = vec![
            (
                "wide quads and tiny triangles",
                vec![wide(0), tiny(5), wide(4096), tiny(9), wide(100)],
            ),
            ("combs", (0..8).map(comb).collect()),
            (
                "most points, worst insertion, with combs and tiny ones",
                vec![
                    zigzag(&right_to_left, 0, 40),
                    tiny(3),
                    comb(7),
                    wide(0),
                    comb(2),
                    tiny(4000),
                ],
            ),
        ];
        for (name, polys) in &scenes {
            let (worst, bound) = worst_vector(polys, w, h, LOOP_BUDGET);
            assert!(worst <= LIMIT, "{name}: a vector runs {worst} loop passes");
            assert!(
                worst <= bound,
                "{name}: {worst} passes, more than the bound {bound}"
            );
        }
        // The simulation does see truncation: items of BAND_ROWS rows of a
        // full chunk run past the limit.
        let (worst, _) = worst_vector(&[wide(0)], w, h, u64::MAX);
        assert!(worst > LIMIT, "16 full rows: {worst} passes");
    }

    #[test]
    fn line_iterations_bound_the_pixels_and_minor_moves_of_every_algorithm() {
        use crate::raster::cpu::line::line_pixels;
        use crate::scene::{Line, LineAlgorithm};
        for (from, to) in [
            ([0, 0], [16383, 7]),
            ([-8192, 3], [24576, 0]),
            ([5, 9000], [1000, -8000]),
            ([0, 0], [4000, 4000]),
        ] {
            for algorithm in LineAlgorithm::ALL {
                let line = Line {
                    from,
                    to,
                    algorithm,
                    color: [255; 3],
                };
                let mut pixels = Vec::new();
                line_pixels(&line, &mut |x, y| pixels.push([x, y]));
                // one pass per pixel, one per unit move along the minor axis
                let major = usize::from(from[0].abs_diff(to[0]) < from[1].abs_diff(to[1]));
                let moves: u64 = pixels
                    .windows(2)
                    .map(|p| u64::from(p[0][1 - major].abs_diff(p[1][1 - major])))
                    .sum();
                let passes = pixels.len() as u64 + moves;
                let bound = line_iterations(from, to);
                assert!(
                    passes <= bound,
                    "{algorithm:?} {from:?} -> {to:?}: {passes} passes > {bound}"
                );
                assert!(
                    bound <= passes + 64,
                    "{algorithm:?}: the bound {bound} is loose"
                );
            }
        }
        // the longest lines the coordinates allow on a 16384-wide target fit
        assert!(line_iterations([-8192, 0], [24576, 7]) <= LOOP_BUDGET);
    }
}
