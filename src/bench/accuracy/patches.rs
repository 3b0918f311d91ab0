//! The patch knob: the Utah teapot's 32 Bézier patches tessellated
//! adaptively at several tolerances (world units and pixels) and uniformly
//! at several levels, each against the exact surface.
//!
//! Per setting: the triangle count, the largest chordal error measured
//! against the exact surface ([`chordal_error`]: over sample points of every
//! drawn triangle's parameter triangle, the distance from the surface point
//! to the triangle), the host tessellation time and the GPU time of drawing
//! it. Each is set against the bound of Wang's formula: a bicubic patch cut
//! uniformly into N x N quads, each split into two triangles, is within
//! (M_uu + 2 M_uv + M_vv) / (8 N²) of its triangles, where M_uu = 6 max
//! |Δ²_u P|, M_vv = 6 max |Δ²_v P| and M_uv = 9 max |Δ_u Δ_v P| bound the
//! second derivatives (Wang's curve bound, in Filip, Magedson and Markot's
//! form for surfaces, 1986). The report gives, for each tolerance, the
//! triangles the uniform tessellation Wang's bound asks for (the smallest N
//! per patch), and for each uniform level the bound itself, which the
//! measured error must not exceed. `patches.svg` plots both against the
//! tolerance.

use std::path::Path;

use glam::DVec3;
use plotters::prelude::*;

use super::scenes::parse_3d;
use super::{Collector, Plan, Report, Row, DEVICE_STRATEGIES};
use crate::bench::report::ReportError;
use crate::bench::time_job;
use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::patch::tessellate::{chordal_error, tessellate, Tessellation, Units, View};
use crate::patch::{bpt, Patch};
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;

/// The teapot, embedded so the report needs no files.
const TEAPOT: &str = include_str!("../../../assets/teapot.bpt");
/// Barycentric samples per side of each triangle for the chordal error.
const SAMPLES: u32 = 3;

/// The teapot's patches.
pub fn teapot() -> Vec<Patch> {
    bpt::parse(TEAPOT, "teapot.bpt").expect("the embedded teapot parses")
}

/// Bounds on a bicubic patch's second derivatives: (M_uu, M_uv, M_vv).
pub fn second_derivative_bounds(p: &Patch) -> (f64, f64, f64) {
    let (mut uu, mut uv, mut vv) = (0.0f64, 0.0f64, 0.0f64);
    let q = &p.p;
    #[allow(clippy::needless_range_loop)] // rows and columns alike
    for a in 0..4 {
        for b in 0..2 {
            uu = uu.max((q[b + 2][a] - q[b + 1][a] * 2.0 + q[b][a]).length());
            vv = vv.max((q[a][b + 2] - q[a][b + 1] * 2.0 + q[a][b]).length());
        }
    }
    for r in 0..3 {
        for c in 0..3 {
            uv = uv.max((q[r + 1][c + 1] - q[r + 1][c] - q[r][c + 1] + q[r][c]).length());
        }
    }
    (6.0 * uu, 9.0 * uv, 6.0 * vv)
}

/// Wang's bound on the chordal error of `p` cut uniformly into n x n quads.
pub fn wang_bound(p: &Patch, n: u32) -> f64 {
    let (uu, uv, vv) = second_derivative_bounds(p);
    let n = f64::from(n);
    (uu + 2.0 * uv + vv) / (8.0 * n * n)
}

/// The triangles of the uniform tessellation Wang's bound asks for to meet
/// `tolerance` (the smallest n per patch).
pub fn wang_triangles(patches: &[Patch], tolerance: f64) -> f64 {
    patches
        .iter()
        .map(|p| {
            let (uu, uv, vv) = second_derivative_bounds(p);
            let n = ((uu + 2.0 * uv + vv) / (8.0 * tolerance))
                .sqrt()
                .ceil()
                .max(1.0);
            2.0 * n * n
        })
        .sum()
}

/// The teapot's scene (a placeholder mesh, replaced per setting).
fn scene(size: u32) -> GpuResult<Scene3D> {
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 255]
shading = "phong"
[camera]
type = "look-at"
projection = "perspective"
eye = [5.5, -7.5, 5.0]
center = [0.2, 0.0, 1.3]
up = [0.0, 0.0, 1.0]
window = [-0.42, -0.42, 0.42, 0.42]
near = 1.0
far = 40.0
[[lights]]
type = "directional"
direction = [-0.4, 0.6, -0.7]
intensity = [1.0, 1.0, 1.0]
[materials.m]
kd = [0.5, 0.6, 0.9]
ks = [0.6, 0.6, 0.6]
ns = 40
[[objects]]
material = "m"
mesh = {{ type = "box" }}
"#
    );
    parse_3d(&text, "teapot")
}

/// Every setting of the plan, timed on the device strategies.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let patches = teapot();
    let base = scene(plan.mesh_size)?;
    let view = View {
        clip_from_object: base.camera.clip_from_world() * base.objects[0].transform,
        viewport: [base.viewport.width, base.viewport.height],
    };
    let mut settings: Vec<(String, Tessellation)> = Vec::new();
    for &tolerance in &plan.patch_tolerances {
        settings.push((
            format!("tolerance {tolerance} world"),
            Tessellation::Adaptive {
                tolerance,
                units: Units::World,
            },
        ));
    }
    for &tolerance in &plan.patch_pixel_tolerances {
        settings.push((
            format!("tolerance {tolerance} px"),
            Tessellation::Adaptive {
                tolerance,
                units: Units::Pixels,
            },
        ));
    }
    for &level in &plan.patch_levels {
        settings.push((
            format!("uniform level {level}"),
            Tessellation::Uniform { level },
        ));
    }
    // World units per pixel at the teapot's centre, to state pixel
    // tolerances in world units for Wang's bound.
    let px_per_unit = view.pixels_per_unit(DVec3::new(0.2, 0.0, 1.3));
    for (setting, how) in settings {
        let start = std::time::Instant::now();
        let t = tessellate(&patches, &how, Some(&view))
            .map_err(|e| crate::gpu::GpuError::Limit(e.to_string()))?;
        let host_ms = start.elapsed().as_secs_f64() * 1e3;
        let error = chordal_error(&patches, &t, SAMPLES);
        let mut metrics = vec![
            ("triangles", t.mesh.triangles.len() as f64),
            ("leaves", t.leaves as f64),
            ("min_depth", f64::from(t.min_depth)),
            ("max_depth", f64::from(t.depth)),
            ("host_tessellation_ms", host_ms),
        ];
        match how {
            Tessellation::Adaptive { tolerance, units } => {
                let world = match units {
                    Units::World => tolerance,
                    Units::Pixels => tolerance / px_per_unit,
                };
                metrics.push(("tolerance_world", world));
                metrics.push(("wang_uniform_triangles", wang_triangles(&patches, world)));
            }
            Tessellation::Uniform { level } => {
                let n = 1u32 << level;
                let bound = patches.iter().map(|p| wang_bound(p, n)).fold(0.0, f64::max);
                metrics.push(("wang_bound", bound));
            }
        }
        let mut s = base.clone();
        s.objects[0].mesh = t.mesh;
        let g = stage::run(&s);
        let job = Job::Mesh(MeshJob {
            scene: &s,
            triangles: &g.triangles,
            device_geometry: None,
            effects: Variant::Specialised.effects(&s),
            ids: false,
        });
        for strategy in DEVICE_STRATEGIES {
            let timing = time_job(renderer, strategy, &job, 3 * plan.runs);
            let Some(timing) = c.measured(timing, || format!("patches {setting} on {strategy}"))?
            else {
                continue;
            };
            c.row(Row {
                knob: "patches",
                scene: "teapot".into(),
                setting: setting.clone(),
                strategy: strategy.into(),
                clock: timing.clock,
                time_ms: Some(timing.median_ms),
                error_metric: "largest chordal error against the exact surface (world units; the teapot is 3.15 high)",
                error,
                metrics: metrics.clone(),
            });
        }
        c.tick(&format!("patches {setting}"));
    }
    Ok(())
}

/// This family alone, as a report of its own (for
/// `examples/accuracy_patches.rs`, which refreshes its share of
/// docs/accuracy without rerunning the others).
pub fn standalone(renderer: &mut Renderer, plan: &Plan) -> GpuResult<Report> {
    let start = std::time::Instant::now();
    let info = &renderer.gpu().info;
    let report = Report {
        device: info.name.clone(),
        driver: format!("{} {}", info.driver_name, info.driver_info),
        ..Report::default()
    };
    let mut progress = |_: usize, _: usize, _: &str| {};
    let mut c = Collector {
        report,
        progress: &mut progress,
        done: 0,
        total: 1,
        start,
    };
    run(renderer, plan, &mut c)?;
    let mut report = c.report;
    report.wall_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// `patches.svg`: against the tolerance (world units, log), the triangles
/// of the adaptive tessellation and of the uniform one Wang's bound asks
/// for (left), and the measured chordal error with the line error =
/// tolerance (right); uniform levels are plotted at their Wang bound.
pub fn write_plot(dir: &Path, report: &Report) -> Result<(), ReportError> {
    let path = dir.join("patches.svg");
    let e = |x: &dyn std::fmt::Display| ReportError::Write {
        path: path.display().to_string(),
        message: x.to_string(),
    };
    let rows: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.knob == "patches" && r.strategy == DEVICE_STRATEGIES[0])
        .collect();
    let root = SVGBackend::new(&path, (1100, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let x_of = |r: &Row| r.metric("tolerance_world").or(r.metric("wang_bound"));
    let pts: Vec<(f64, f64, f64, Option<f64>, bool)> = rows
        .iter()
        .filter_map(|r| {
            let x = x_of(r)?;
            let uniform = r.metric("wang_bound").is_some();
            Some((
                x,
                r.metric("triangles")?,
                r.error,
                r.metric("wang_uniform_triangles"),
                uniform,
            ))
        })
        .filter(|p| p.0 > 0.0 && p.2 > 0.0)
        .collect();
    if pts.is_empty() {
        root.titled("patches: nothing measured", ("sans-serif", 18))
            .map_err(|x| e(&x))?;
        return root.present().map_err(|x| e(&x));
    }
    let (left, right) = root.split_horizontally(550);
    let (x0, x1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let tri_max = pts
        .iter()
        .map(|p| p.1.max(p.3.unwrap_or(0.0)))
        .fold(0.0f64, f64::max);
    let tri_min = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let xs = (x0 / 1.5..x1 * 1.5).log_scale();
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!("teapot: triangles ({})", report.device),
            ("sans-serif", 15),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.clone(), (tri_min / 1.5..tri_max * 1.5).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("tolerance (world units, log; uniform levels at their Wang bound)")
        .y_desc("triangles (log)")
        .draw()
        .map_err(|x| e(&x))?;
    let series = [
        (
            "adaptive (measured)",
            BLUE,
            pts.iter()
                .filter(|p| !p.4)
                .map(|p| (p.0, p.1))
                .collect::<Vec<_>>(),
        ),
        (
            "uniform by Wang's bound",
            RED,
            pts.iter().filter_map(|p| Some((p.0, p.3?))).collect(),
        ),
        (
            "uniform levels",
            GREEN,
            pts.iter().filter(|p| p.4).map(|p| (p.0, p.1)).collect(),
        ),
    ];
    for (name, color, mut data) in series {
        data.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(data.clone(), color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2)));
        chart
            .draw_series(data.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(|x| e(&x))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    let (e0, e1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.2), b.max(p.2))
    });
    let (y0, y1) = (e0.min(x0) / 1.5, e1.max(x1) * 1.5);
    let mut chart = ChartBuilder::on(&right)
        .caption("largest chordal error", ("sans-serif", 15))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(xs, (y0..y1).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("tolerance or Wang bound (world units, log)")
        .y_desc("measured error (world units, log)")
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(LineSeries::new(
            [(x0 / 1.5, x0 / 1.5), (x1 * 1.5, x1 * 1.5)],
            BLACK.mix(0.5),
        ))
        .map_err(|x| e(&x))?
        .label("error = tolerance (bound)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.mix(0.5)));
    for (name, color, uniform) in [("adaptive", BLUE, false), ("uniform levels", GREEN, true)] {
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.4 == uniform)
                    .map(|p| Circle::new((p.0, p.2), 4, color.filled())),
            )
            .map_err(|x| e(&x))?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_levels_stay_within_wangs_bound() {
        let patches = teapot();
        for level in 1..=4 {
            let t = tessellate(&patches, &Tessellation::Uniform { level }, None).unwrap();
            let error = chordal_error(&patches, &t, SAMPLES);
            let bound = patches
                .iter()
                .map(|p| wang_bound(p, 1 << level))
                .fold(0.0, f64::max);
            assert!(error <= bound, "level {level}: {error} > {bound}");
        }
    }

    #[test]
    fn wangs_bound_shrinks_as_one_over_n_squared() {
        let p = teapot()[5];
        let (a, b) = (wang_bound(&p, 4), wang_bound(&p, 8));
        assert!((a / b - 4.0).abs() < 1e-12);
        assert!(wang_triangles(&[p], 1e-3) > wang_triangles(&[p], 1e-2));
    }
}
