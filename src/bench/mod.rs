//! Timing strategies against each other: `trazo bench`.
//!
//! Every figure is a median of GPU timestamp frames (wall clock for the
//! host oracle) after warm-up, on resident data and without readback, so it
//! measures the strategy rather than allocation or copies; ratios come from
//! one run. [`sweep`] walks triangle area against count for every
//! registered strategy (`workload` makes the scenes); [`time_scene`] does
//! the same for one scene. [`report`] writes the CSV, the Markdown ratio
//! table and the plot. [`accuracy`] is the other report: what each
//! accuracy knob costs in time.

pub mod accuracy;
pub mod chart;
pub mod partitions;
pub mod report;
pub mod workload;

use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::raster::strategy::{Job, MeshJob, Runs};
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;
use crate::scene::Scene2D;

/// Frames run before timing: the driver compiles pipelines on first use.
pub const WARM_UP: usize = 2;

/// The median of one strategy's frames on one workload.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Timing {
    pub strategy: &'static str,
    /// "gpu timestamps" or "wall clock".
    pub clock: &'static str,
    pub frames: usize,
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    /// Median of each pass, in pass order.
    pub passes: Vec<(String, f64)>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Times `job` on `name`: `WARM_UP` frames, then the median of `runs`.
pub fn time_job(renderer: &mut Renderer, name: &str, job: &Job, runs: usize) -> GpuResult<Timing> {
    let info = renderer.strategy(name)?;
    for _ in 0..WARM_UP {
        renderer.time(name, job)?;
    }
    let mut totals = Vec::with_capacity(runs);
    let mut per_pass: Vec<(String, Vec<f64>)> = Vec::new();
    for _ in 0..runs.max(1) {
        let passes = renderer.time(name, job)?;
        totals.push(passes.iter().map(|p| p.ms).sum::<f64>());
        for p in passes {
            match per_pass.iter_mut().find(|(n, _)| *n == p.pass) {
                Some((_, v)) => v.push(p.ms),
                None => per_pass.push((p.pass, vec![p.ms])),
            }
        }
    }
    let (min_ms, max_ms) = totals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
    Ok(Timing {
        strategy: info.name,
        clock: match info.runs {
            Runs::Device => "gpu timestamps",
            Runs::Oracle => "wall clock",
        },
        frames: totals.len(),
        median_ms: median(&mut totals),
        min_ms,
        max_ms,
        passes: per_pass
            .into_iter()
            .map(|(n, mut v)| (n, median(&mut v)))
            .collect(),
    })
}

/// What one scene costs on every registered strategy that draws it, and the
/// strategies that do not (with the reason).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SceneTimings {
    pub timings: Vec<Timing>,
    /// 3D scenes: the host geometry stage (wall clock, median).
    pub geometry_ms: Option<f64>,
    pub skipped: Vec<(String, String)>,
}

/// A scene to time: 2D, or 3D (whose geometry stage runs once, on the host,
/// and is timed separately).
pub enum Workload<'a> {
    Flat(&'a Scene2D),
    Space(&'a Scene3D),
}

/// Times every registered strategy on `workload`.
pub fn time_scene(
    renderer: &mut Renderer,
    workload: Workload,
    runs: usize,
    mut progress: impl FnMut(&str),
) -> GpuResult<SceneTimings> {
    let mut out = SceneTimings {
        timings: Vec::new(),
        geometry_ms: None,
        skipped: Vec::new(),
    };
    let lines;
    let geometry;
    let job = match workload {
        Workload::Flat(scene) => Job::Flat {
            scene,
            lines_as: None,
        },
        Workload::Space(scene) => match scene.wireframe {
            Some(algorithm) => {
                lines = stage::wireframe(scene, algorithm);
                Job::Flat {
                    scene: &lines,
                    lines_as: None,
                }
            }
            None => {
                let mut ms = Vec::new();
                let mut g = None;
                for _ in 0..runs.clamp(1, 5) {
                    let start = std::time::Instant::now();
                    g = Some(stage::run(scene));
                    ms.push(start.elapsed().as_secs_f64() * 1e3);
                }
                out.geometry_ms = Some(median(&mut ms));
                geometry = g.expect("ran at least once");
                Job::Mesh(MeshJob {
                    scene,
                    triangles: &geometry.triangles,
                    device_geometry: None,
                    effects: Variant::Specialised.effects(scene),
                    ids: false,
                })
            }
        },
    };
    for info in renderer.strategies() {
        progress(info.name);
        if let Some(reason) = info.refuses(&job) {
            out.skipped.push((info.name.into(), reason));
            continue;
        }
        match time_job(renderer, info.name, &job, runs) {
            Ok(t) => out.timings.push(t),
            Err(
                e @ (crate::gpu::GpuError::Limit(_) | crate::gpu::GpuError::Unsupported { .. }),
            ) => out.skipped.push((info.name.into(), e.to_string())),
            Err(e) => return Err(e),
        }
    }
    Ok(out)
}

/// Which workloads the sweep runs.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    pub width: u32,
    pub height: u32,
    /// Triangle areas in px², log-spaced.
    pub areas: Vec<f64>,
    pub counts_2d: Vec<usize>,
    pub counts_3d: Vec<usize>,
    /// A (count, area) pair runs only while count * area stays within
    /// this many full targets of coverage.
    pub max_layers: f64,
    pub runs: usize,
}

impl SweepPlan {
    /// The default sweep: 512x512, areas 0.5 px² to the full target in
    /// factors of 4 (11 steps), 20 to 20 000 triangles in 2D and 2 000 to
    /// 1M in 3D, 11 frames each.
    pub fn standard() -> SweepPlan {
        let (width, height) = (512, 512);
        let full = f64::from(width * height);
        let mut areas: Vec<f64> = (0..)
            .map(|k| 0.5 * 4f64.powi(k))
            .take_while(|&a| a < full)
            .collect();
        areas.push(full);
        SweepPlan {
            width,
            height,
            areas,
            counts_2d: vec![20, 200, 2_000, 20_000],
            counts_3d: vec![2_000, 20_000, 200_000, 1_000_000],
            max_layers: 32.0,
            runs: 11,
        }
    }

    /// A small plan for smoke tests.
    pub fn quick() -> SweepPlan {
        SweepPlan {
            width: 128,
            height: 128,
            areas: vec![0.5, 32.0, 2048.0],
            counts_2d: vec![20, 200],
            counts_3d: vec![200],
            max_layers: 8.0,
            runs: 3,
        }
    }

    /// Every (dimension, count, area) the plan runs.
    pub fn cases(&self) -> Vec<(Dim, usize, f64)> {
        let full = f64::from(self.width * self.height);
        let mut out = Vec::new();
        for (dim, counts) in [(Dim::Flat, &self.counts_2d), (Dim::Space, &self.counts_3d)] {
            for &count in counts {
                for &area in &self.areas {
                    if count as f64 * area <= self.max_layers * full {
                        out.push((dim, count, area));
                    }
                }
            }
        }
        out
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Dim {
    #[serde(rename = "2d")]
    Flat,
    #[serde(rename = "3d")]
    Space,
}

impl Dim {
    pub fn name(self) -> &'static str {
        match self {
            Dim::Flat => "2d",
            Dim::Space => "3d",
        }
    }
}

/// One row of the sweep: a strategy on one workload.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measurement {
    pub device: String,
    pub driver: String,
    pub dim: Dim,
    pub count: usize,
    pub area_px: f64,
    pub strategy: String,
    pub clock: &'static str,
    pub frames: usize,
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    /// `median_ms / count`, in microseconds.
    pub us_per_triangle: f64,
    /// Median per pass, `name=ms` joined by `;`.
    pub passes: String,
}

/// Runs `plan` on every registered strategy. `progress(done, total, what)`
/// is called before each workload.
pub fn sweep(
    renderer: &mut Renderer,
    plan: &SweepPlan,
    mut progress: impl FnMut(usize, usize, &str),
) -> GpuResult<Vec<Measurement>> {
    let device = renderer.gpu().info.name.clone();
    let driver = format!(
        "{} {}",
        renderer.gpu().info.driver_name,
        renderer.gpu().info.driver_info
    );
    let cases = plan.cases();
    let mut rows = Vec::new();
    for (i, &(dim, count, area)) in cases.iter().enumerate() {
        let what = format!("{} {count} x {area} px²", dim.name());
        progress(i, cases.len(), &what);
        let seed = 0x7472_617a ^ (count as u64) << 20 ^ area.to_bits();
        let flat;
        let space;
        let workload = match dim {
            Dim::Flat => {
                flat = workload::flat_triangles(count, area, plan.width, plan.height, seed);
                Workload::Flat(&flat)
            }
            Dim::Space => {
                space = workload::grid_mesh(count, area, plan.width, plan.height)
                    .map_err(|e| crate::gpu::GpuError::Limit(e.to_string()))?;
                Workload::Space(&space)
            }
        };
        let t = time_scene(renderer, workload, plan.runs, |_| {})?;
        let row =
            |strategy: String, clock, frames, median_ms: f64, min_ms, max_ms, passes| Measurement {
                device: device.clone(),
                driver: driver.clone(),
                dim,
                count,
                area_px: area,
                strategy,
                clock,
                frames,
                median_ms,
                min_ms,
                max_ms,
                us_per_triangle: median_ms * 1e3 / count as f64,
                passes,
            };
        if let Some(ms) = t.geometry_ms {
            rows.push(row(
                report::HOST_GEOMETRY.into(),
                "wall clock",
                plan.runs.clamp(1, 5),
                ms,
                ms,
                ms,
                String::new(),
            ));
        }
        for m in t.timings {
            let passes = m
                .passes
                .iter()
                .map(|(n, ms)| format!("{n}={ms:.4}"))
                .collect::<Vec<_>>()
                .join(";");
            rows.push(row(
                m.strategy.into(),
                m.clock,
                m.frames,
                m.median_ms,
                m.min_ms,
                m.max_ms,
                passes,
            ));
        }
    }
    progress(cases.len(), cases.len(), "done");
    Ok(rows)
}
