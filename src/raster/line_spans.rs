//! The `spans` strategy: lines cut into spans that threads share.
//!
//! The `compute` strategy draws each line with one invocation, so a SIMD
//! vector costs as much as its longest line and one long line keeps a
//! thread busy alone. Here a set-up pass runs the (heavy, lavapipe-exact)
//! line set-up once per line and stores its state at step 0; then every
//! span of `LINE_SPAN` steps is an invocation of its own that resumes the
//! line at its first step and plots exactly the pixels the sequential
//! algorithm plots there (`shaders/line_spans.comp` says how each
//! algorithm is resumed: in closed form with 64-bit integers for the two
//! Bresenhams; from a stored state for the f32 ones, whose accumulation has
//! no closed form that repeats it bit for bit, so the set-up pass steps
//! those lines sequentially, arithmetic only, and the spans plot them).
//!
//! Balance: the host sorts lines and spans by algorithm and cost (a
//! counting sort), so the lanes of a SIMD vector take the same branches and
//! finish together, and the shaders read the sorted list in an interleaved
//! workgroup order (`LINE_STRIDE`), so each contiguous block of workgroups
//! that lavapipe gives one thread holds an even share of every kind of
//! work. Spans whose major-axis range misses the clip rectangle are not
//! dispatched at all.
//!
//! Polygons, scene order and colours are the `compute` strategy's: the
//! same scanline pass and resolve pass, into the same kind of id buffer
//! (`atomicMax` of 1-based scene ids), within the same frame. Meshes are
//! delegated to the compute visibility-buffer path.

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::completion::{Completion, SENTINEL_PASSES};
use super::compute::{
    color_to_compute, dispatch_1d, merge_by_pass, pack, push_items, push_polygon, rows_per_item,
    slice_rows, with_mesh, FlatPath, GpuPolygon, IdFrame, Push, LINE_SET_UP_ITERATIONS,
};
use super::per_triangle::Routing;
use super::strategy::{Context, Draws, Lines, Registration, Runs, StrategyInfo, TargetUse};
use super::PassTime;
use crate::constants::{LINE_SPAN, LINE_STRIDE, LOOP_BUDGET, WORKGROUP_SIZE};
use crate::gpu::buffer::Buffer;
use crate::gpu::descriptors::{DescriptorPool, Resource};
use crate::gpu::pipeline::{self, Pipeline};
use crate::gpu::resident::{Resident, Scratch};
use crate::gpu::sync::{barrier, memory_barrier, Access};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::{Line, LineAlgorithm, Scene2D, Shape};

/// Mirrors `SpanLine` in `shaders/include/line_spans.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct SpanLine {
    from: [i32; 2],
    to: [i32; 2],
    algorithm: u32,
    id: u32,
    /// Its spans' start slots: `first_span .. first_span + spans`.
    first_span: u32,
    spans: u32,
}
const _: () = assert!(std::mem::size_of::<SpanLine>() == 32);

/// Mirrors `LineState` in `shaders/include/line.glsl` (std430), which the
/// set-up pass stores per line; the host only needs its size.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct LineState {
    planes: [i64; 6],
    ints: [i32; 7],
    floats: [f32; 2],
    pad: u32,
}
const _: () = assert!(std::mem::size_of::<LineState>() == 88);

/// Steps (pixels) a line may plot, at most: `dmaj`, the half-open major
/// extent, for every algorithm but lavapipe's walk, whose shifted ends may
/// each reach half a pixel further (`lavapipe_line_planes`), one pixel more
/// in all. The set-up pass checks the true count against this and fails
/// the render (no completion) if it were ever exceeded.
fn step_capacity(line: &Line, algorithm: LineAlgorithm) -> u32 {
    let dmaj = line.from[0]
        .abs_diff(line.to[0])
        .max(line.from[1].abs_diff(line.to[1]));
    match (algorithm, dmaj) {
        (_, 0) => 0,
        (LineAlgorithm::Bresenham, d) => d + 1,
        (_, d) => d,
    }
}

/// Loop iterations, at most, of a set-up invocation: the walk's set-up
/// loops (entered by a vector when any of its lanes is a walk), then, for
/// f32 lines, one pass per step and the loop's exit, and the sentinel.
fn setup_iterations(steps: u32) -> u64 {
    LINE_SET_UP_ITERATIONS + u64::from(steps) + 1 + u64::from(SENTINEL_PASSES) + 1
}

/// Loop iterations, at most, of a span invocation: a pixel per step, a
/// minor move per step (the walk's band; its slope is at most about 1)
/// and one more, the exit and the sentinel.
const SPAN_ITERATIONS: u64 = 2 * LINE_SPAN as u64 + 2 + SENTINEL_PASSES as u64 + 1;

/// The order the host hands out work: sorted by `key` (a counting sort,
/// keys below `keys`), so lanes of one vector do alike work.
fn order_by_key(keys: &[u32], keys_max: usize) -> Vec<u32> {
    let mut starts = vec![0u32; keys_max + 1];
    for &k in keys {
        starts[k as usize + 1] += 1;
    }
    for i in 1..starts.len() {
        starts[i] += starts[i - 1];
    }
    let mut order = vec![0u32; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        let slot = &mut starts[k as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    order
}

/// What the passes read, flattened from a scene.
struct Batches {
    lines: Vec<SpanLine>,
    /// Line indices in set-up order.
    order: Vec<u32>,
    /// (line, span within the line) in raster order.
    spans: Vec<[u32; 2]>,
    /// Span start slots (every line's spans, culled or not).
    slots: u32,
    polygons: Vec<GpuPolygon>,
    points: Vec<[i32; 2]>,
    items: Vec<[u32; 4]>,
    colors: Vec<u32>,
}

fn flatten(scene: &Scene2D, lines_as: Option<LineAlgorithm>, budget: u64) -> GpuResult<Batches> {
    let max_points = scene
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Polygon(p) => Some(p.points.len() as u64),
            Shape::Line(_) | Shape::Circle(_) => None,
        })
        .max()
        .unwrap_or(0);
    if SPAN_ITERATIONS > budget {
        return Err(GpuError::Limit(format!(
            "a span of {LINE_SPAN} pixels runs up to {SPAN_ITERATIONS} loop iterations, more than the {budget} an invocation may run"
        )));
    }
    let band = rows_per_item(max_points, budget);
    let clip = scene.clip_rect();
    let mut b = Batches {
        lines: Vec::new(),
        order: Vec::new(),
        spans: Vec::new(),
        slots: 0,
        polygons: Vec::new(),
        points: Vec::new(),
        items: Vec::new(),
        colors: vec![pack(scene.background)],
    };
    let span = LINE_SPAN as usize;
    // sort keys: algorithm-major, then longest (most spans / steps) first
    let mut line_keys = Vec::new();
    let mut span_keys = Vec::new();
    let mut max_spans = 0u32;
    for (index, shape) in scene.shapes.iter().enumerate() {
        let id = index as u32 + 1;
        match shape {
            Shape::Line(line) => {
                b.colors.push(pack(line.color));
                let algorithm = lines_as.unwrap_or(line.algorithm);
                let steps = step_capacity(line, algorithm);
                let f32_line = matches!(
                    algorithm,
                    LineAlgorithm::BresenhamFloat | LineAlgorithm::Dda
                );
                let cost = setup_iterations(if f32_line { steps } else { 0 });
                if cost > budget {
                    return Err(GpuError::Limit(format!(
                        "shape {index}, a line from {:?} to {:?}, is too long for the spans path: its set-up steps it in up to {cost} loop iterations, more than the {budget} one invocation may run (lavapipe cuts loops after 65535)",
                        line.from, line.to
                    )));
                }
                let spans = steps.div_ceil(LINE_SPAN);
                let line_index = b.lines.len() as u32;
                b.lines.push(SpanLine {
                    from: line.from,
                    to: line.to,
                    algorithm: algorithm.code(),
                    id,
                    first_span: b.slots,
                    spans,
                });
                b.slots += spans;
                max_spans = max_spans.max(spans);
                line_keys.push((algorithm.code(), spans));
                // The major coordinate of step k is from + smaj k exactly
                // (the walk's within one pixel of it): spans wholly outside
                // the clip along the major axis draw nothing.
                let (dx, dy) = (line.to[0] - line.from[0], line.to[1] - line.from[1]);
                let major = usize::from(dx.abs() < dy.abs());
                let smaj = if [dx, dy][major] < 0 { -1i64 } else { 1 };
                let (lo, hi) = (i64::from(clip[major]), i64::from(clip[major + 2]));
                for j in 0..spans as usize {
                    let first = (j * span) as i64;
                    let last = (((j + 1) * span).min(steps as usize) - 1) as i64;
                    let a = i64::from(line.from[major]) + smaj * first;
                    let z = i64::from(line.from[major]) + smaj * last;
                    if a.max(z) + 1 < lo || a.min(z) > hi {
                        continue;
                    }
                    b.spans.push([line_index, j as u32]);
                    let pixels = (last - first + 1) as u32;
                    span_keys.push(algorithm.code() * (LINE_SPAN + 1) + (LINE_SPAN - pixels));
                }
            }
            Shape::Circle(_) => {
                return Err(GpuError::Unsupported {
                    strategy: "spans",
                    reason: "draws no circles".into(),
                })
            }
            Shape::Polygon(poly) => {
                b.colors.push(pack(poly.color));
                let Some(polygon) = push_polygon(&mut b.polygons, &mut b.points, poly, id) else {
                    continue;
                };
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
    let keys: Vec<u32> = line_keys
        .iter()
        .map(|&(a, s)| a * (max_spans + 1) + (max_spans - s))
        .collect();
    b.order = order_by_key(&keys, 4 * (max_spans as usize + 1));
    let order = order_by_key(&span_keys, 4 * (span + 1));
    b.spans = order.iter().map(|&i| b.spans[i as usize]).collect();
    Ok(b)
}

/// Workgroups to dispatch for `count` items read in the interleaved order
/// of `line_spans.glsl`: a whole number of strata.
fn interleaved_groups(count: u32) -> u32 {
    count
        .div_ceil(WORKGROUP_SIZE)
        .div_ceil(LINE_STRIDE)
        .saturating_mul(LINE_STRIDE)
}

/// Binding resources: `list`'s buffers, then the completion counters.
fn with_completion<'a>(list: &[&'a Buffer], completion: &'a Completion) -> Vec<Resource<'a>> {
    let mut r: Vec<_> = list.iter().map(|&b| Resource::Buffer(b)).collect();
    r.push(completion.resource());
    r
}

/// Makes every pipeline of `specs`, or destroys those made and fails.
fn pipelines<const N: usize>(
    gpu: &Gpu,
    specs: [(&str, &[vk::DescriptorType]); N],
) -> GpuResult<[Pipeline; N]> {
    let push = std::mem::size_of::<Push>() as u32;
    let made = pipeline::compute_all(gpu, &specs.map(|(name, bindings)| (name, bindings, push)))?;
    Ok(made.try_into().unwrap_or_else(|_| unreachable!("N made")))
}

/// The 2D half of the strategy.
pub struct LineSpans {
    setup: Pipeline,
    spans: Pipeline,
    polygons: Pipeline,
    resolve: Pipeline,
    /// lines, set-up order, spans, polygons, points, band items, colours:
    /// resident while the scene is unchanged.
    inputs: [Resident; 7],
    states: Scratch,
    starts: Scratch,
    ids: Scratch,
    loop_budget: u64,
    sentinel_passes: u32,
}

impl LineSpans {
    pub fn new(gpu: &Gpu) -> GpuResult<LineSpans> {
        let sb = vk::DescriptorType::STORAGE_BUFFER;
        let img = vk::DescriptorType::STORAGE_IMAGE;
        let [setup, spans, polygons, resolve] = pipelines(
            gpu,
            [
                ("line_spans_setup.comp", &[sb; 5]),
                ("line_spans.comp", &[sb; 6]),
                ("raster_polygons.comp", &[sb; 5]),
                ("resolve.comp", &[sb, sb, img]),
            ],
        )?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        Ok(LineSpans {
            setup,
            spans,
            polygons,
            resolve,
            inputs: [
                Resident::new("spans lines", usage),
                Resident::new("spans set-up order", usage),
                Resident::new("spans list", usage),
                Resident::new("spans polygons", usage),
                Resident::new("spans points", usage),
                Resident::new("spans band items", usage),
                Resident::new("spans colours", usage),
            ],
            states: Scratch::new("spans line states", usage),
            starts: Scratch::new("spans start states", usage),
            ids: Scratch::new(
                "spans id buffer",
                usage | vk::BufferUsageFlags::TRANSFER_DST,
            ),
            loop_budget: LOOP_BUDGET,
            sentinel_passes: SENTINEL_PASSES,
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        for r in self.inputs {
            r.destroy(gpu);
        }
        self.states.destroy(gpu);
        self.starts.destroy(gpu);
        self.ids.destroy(gpu);
        self.setup.destroy(gpu);
        self.spans.destroy(gpu);
        self.polygons.destroy(gpu);
        self.resolve.destroy(gpu);
    }

    pub fn render(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let b = flatten(scene, lines_as, self.loop_budget)?;
        for (resident, bytes) in self.inputs.iter_mut().zip([
            bytemuck::cast_slice::<_, u8>(&b.lines),
            bytemuck::cast_slice(&b.order),
            bytemuck::cast_slice(&b.spans),
            bytemuck::cast_slice(&b.polygons),
            bytemuck::cast_slice(&b.points),
            bytemuck::cast_slice(&b.items),
            bytemuck::cast_slice(&b.colors),
        ]) {
            cx.hold(resident, bytes)?;
        }
        let state_bytes = std::mem::size_of::<LineState>() as u64;
        self.states
            .ensure(gpu, (b.lines.len() as u64 * state_bytes).max(4))?;
        self.starts.ensure(gpu, (u64::from(b.slots) * 8).max(4))?;
        let rows = slice_rows(gpu, scene.width, scene.height, 4);
        self.ids
            .ensure(gpu, u64::from(rows) * u64::from(scene.width) * 4)?;
        let completion = Completion::new(
            gpu,
            &["spans", "polygons", "line set-up"],
            self.sentinel_passes,
        )?;
        let result = (|| {
            let pool = DescriptorPool::new(gpu, 4)?;
            let r = self.record_and_run(cx, scene, &b, &completion, &pool);
            pool.destroy(gpu);
            r
        })();
        completion.destroy(gpu);
        result
    }

    fn record_and_run(
        &self,
        cx: &mut Context,
        scene: &Scene2D,
        b: &Batches,
        completion: &Completion,
        pool: &DescriptorPool,
    ) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let target = cx.target;
        let [lines, order, spans, polygons, points, items, colors] =
            self.inputs.each_ref().map(Resident::buffer);
        let (states, starts, ids) = (
            self.states.buffer(),
            self.starts.buffer(),
            self.ids.buffer(),
        );
        let setup_set = pool.set(
            gpu,
            self.setup.set_layout,
            &with_completion(&[lines, order, states, starts], completion),
        )?;
        let span_set = pool.set(
            gpu,
            self.spans.set_layout,
            &with_completion(&[lines, states, starts, spans, ids], completion),
        )?;
        let poly_set = pool.set(
            gpu,
            self.polygons.set_layout,
            &with_completion(&[polygons, points, items, ids], completion),
        )?;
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
        // start, set-up, four passes per slice, readback
        cx.timer.ensure_capacity(gpu, 3 + 4 * h.div_ceil(rows))?;
        let d = &gpu.device;
        let stage = vk::ShaderStageFlags::COMPUTE;
        let compute = Access::COMPUTE_RW_BUFFER;
        let max_groups = gpu.info.max_compute_work_group_count[0];
        let push = |count, row0| frame.push(count, row0);
        let (line_count, span_count) = (b.lines.len() as u32, b.spans.len() as u32);
        let item_count = b.items.len() as u32;
        cx.submit(|cmd, timer| {
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            color_to_compute(gpu, cmd, target);
            self.setup.bind(gpu, cmd, Some(setup_set));
            self.setup.push(gpu, cmd, stage, &push(line_count, 0));
            dispatch_1d(gpu, cmd, interleaved_groups(line_count), max_groups);
            barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
            timer.mark(gpu, cmd, "line set-up")?;
            frame.record_slices(gpu, cmd, timer, |timer, row0| {
                self.spans.bind(gpu, cmd, Some(span_set));
                self.spans.push(gpu, cmd, stage, &push(span_count, row0));
                dispatch_1d(gpu, cmd, interleaved_groups(span_count), max_groups);
                // Not needed for the pixels (the polygon pass also only
                // takes atomicMax); it ends the span pass before its mark.
                barrier(d, cmd, &[memory_barrier(compute, compute)], &[]);
                timer.mark(gpu, cmd, "spans")?;
                self.polygons.bind(gpu, cmd, Some(poly_set));
                self.polygons.push(gpu, cmd, stage, &push(item_count, row0));
                dispatch_1d(gpu, cmd, item_count.div_ceil(WORKGROUP_SIZE), max_groups);
                timer.mark(gpu, cmd, "polygons")?;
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
            slices * u64::from(span_count),
            slices * u64::from(item_count),
            u64::from(line_count),
        ])?;
        Ok(merge_by_pass(cx.timer.passes(gpu)?))
    }
}

/// Lines by spans that threads share, polygons and meshes as `compute`.
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "spans",
        about: "compute lines cut into short spans (LINE_SPAN steps) that threads share (each resumed exactly: closed form for the Bresenhams, stored f32 state for DDA/float), sorted by cost and interleaved across threads; polygons and 3D as compute",
        draws: Draws {
            lines: Lines::All,
            polygons: true,
            meshes: true,
            msaa: false,
            rays: false,
            circles: false,
        },
        runs: Runs::Device,
    },
    make: |gpu| with_mesh(gpu, LineSpans::new(gpu)?, Routing::SCANLINE),
};

impl FlatPath for LineSpans {
    fn render(
        &mut self,
        cx: &mut Context,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Vec<PassTime>> {
        LineSpans::render(self, cx, scene, lines_as)
    }

    fn set_limits(&mut self, loop_budget: u64, sentinel_passes: u32) {
        self.loop_budget = loop_budget;
        self.sentinel_passes = sentinel_passes;
    }

    fn destroy(self, gpu: &Gpu) {
        LineSpans::destroy(self, gpu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_line_plots_more_steps_than_its_spans_hold() {
        use crate::raster::cpu::line::line_pixels;
        let mut ends = Vec::new();
        for origin in [[0, 0], [7, -3], [4095, 17], [-8192, 8000]] {
            for dy in -40..=40 {
                for dx in -40..=40 {
                    ends.push((origin, [origin[0] + dx, origin[1] + dy]));
                }
            }
        }
        ends.push(([-8192, 0], [24576, 7]));
        ends.push(([24576, 3], [-8192, -8192]));
        for (from, to) in ends {
            for algorithm in LineAlgorithm::ALL {
                let line = Line {
                    from,
                    to,
                    algorithm,
                    color: [0; 3],
                };
                let mut n = 0u32;
                line_pixels(&line, &mut |_, _| n += 1);
                let cap = step_capacity(&line, algorithm);
                assert!(n <= cap, "{algorithm:?} {from:?} -> {to:?}: {n} > {cap}");
            }
        }
    }

    #[test]
    fn counting_order_is_stable_and_sorted() {
        let keys = [3, 1, 3, 0, 1, 2];
        let order = order_by_key(&keys, 4);
        assert_eq!(order, vec![3, 1, 4, 5, 0, 2]);
    }

    #[test]
    fn interleaved_groups_cover_every_item() {
        for count in [0u32, 1, 63, 64, 65, 64 * 16, 64 * 16 + 1, 100_000] {
            let groups = interleaved_groups(count);
            assert_eq!(groups % LINE_STRIDE, 0);
            let rows = count.div_ceil(WORKGROUP_SIZE).div_ceil(LINE_STRIDE);
            // the shader's permutation of physical groups is a bijection
            // onto 0..groups, and covers every group with items
            let mut seen = vec![false; groups as usize];
            for g in 0..groups {
                let logical = (g % LINE_STRIDE) * rows + g / LINE_STRIDE;
                assert!(!seen[logical as usize]);
                seen[logical as usize] = true;
            }
            assert!(groups * WORKGROUP_SIZE >= count);
        }
    }
}
