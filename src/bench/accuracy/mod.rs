//! `trazo bench accuracy`: what accuracy costs in time.
//!
//! Each knob family runs fixed scenes ([`scenes`]) at every one of its
//! settings and records one [`Row`] per setting and strategy: the error
//! against the family's ground truth and the time the setting took. Times
//! are GPU timestamps on the device strategies (`compute` and `graphics`;
//! the strategy is recorded), wall clock for what only the host does (area
//! sampling, the CPU oracle) and absent for what exists here only as a
//! host simulation (standard Z). A setting that cannot be measured on this
//! device or build has no row, and [`Report::notes`] says why: nothing is
//! filled in.
//!
//! The families: [`antialias`] (method x sample count x filter on 2D and
//! 3D scenes, and the flicker of a small moving triangle), [`lines`] (the
//! line algorithms against the ideal line), [`shading`] (flat, Gouraud and
//! Phong against per-pixel f64 lighting of the analytic surface),
//! [`tessellation`] (sphere and torus segment counts against the analytic
//! surface), [`patches`] (the teapot's bicubic patches, adaptive
//! tolerances and uniform levels, against the exact surface and Wang's
//! bound), [`precision`] (the GPU geometry stage in f32 against f64),
//! [`depth`] (standard against reversed Z), [`circles`] (the explicit,
//! DDA and midpoint circles against the ideal circle), [`transparency`]
//! (depth peeling at a layer bound against the f64 oracle) and [`textures`]
//! (nearest, bilinear and mipmapped sampling against a supersampled
//! reference), and [`csg`] (a CSG tree as voxels, grid or octree, and as
//! their boundary mesh, against the exact ray cast). [`metrics`] measures image
//! error; [`output`] writes the CSV, the Markdown, the plots and the image
//! strips.

pub mod antialias;
pub mod circles;
pub mod csg;
pub mod depth;
pub mod lines;
pub mod metrics;
pub mod output;
pub mod patches;
pub mod precision;
pub mod scenes;
pub mod shading;
pub mod shadows;
pub mod tessellation;
pub mod textures;
pub mod transparency;

use image::RgbaImage;

use crate::gpu::{GpuError, GpuResult};
use crate::render::Renderer;

/// How big the report's sweeps are.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Side of the 2D scenes.
    pub flat_size: u32,
    /// The 3D anti-aliasing scenes' target.
    pub space_size: (u32, u32),
    /// Supersampling and jittered grids run n = 1..=max_grid; plain random
    /// sampling takes n² samples for the same n.
    pub max_grid: u32,
    /// Frames of the flicker case.
    pub flicker_frames: u32,
    /// Lines of the fan.
    pub fan_lines: usize,
    pub fan_size: u32,
    /// Side of the shading and tessellation targets.
    pub mesh_size: u32,
    /// Sphere segment counts of the shading knob (rings are half).
    pub shading_segments: Vec<u32>,
    /// Segment counts of the tessellation knob.
    pub segments: Vec<u32>,
    /// Gaps between the depth scene's planes, relative to their distance.
    pub depth_gaps: Vec<f64>,
    /// Adaptive patch tolerances in world units, and in pixels.
    pub patch_tolerances: Vec<f64>,
    pub patch_pixel_tolerances: Vec<f64>,
    /// Uniform patch levels (2^level quads per patch side).
    pub patch_levels: Vec<u32>,
    /// Pane counts of the transparency knob.
    pub transparency_panes: Vec<u32>,
    /// Timed repetitions per setting (the median is kept).
    pub runs: usize,
}

impl Plan {
    /// The report committed to docs/accuracy.
    pub fn standard() -> Plan {
        Plan {
            flat_size: 128,
            space_size: (96, 72),
            max_grid: 8,
            flicker_frames: 16,
            fan_lines: 180,
            fan_size: 128,
            mesh_size: 96,
            shading_segments: vec![12, 48],
            segments: vec![6, 8, 12, 16, 24, 32, 48, 64, 96, 128],
            depth_gaps: vec![1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8],
            patch_tolerances: vec![0.1, 0.03, 0.01, 0.003],
            patch_pixel_tolerances: vec![2.0, 0.5, 0.125],
            patch_levels: vec![1, 2, 3, 4, 5],
            transparency_panes: vec![2, 4, 8, 16],
            runs: 5,
        }
    }

    /// A tiny plan for smoke tests (not figures to quote).
    pub fn quick() -> Plan {
        Plan {
            flat_size: 32,
            space_size: (32, 24),
            max_grid: 2,
            flicker_frames: 3,
            fan_lines: 16,
            fan_size: 32,
            mesh_size: 32,
            shading_segments: vec![12],
            segments: vec![8, 24],
            depth_gaps: vec![1e-3, 1e-6],
            patch_tolerances: vec![0.1, 0.01],
            patch_pixel_tolerances: vec![0.5],
            patch_levels: vec![1, 3],
            transparency_panes: vec![2, 4],
            runs: 1,
        }
    }
}

/// One measurement: a knob's setting on one scene and strategy.
#[derive(Clone, Debug)]
pub struct Row {
    /// The knob family (`aa-2d`, `aa-3d`, `flicker`, `lines`, `shading`,
    /// `tessellation`, `geometry-precision`, `depth`, `patches`, `circles`).
    pub knob: &'static str,
    pub scene: String,
    pub setting: String,
    pub strategy: String,
    /// "gpu timestamps", "wall clock", or "" when no time was measured.
    pub clock: &'static str,
    /// Median over the plan's runs.
    pub time_ms: Option<f64>,
    /// What `error` measures (its unit included).
    pub error_metric: &'static str,
    pub error: f64,
    /// Every further figure, by name (the CSV's other columns).
    pub metrics: Vec<(&'static str, f64)>,
}

impl Row {
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.iter().find(|(n, _)| *n == name).map(|m| m.1)
    }
}

/// Images side by side, for people who would rather look than read.
#[derive(Clone, Debug)]
pub struct Strip {
    /// File stem.
    pub name: String,
    pub scene: String,
    /// What each tile shows, left to right.
    pub labels: Vec<String>,
    pub image: RgbaImage,
    /// Each tile's side, after upscaling.
    pub tile: u32,
}

/// Everything a run measured.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub device: String,
    pub driver: String,
    pub rows: Vec<Row>,
    /// Why settings are missing, and how the ground truths were made.
    pub notes: Vec<String>,
    pub strips: Vec<Strip>,
    /// Wall time of the whole run, seconds.
    pub wall_s: f64,
    pub quick: bool,
}

/// What the families add to as they run, and the progress callback.
pub struct Collector<'p> {
    pub report: Report,
    progress: &'p mut dyn FnMut(usize, usize, &str),
    done: usize,
    total: usize,
    start: std::time::Instant,
}

impl Collector<'_> {
    /// Reports one finished step of the plan.
    pub fn tick(&mut self, what: &str) {
        log::info!(
            "accuracy: {what} done after {:.1} s",
            self.start.elapsed().as_secs_f64()
        );
        self.done = (self.done + 1).min(self.total);
        (self.progress)(self.done, self.total, what);
    }

    /// Adds a note once.
    pub fn note(&mut self, note: String) {
        if !self.report.notes.contains(&note) {
            self.report.notes.push(note);
        }
    }

    pub fn row(&mut self, row: Row) {
        self.report.rows.push(row);
    }

    /// `r`, or None with a note when it says the setting cannot be drawn
    /// here (a device limit or a strategy that refuses it); other errors
    /// stop the run.
    pub fn measured<T>(
        &mut self,
        r: GpuResult<T>,
        what: impl FnOnce() -> String,
    ) -> GpuResult<Option<T>> {
        match r {
            Ok(v) => Ok(Some(v)),
            Err(
                e @ (GpuError::Limit(_)
                | GpuError::Unsupported { .. }
                | GpuError::MissingFeature { .. }),
            ) => {
                self.note(format!("{}: not measured: {e}", what()));
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }
}

/// How many progress steps `plan` takes (one per scene and knob family).
fn steps(plan: &Plan) -> usize {
    let flat = scenes::flat_scenes(8).len();
    let space = 2;
    flat + space
        + 1
        + 1
        + plan.shading_segments.len()
        + 2 * plan.segments.len()
        + precision::SCENES
        + plan.depth_gaps.len()
        + plan.patch_tolerances.len()
        + plan.patch_pixel_tolerances.len()
        + plan.patch_levels.len()
        + 1
        + 2 * plan.transparency_panes.len()
        + shadows::LIGHTS.len()
        + csg::SCENES
}

/// Runs every knob family of `plan`. `progress(done, total, what)` is called
/// after each step.
pub fn run(
    renderer: &mut Renderer,
    plan: &Plan,
    quick: bool,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> GpuResult<Report> {
    let start = std::time::Instant::now();
    let info = &renderer.gpu().info;
    let report = Report {
        device: info.name.clone(),
        driver: format!("{} {}", info.driver_name, info.driver_info),
        quick,
        ..Report::default()
    };
    let cpu_device = info.device_type == ash::vk::PhysicalDeviceType::CPU;
    let total = steps(plan);
    let mut c = Collector {
        report,
        progress,
        done: 0,
        total,
        start,
    };
    c.note(format!(
        "times: the median of {} runs per setting (single frames: {}), after warm-up renders{}",
        plan.runs,
        3 * plan.runs,
        if cpu_device {
            "; this device is a CPU (lavapipe), so its GPU timestamps are the host threads' wall time and take in whatever else the machine runs"
        } else {
            ""
        }
    ));
    antialias::run_flat(renderer, plan, &mut c)?;
    antialias::run_space(renderer, plan, &mut c)?;
    antialias::run_flicker(renderer, plan, &mut c)?;
    lines::run(renderer, plan, &mut c)?;
    shading::run(renderer, plan, &mut c)?;
    tessellation::run(renderer, plan, &mut c)?;
    precision::run(renderer, plan, &mut c)?;
    depth::run(renderer, plan, &mut c)?;
    patches::run(renderer, plan, &mut c)?;
    circles::run(renderer, plan, &mut c)?;
    transparency::run(renderer, plan, &mut c)?;
    textures::run(renderer, plan, &mut c)?;
    shadows::run(renderer, plan, &mut c)?;
    csg::run(renderer, plan, &mut c)?;
    let mut report = c.report;
    report.wall_s = start.elapsed().as_secs_f64();
    (c.progress)(total, total, "done");
    Ok(report)
}

/// The median of `v` (NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// The device strategies every knob is timed on.
pub const DEVICE_STRATEGIES: [&str; 2] = ["compute", "graphics"];
