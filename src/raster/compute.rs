//! The compute strategy: compute shaders rasterize with integer arithmetic.
//!
//! Primitives run in parallel, yet scene order is kept: every covered pixel
//! takes `atomicMax` of the primitive's 1-based scene index in an id buffer,
//! so the latest primitive wins whatever order the invocations run in. A
//! resolve pass then maps ids to colours in the target. Lines run one
//! invocation each; polygons one invocation per band of `BAND_ROWS`
//! scanlines, which sets its edges up once and steps them incrementally.

use ash::vk;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;

use super::{Frame, PassTime};
use crate::constants::{BAND_ROWS, FILL_CHUNK, FIXED_ONE, LOOP_BUDGET, WORKGROUP_SIZE};
use crate::gpu::buffer::Buffer;
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::shader::spirv;
use crate::gpu::sync::{barrier, image_barrier, memory_barrier, Access};
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuResult};
use crate::scene::{LineAlgorithm, Scene2D, Shape};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GpuLine {
    from: [i32; 2],
    to: [i32; 2],
    algorithm: u32,
    id: u32,
    pad: [u32; 2],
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
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    items: Vec<[u32; 4]>,
    colors: Vec<u32>,
}

fn pack([r, g, b]: [u8; 3]) -> u32 {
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

/// Rows per polygon work item, the same for the whole dispatch: lanes of one
/// SIMD vector share lavapipe's loop counter, so every item is bounded by the
/// worst polygon. Per row an item runs at most: the active-edge loop (n),
/// insertion-sort shifts (n(n-1)/2), the span loop (n) and the fill loop
/// (FILL_CHUNK); set-up runs the edge loop once more.
pub(super) fn rows_per_item(max_points: u64) -> u32 {
    let n = max_points;
    let per_row = 2 * n + n * n.saturating_sub(1) / 2 + u64::from(FILL_CHUNK) + 1;
    let rows = LOOP_BUDGET.saturating_sub(n) / per_row;
    rows.clamp(1, u64::from(BAND_ROWS)) as u32
}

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
fn covered_columns(points: &[[i32; 2]], width: u32) -> std::ops::Range<u32> {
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

fn flatten(scene: &Scene2D, lines_as: Option<LineAlgorithm>) -> Batches {
    let max_points = scene
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Polygon(p) => Some(p.points.len() as u64),
            Shape::Line(_) => None,
        })
        .max()
        .unwrap_or(0);
    let band = rows_per_item(max_points);
    let mut b = Batches {
        lines: Vec::new(),
        polygons: Vec::new(),
        points: Vec::new(),
        items: Vec::new(),
        colors: vec![pack(scene.background)],
    };
    for (index, shape) in scene.shapes.iter().enumerate() {
        let id = index as u32 + 1;
        match shape {
            Shape::Line(line) => {
                b.colors.push(pack(line.color));
                b.lines.push(GpuLine {
                    from: line.from,
                    to: line.to,
                    algorithm: lines_as.unwrap_or(line.algorithm).code(),
                    id,
                    pad: [0; 2],
                });
            }
            Shape::Polygon(poly) => {
                b.colors.push(pack(poly.color));
                if poly.points.len() < 3 {
                    continue;
                }
                let polygon = b.polygons.len() as u32;
                b.polygons.push(GpuPolygon {
                    first_point: b.points.len() as u32,
                    point_count: poly.points.len() as u32,
                    rule: poly.rule.code(),
                    id,
                });
                b.points.extend_from_slice(&poly.points);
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
    b
}

pub struct ComputeRaster {
    lines: Pipeline,
    polygons: Pipeline,
    resolve: Pipeline,
}

impl ComputeRaster {
    pub fn new(gpu: &Gpu) -> GpuResult<ComputeRaster> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let push = std::mem::size_of::<Push>() as u32;
        let lines = pipeline::compute(gpu, &spirv("raster_lines.comp")?, &[sb, sb], push)?;
        let polygons = match pipeline::compute(
            gpu,
            &spirv("raster_polygons.comp")?,
            &[sb, sb, sb, sb],
            push,
        ) {
            Ok(p) => p,
            Err(e) => {
                lines.destroy(gpu);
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
                return Err(e);
            }
        };
        Ok(ComputeRaster {
            lines,
            polygons,
            resolve,
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.lines.destroy(gpu);
        self.polygons.destroy(gpu);
        self.resolve.destroy(gpu);
    }

    /// Renders `scene` into `target`. `lines_as` overrides every line's
    /// algorithm (used to compare with the graphics path, which has only
    /// Bresenham lines).
    pub fn render(
        &self,
        gpu: &Gpu,
        submitter: &mut Submitter,
        timer: &mut Timer,
        target: &Target,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Frame> {
        let batches = flatten(scene, lines_as);
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut buffers: Vec<Buffer> = Vec::new();
        let result = (|| {
            for (name, bytes) in [
                (
                    "compute lines",
                    bytemuck::cast_slice::<_, u8>(&batches.lines),
                ),
                ("compute polygons", bytemuck::cast_slice(&batches.polygons)),
                ("compute points", bytemuck::cast_slice(&batches.points)),
                ("compute band items", bytemuck::cast_slice(&batches.items)),
                ("compute colours", bytemuck::cast_slice(&batches.colors)),
            ] {
                buffers.push(Buffer::with_data(gpu, name, bytes, usage)?);
            }
            let rows = slice_rows(gpu, scene.width, scene.height, 4);
            buffers.push(Buffer::new(
                gpu,
                "compute id buffer",
                u64::from(rows) * u64::from(scene.width) * 4,
                usage | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?);
            let pool = DescriptorPool::new(gpu, 3)?;
            let r = self.record_and_run(
                gpu, submitter, timer, target, scene, &batches, &buffers, &pool,
            );
            pool.destroy(gpu);
            r
        })();
        for b in buffers {
            b.destroy(gpu);
        }
        let passes = result?;
        Ok(Frame::new(target.read_image(), passes))
    }

    #[allow(clippy::too_many_arguments)]
    fn record_and_run(
        &self,
        gpu: &Gpu,
        submitter: &mut Submitter,
        timer: &mut Timer,
        target: &Target,
        scene: &Scene2D,
        batches: &Batches,
        buffers: &[Buffer],
        pool: &DescriptorPool,
    ) -> GpuResult<Vec<PassTime>> {
        let [lines, polygons, points, items, colors, ids] = buffers else {
            unreachable!("six buffers")
        };
        let line_set = pool.set(
            gpu,
            self.lines.set_layout,
            &[Resource::Buffer(lines), Resource::Buffer(ids)],
        )?;
        let poly_set = pool.set(
            gpu,
            self.polygons.set_layout,
            &[
                Resource::Buffer(polygons),
                Resource::Buffer(points),
                Resource::Buffer(items),
                Resource::Buffer(ids),
            ],
        )?;
        let resolve_set = pool.set(
            gpu,
            self.resolve.set_layout,
            &[
                Resource::Buffer(ids),
                Resource::Buffer(colors),
                Resource::StorageImage(target.color.view),
            ],
        )?;
        let (w, h) = (scene.width, scene.height);
        let rows = slice_rows(gpu, w, h, 4);
        // start, four passes per slice, readback
        timer.ensure_capacity(gpu, 2 + 4 * h.div_ceil(rows))?;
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
        let max_groups = gpu.info.max_compute_work_group_count;
        let clip = scene.clip_rect();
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
            let mut row0 = 0;
            while row0 < h {
                let push = |count| Push {
                    width: w,
                    height: h,
                    count,
                    slice_row0: row0,
                    slice_rows: rows.min(h - row0),
                    background: 0,
                    clip_min: clip[0] | clip[1] << 16,
                    clip_max: clip[2] | clip[3] << 16,
                    ..Push::zeroed()
                };
                // SAFETY: recording state; `ids` is a transfer destination and
                // the previous slice's resolve is ordered before by the barrier.
                unsafe { d.cmd_fill_buffer(cmd, ids.raw, 0, vk::WHOLE_SIZE, 0) };
                barrier(d, cmd, &[memory_barrier(transfer, compute)], &[]);
                timer.mark(gpu, cmd, "clear")?;
                for (pipe, set, count, label) in [
                    (&self.lines, line_set, batches.lines.len() as u32, "lines"),
                    (
                        &self.polygons,
                        poly_set,
                        batches.items.len() as u32,
                        "polygons",
                    ),
                ] {
                    pipe.bind(gpu, cmd, Some(set));
                    pipe.push(gpu, cmd, stage, &push(count));
                    dispatch_1d(gpu, cmd, count.div_ceil(WORKGROUP_SIZE), max_groups[0]);
                    timer.mark(gpu, cmd, label)?;
                }
                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                self.resolve.bind(gpu, cmd, Some(resolve_set));
                self.resolve.push(gpu, cmd, stage, &push(0));
                // SAFETY: recording state; bound compute pipeline and set.
                unsafe { d.cmd_dispatch(cmd, w.div_ceil(8), push(0).slice_rows.div_ceil(8), 1) };
                timer.mark(gpu, cmd, "resolve")?;
                row0 += rows;
                if row0 < h {
                    barrier(d, cmd, &[memory_barrier(compute, transfer)], &[]);
                }
            }
            target.record_readback(gpu, cmd, Access::COMPUTE_RW);
            timer.mark(gpu, cmd, "readback")?;
            Ok(())
        })?;
        Ok(merge_by_pass(timer.passes(gpu)?))
    }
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

#[cfg(test)]
mod tests {
    use super::{covered_rows, rows_per_item};

    #[test]
    fn rows_are_half_open_at_pixel_centres() {
        // y from 1.5 px (a centre, inclusive) to 4.5 px (exclusive): rows 1..4
        assert_eq!(covered_rows(384, 1152, 100), 1..4);
        // just below a centre excludes it
        assert_eq!(covered_rows(385, 1152, 100), 2..4);
        assert_eq!(covered_rows(-10_000, 10_000, 8), 0..8);
        assert_eq!(covered_rows(5000, 6000, 8), 8..8);
    }

    #[test]
    fn work_items_stay_within_lavapipes_loop_limit() {
        for n in [0, 3, 4, 16, 64, 128, 256] {
            let rows = u64::from(rows_per_item(n));
            let per_row = 2 * n + n * n.saturating_sub(1) / 2 + u64::from(super::FILL_CHUNK) + 1;
            assert!(rows >= 1);
            assert!(n + rows * per_row <= 65_535, "{n} points: {rows} rows");
        }
        assert_eq!(rows_per_item(3), 14);
    }
}
